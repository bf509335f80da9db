"""Demonstrations: on-disk format, experts, importers, cached generation and pixel replay."""
