"""Benchmark commands (`rrl-bench bench ...`): render, encoders, sampler, GPU, SAC, perturbations."""
