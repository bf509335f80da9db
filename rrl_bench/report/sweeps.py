"""Severity sweeps: score against strength per method, and where each method loses half its score.

A sweep is read off the condition ids: every evaluated `factor@<strength>` (one part, a
number in [0, 1]; see rrl_bench.perturb.get_condition) is a point of factor's curve. The
reference score is the method's score at strength 0 when the sweep has that level, else
its `clean` score (drawn at strength 0). The half-score strength is where the curve,
linear between levels, first falls to half the reference score: the first level at or
below half, interpolated against the level before it; `None` ("not reached") when no level
falls that far, and undefined where the reference is not informative (below), since half of
a success rate under 20% is one or two episodes.

The normalised area is the area under the score-vs-strength curve (trapezoids between the
levels) divided by the reference score times the strengths' span: 1 is no loss at any level,
0 nothing left from the first step on. Its interval resamples seeds and episodes jointly over
the levels (stats.statistic_interval: every level has the same episode seeds); it is given only
where the reference is informative (success >= 20%, or a positive return).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rrl_bench.report.aggregate import CLEAN, Aggregate, GroupKey, ScoreRow, aligned, informative_clean
from rrl_bench.report.stats import Estimate, statistic_interval


def parse_level(condition: str) -> tuple[str, float] | None:
    """('light-position', 0.25) for 'light-position@0.25'; None for any other id."""
    name, at, level = condition.partition("@")
    if not at or "+" in condition:
        return None
    try:
        value = float(level)
    except ValueError:  # a severity: easy | medium | hard
        return None
    return (name, value) if 0.0 <= value <= 1.0 else None


def half_score_strength(points: list[tuple[float, float]], reference: float) -> float | None:
    """First strength where the piecewise-linear curve through `points` reaches reference / 2."""
    half = reference / 2.0
    pts = sorted(points)
    for (s0, y0), (s1, y1) in zip(pts, pts[1:]):
        if y0 > half >= y1:
            return s0 + (y0 - half) / (y0 - y1) * (s1 - s0)
    return None


@dataclass(frozen=True)
class SweepRow:
    key: GroupKey
    metric: str
    factor: str
    reference: str  # the condition whose score is the reference: factor@0 or clean
    points: tuple[tuple[float, Estimate], ...]  # (strength, score), ascending; the reference at 0
    half_strength: float | None
    defined: bool  # False when the reference is not informative (aggregate.informative_clean)
    area: Estimate | None = None  # normalised area under the curve (module docstring)

    @property
    def reference_score(self) -> float:
        return self.points[0][1].mean

    def half_text(self) -> str:
        if not self.defined:
            return "undefined (reference not informative)"
        return "not reached" if self.half_strength is None else f"{self.half_strength:.2f}"

    def to_dict(self) -> dict:
        return {**self.key.to_dict(), "metric": self.metric, "factor": self.factor, "reference": self.reference,
                "reference_score": self.reference_score,
                "points": [{"strength": s, **e.to_dict()} for s, e in self.points],
                "half_score_strength": self.half_strength, "half_score": self.half_text(),
                "normalised_area": self.area.to_dict() if self.area else None}


def normalised_area(strengths: np.ndarray):
    """The statistic on (reps, L) level means: area / (reference x span)."""
    span = float(strengths[-1] - strengths[0])

    def area(means: np.ndarray) -> np.ndarray:
        trapezoids = 0.5 * (means[:, 1:] + means[:, :-1]) * np.diff(strengths)
        return trapezoids.sum(axis=1) / (means[:, 0] * span)
    return area


def sweep_rows(agg: Aggregate) -> list[SweepRow]:
    by_key: dict[GroupKey, dict[str, ScoreRow]] = {}
    for row in agg.scores:
        by_key.setdefault(row.key, {})[row.condition] = row
    out = []
    for key in sorted(by_key):
        rows = by_key[key]
        factors: dict[str, dict[float, ScoreRow]] = {}
        for cond, row in rows.items():
            level = parse_level(cond)
            if level:
                factors.setdefault(level[0], {})[level[1]] = row
        for factor, levels in sorted(factors.items()):
            if 0.0 in levels:
                ref = f"{factor}@0"
            elif CLEAN in rows:
                ref, levels = CLEAN, {0.0: rows[CLEAN], **levels}
            else:
                continue  # no reference: the table says nothing it cannot back
            if len(levels) < 2:
                continue
            points = tuple((s, levels[s].estimate) for s in sorted(levels))
            reference = points[0][1].mean
            metric = levels[0.0].metric
            defined = informative_clean(reference, metric)
            half = half_score_strength([(s, e.mean) for s, e in points], reference) if defined else None
            area = None
            if defined and agg.per_episode:
                per = [list(agg.per_episode[(key, levels[s].condition)].values()) for s, _ in points]
                x = aligned(per)
                if x.shape[2]:
                    area = statistic_interval(x, normalised_area(np.array([s for s, _ in points])), seed=0)
            out.append(SweepRow(key, metric, factor, ref, points, half, defined, area))
    return out
