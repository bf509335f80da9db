"""Encoder errors: each is a ValueError whose message is one line naming what to fix."""
from __future__ import annotations


class EncoderError(ValueError):
    """Base class: bad encoder name, weights or input."""


class UnknownEncoderError(EncoderError):
    pass


class WeightsMissingError(EncoderError):
    """ImageNet weights are not in torchvision's cache (and there is no internet to fetch them)."""


class WeightsMismatchError(EncoderError):
    """A state dict does not fit the encoder's architecture."""


class PluginError(EncoderError):
    """A plug-in encoder could not be imported or built."""
