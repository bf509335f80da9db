"""The SAC family on stable-baselines3 (FERM, RAD, SAC+RRL, State SAC): trainer.py is the algorithm."""
