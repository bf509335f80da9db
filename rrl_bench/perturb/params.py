"""Typed parameter tables for the perturbation kinds, validated with one-line errors.

Each kind declares its fields once (`FIELDS`); a preset's `[severity.kind]` table is parsed
against them. Omitted fields take the declared default (the paper's medium value).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar


class PresetError(ValueError):
    """A malformed condition preset (message: one line, naming the file and field)."""


def _num(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


@dataclass(frozen=True)
class Vec3:
    default: tuple[float, float, float]
    doc: str = ""

    def parse(self, value, where: str):
        if not (isinstance(value, list) and len(value) == 3 and all(_num(v) for v in value)):
            raise PresetError(f"{where}: expected a list of 3 numbers, got {value!r}")
        return tuple(float(v) for v in value)


@dataclass(frozen=True)
class Interval:
    default: tuple[float, float]
    lo: float = -math.inf
    hi: float = math.inf
    doc: str = ""

    def parse(self, value, where: str):
        if not (isinstance(value, list) and len(value) == 2 and all(_num(v) for v in value)):
            raise PresetError(f"{where}: expected [low, high], two numbers, got {value!r}")
        a, b = float(value[0]), float(value[1])
        if a > b:
            raise PresetError(f"{where}: low {a} is above high {b}")
        if a < self.lo or b > self.hi:
            raise PresetError(f"{where}: must lie within [{self.lo}, {self.hi}], got {value!r}")
        return (a, b)


@dataclass(frozen=True)
class Count:
    """An integer, or [low, high] integers sampled uniformly per episode."""

    default: tuple[int, int]
    lo: int = 0
    hi: int = 1_000_000
    doc: str = ""

    def parse(self, value, where: str):
        if isinstance(value, int) and not isinstance(value, bool):
            value = [value, value]
        ok = isinstance(value, list) and len(value) == 2 and all(
            isinstance(v, int) and not isinstance(v, bool) for v in value)
        if not ok:
            raise PresetError(f"{where}: expected an integer or [low, high] integers, got {value!r}")
        a, b = value
        if a > b or a < self.lo or b > self.hi:
            raise PresetError(f"{where}: must satisfy {self.lo} <= low <= high <= {self.hi}, got {value!r}")
        return (a, b)


@dataclass(frozen=True)
class Number:
    default: float
    lo: float = -math.inf
    hi: float = math.inf
    doc: str = ""

    def parse(self, value, where: str):
        if not _num(value):
            raise PresetError(f"{where}: expected a number, got {value!r}")
        if not self.lo <= value <= self.hi:
            raise PresetError(f"{where}: must lie within [{self.lo}, {self.hi}], got {value!r}")
        return float(value)


@dataclass(frozen=True)
class Choices:
    default: tuple[str, ...]
    allowed: tuple[str, ...] = ()
    doc: str = ""

    def parse(self, value, where: str):
        if not (isinstance(value, list) and value and all(isinstance(v, str) for v in value)):
            raise PresetError(f"{where}: expected a non-empty list of strings from {list(self.allowed)}, got {value!r}")
        bad = [v for v in value if v not in self.allowed]
        if bad:
            raise PresetError(f"{where}: unknown {bad[0]!r}; allowed: {', '.join(self.allowed)}")
        if len(set(value)) != len(value):
            raise PresetError(f"{where}: repeated entries in {value!r}")
        return tuple(value)


@dataclass(frozen=True)
class Params:
    """Base of every kind's parameters (a frozen dataclass whose fields match FIELDS)."""

    KIND: ClassVar[str] = ""
    FIELDS: ClassVar[dict[str, Any]] = {}
    # Field values at which the kind does nothing (strength 0 of a sweep). A kind without
    # them has no continuous strength.
    NEUTRAL: ClassVar[dict[str, Any]] = {}

    @classmethod
    def defaults(cls) -> "Params":
        return cls(**{name: f.default for name, f in cls.FIELDS.items()})

    @classmethod
    def parse(cls, table, where: str) -> "Params":
        if not isinstance(table, dict):
            raise PresetError(f"{where}: expected a table of parameters, got {table!r}")
        unknown = [k for k in table if k not in cls.FIELDS]
        if unknown:
            raise PresetError(f"{where}: unknown field {unknown[0]!r}; allowed: {', '.join(cls.FIELDS)}")
        values = {name: (f.parse(table[name], f"{where}.{name}") if name in table else f.default)
                  for name, f in cls.FIELDS.items()}
        params = cls(**values)
        params.check(where)
        return params

    def check(self, where: str) -> None:
        """Cross-field checks (override)."""

    def at_strength(self, strength: float) -> "Params":
        """These parameters scaled towards NEUTRAL: every bound b becomes n + strength * (b - n)."""
        if not self.NEUTRAL:
            raise ValueError(f"{self.KIND} has no continuous strength")

        def lerp(n, b):
            if isinstance(b, tuple):
                return tuple(float(x + strength * (y - x)) for x, y in zip(n, b))
            return float(n + strength * (b - n))

        return type(self)(**{f.name: lerp(self.NEUTRAL[f.name], getattr(self, f.name)) if f.name in self.NEUTRAL
                             else getattr(self, f.name) for f in fields(self)})

    def as_dict(self) -> dict:
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v) for f in fields(self)}
