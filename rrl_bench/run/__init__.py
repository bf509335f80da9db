"""The run layer: suite files, one run (train, evaluate), executors, shared inputs, preflight, evaluation."""
