"""Bootstrap intervals: nominal coverage on synthetic data, and the IQM against rliable's."""
import numpy as np
import pytest
from rliable import metrics

from rrl_bench.report.stats import bootstrap_mean, stratified_iqm

TRIALS = 300


def _coverage(draw, truth, reps=1000):
    hits = 0
    for t in range(TRIALS):
        est = bootstrap_mean(draw(np.random.default_rng(t)), reps=reps, seed=t)
        hits += est.ci_low <= truth <= est.ci_high
    return hits / TRIALS


def test_seed_interval_covers_true_mean_at_nominal_rate():
    # 20 seeds, each with its own true score (seed effect) plus 10 noisy episodes
    def draw(rng):
        seed_means = rng.normal(60.0, 8.0, 20)
        return seed_means[:, None] + rng.normal(0, 5.0, (20, 10))

    cov = _coverage(draw, 60.0)
    assert 0.89 <= cov <= 0.985, cov  # percentile bootstrap runs slightly under 95% at n=20


def test_single_seed_interval_resamples_episodes_and_covers():
    p = 0.4

    def draw(rng):
        return 100.0 * (rng.random((1, 80)) < p)

    cov = _coverage(draw, 100 * p)
    assert 0.89 <= cov <= 0.985, cov
    assert bootstrap_mean(draw(np.random.default_rng(0))).ci_over == "episodes"


def test_seed_interval_reflects_seed_spread_not_episode_count():
    # no episode noise at all: the interval must still be wide because seeds disagree
    m = np.repeat(np.array([[10.0], [50.0], [90.0]]), 20, axis=1)
    est = bootstrap_mean(m)
    assert est.ci_over == "seeds" and est.mean == pytest.approx(50.0)
    assert est.ci_high - est.ci_low > 30


def test_single_value_has_no_interval():
    est = bootstrap_mean([[42.0]])
    assert (est.mean, est.ci_low, est.ci_high, est.ci_over) == (42.0, 42.0, 42.0, "none")


@pytest.mark.parametrize("bad", [[], [[np.nan, 1.0]], [1.0, 2.0]])
def test_bad_matrices_are_refused(bad):
    with pytest.raises(ValueError):
        bootstrap_mean(bad)


def test_stratified_iqm_matches_rliable_point_and_brackets_it():
    rng = np.random.default_rng(1)
    strata = [rng.random((5, 4)) for _ in range(6)]  # 6 tasks x 5 seeds
    est = stratified_iqm(strata)
    seed_scores = np.stack([s.mean(axis=1) for s in strata], axis=1)  # (seeds, tasks) as rliable takes it
    assert est.mean == pytest.approx(metrics.aggregate_iqm(seed_scores))
    assert est.ci_low <= est.mean <= est.ci_high and est.ci_high > est.ci_low
    assert est.ci_over == "seeds"


def test_stratified_iqm_covers_true_iqm():
    # every task's seed scores come from the same normal: the true IQM is its mean
    hits = 0
    for t in range(150):
        rng = np.random.default_rng(100 + t)
        strata = [rng.normal(0.5, 0.1, (5, 1)) for _ in range(8)]
        est = stratified_iqm(strata, reps=1000, seed=t)
        hits += est.ci_low <= 0.5 <= est.ci_high
    assert 0.85 <= hits / 150 <= 0.995, hits / 150
