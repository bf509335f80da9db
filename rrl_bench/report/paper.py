"""Reference rows for leaderboard.csv (source=paper), transcribed from the RRL paper.

Table I (DMC, mean +- std; RAD, CURL, SAC+AE and State SAC are the numbers the paper
quotes from Laskin et al., SAC+RRL and Fixed RAD Encoder are its own 3-seed runs) and the
final success of the released RRL Adroit logs (a range over seeds; see leaderboard.py).
`rrl-bench leaderboard add-paper` appends them (again) with the same escaping as any row.
"""
from __future__ import annotations

YEAR = "2021"
TABLE_I_METHODS = (  # column order of Table I: (method, encoder, weights, n_seeds)
    ("SAC+RRL", "resnet34", "imagenet", 3), ("RAD", "conv", "trained", None),
    ("Fixed RAD Encoder", "conv", "rad-cartpole", 3), ("CURL", "conv", "trained", None),
    ("SAC+AE", "conv", "trained", None), ("State SAC", "none", "none", None),
)
# task -> ((mean, std) per Table I column), at 500K and 100K env steps
TABLE_I = {
    500_000: {
        "dmc/finger-spin": ((422, 102), (947, 101), (789, 190), (926, 45), (884, 128), (923, 211)),
        "dmc/cartpole-swingup": ((357, 85), (863, 9), (875, 1), (845, 45), (735, 63), (848, 15)),
        "dmc/reacher-easy": ((382, 299), (955, 71), (53, 44), (929, 44), (627, 58), (923, 24)),
        "dmc/cheetah-run": ((154, 23), (728, 71), (203, 31), (518, 28), (550, 34), (795, 30)),
        "dmc/walker-walk": ((148, 12), (918, 16), (182, 40), (902, 43), (847, 48), (948, 54)),
        "dmc/cup-catch": ((447, 132), (974, 12), (719, 70), (959, 27), (794, 58), (974, 33)),
    },
    100_000: {
        "dmc/finger-spin": ((135, 67), (856, 73), (655, 104), (767, 56), (740, 64), (811, 46)),
        "dmc/cartpole-swingup": ((192, 19), (828, 27), (840, 34), (582, 146), (311, 11), (835, 22)),
        "dmc/reacher-easy": ((322, 285), (826, 219), (162, 40), (538, 233), (274, 14), (746, 25)),
        "dmc/cheetah-run": ((72, 63), (447, 88), (188, 20), (299, 48), (267, 24), (616, 18)),
        "dmc/walker-walk": ((63, 7), (504, 191), (106, 11), (403, 24), (394, 22), (891, 82)),
        "dmc/cup-catch": ((261, 57), (840, 179), (533, 148), (769, 43), (391, 82), (746, 91)),
    },
}
# Released RRL logs: final success range (%) over seeds; 300 iterations of ~40k samples.
RRL_ADROIT = {"adroit/door": (97.5, 99.0), "adroit/hammer": (97.0, 98.5), "adroit/pen": (87.0, 89.0),
              "adroit/relocate": (86.0, 97.5)}
RRL_ADROIT_STEPS = 12_000_000
RRL_ADROIT_COMPUTE = "38-61 h/run on a GPU machine (released logs)"


def _row(suite, task, method, encoder, weights, metric, mean, lo, hi, n_seeds, steps, compute) -> dict:
    return {"suite": suite, "task": task, "method": method, "encoder": encoder, "weights": weights,
            "condition": "clean", "metric": metric, "mean": float(mean), "ci_low": float(lo), "ci_high": float(hi),
            "n_seeds": n_seeds, "env_steps": steps, "compute": compute, "code_version": "paper", "date": YEAR,
            "source": "paper"}


def paper_rows() -> list[dict]:
    rows = []
    for steps in (100_000, 500_000):
        for task, cells in TABLE_I[steps].items():
            for (method, encoder, weights, n), (mean, std) in zip(TABLE_I_METHODS, cells):
                rows.append(_row("dmc", task, method, encoder, weights, "return", mean, mean - std, mean + std, n,
                                 steps, ""))
    for task, (lo, hi) in RRL_ADROIT.items():
        rows.append(_row("adroit", task, "RRL", "resnet34", "imagenet", "success", (lo + hi) / 2, lo, hi, None,
                         RRL_ADROIT_STEPS, RRL_ADROIT_COMPUTE))
    return rows
