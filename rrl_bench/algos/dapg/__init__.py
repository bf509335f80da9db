"""DAPG, NPG and BC (RRL and its state baselines): trainer.py reads like the algorithm box."""
