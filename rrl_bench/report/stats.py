"""Interval estimates: percentile bootstrap of a mean, and a stratified bootstrap of the IQM.

Resampling unit (rliable's convention, Agarwal et al. 2021): seeds. A task's score is
the mean over its seeds; with two or more seeds an interval resamples seeds, so it
reflects seed-to-seed variation. With a single seed there is nothing to resample across
seeds, so the interval resamples that seed's evaluation episodes instead and covers
evaluation noise only; `Estimate.ci_over` says which one was used.

The suite-level IQM resamples within each task (the strata) independently and then takes
the interquartile mean over all task x seed scores (rliable.metrics.aggregate_iqm).
The intervals are computed here, vectorised, because rliable.library's bootstrap needs
`arch`, whose 7.x release does not import under pandas 3 (and 8.x rejects rliable's call).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats as sps

REPS = 2000  # bootstrap replicates (rliable uses 2000 for its figures)
ALPHA = 0.05  # 95% intervals


@dataclass(frozen=True)
class Estimate:
    mean: float
    ci_low: float
    ci_high: float
    n_seeds: int
    n_episodes: int  # per seed
    ci_over: str  # "seeds" | "episodes" | "none" (a single value: no interval)

    def to_dict(self) -> dict:
        return asdict(self)


def _percentile(stats: np.ndarray, alpha: float) -> tuple[float, float]:
    lo, hi = np.percentile(stats, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return float(lo), float(hi)


def _seed_replicates(matrix: np.ndarray, reps: int, rng: np.random.Generator) -> tuple[np.ndarray, str]:
    """(reps, n_seeds) bootstrapped per-seed scores of one stratum, and the unit resampled."""
    n_seeds, n_eps = matrix.shape
    if n_seeds >= 2:
        seed_scores = matrix.mean(axis=1)
        return seed_scores[rng.integers(0, n_seeds, (reps, n_seeds))], "seeds"
    if n_eps >= 2:
        idx = rng.integers(0, n_eps, (reps, n_eps))
        return matrix[0][idx].mean(axis=1, keepdims=True), "episodes"
    return np.repeat(matrix.mean(axis=1, keepdims=True).T, reps, axis=0), "none"


def _as_matrix(matrix) -> np.ndarray:
    m = np.asarray(matrix, dtype=float)
    if m.ndim != 2 or m.size == 0:
        raise ValueError(f"expected a non-empty (seeds, episodes) matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError("scores contain NaN or infinity")
    return m


def bootstrap_mean(matrix, reps: int = REPS, alpha: float = ALPHA, seed: int = 0) -> Estimate:
    """Mean over seeds of per-seed mean scores; `matrix` is (n_seeds, n_episodes)."""
    m = _as_matrix(matrix)
    rng = np.random.default_rng(seed)
    replicates, unit = _seed_replicates(m, reps, rng)
    mean = float(m.mean(axis=1).mean())
    lo, hi = (mean, mean) if unit == "none" else _percentile(replicates.mean(axis=1), alpha)
    return Estimate(mean, lo, hi, m.shape[0], m.shape[1], unit)


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all values, as rliable defines it."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(scores, dtype=float)))


def stratified_iqm(strata: list, reps: int = REPS, alpha: float = ALPHA, seed: int = 0) -> Estimate:
    """IQM over every (task, seed) score; `strata` is one (n_seeds, n_episodes) matrix per task."""
    if not strata:
        raise ValueError("no tasks to aggregate")
    mats = [_as_matrix(s) for s in strata]
    rng = np.random.default_rng(seed)
    parts = [_seed_replicates(m, reps, rng) for m in mats]
    point = iqm(np.concatenate([m.mean(axis=1) for m in mats]))
    units = {u for _, u in parts}
    if units == {"none"}:
        lo = hi = point
    else:
        stacked = np.concatenate([p for p, _ in parts], axis=1)  # (reps, total runs)
        lo, hi = _percentile(sps.trim_mean(stacked, 0.25, axis=1), alpha)
    unit = "seeds" if "seeds" in units else ("episodes" if "episodes" in units else "none")
    return Estimate(point, lo, hi, min(m.shape[0] for m in mats), min(m.shape[1] for m in mats), unit)
