"""The records a run is made of: run store and ids, profiles, methods, the run context handed to trainers."""
