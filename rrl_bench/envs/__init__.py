"""Environments as runs use them: lockstep groups of task envs, worker processes, sampler layouts."""
