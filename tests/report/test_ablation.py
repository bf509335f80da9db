"""The ablation table: a variant beside the method it changes, on synthetic suites with a known answer."""
from __future__ import annotations

import pytest

from rrl_bench.report import write_report
from rrl_bench.report.load import join, load_sources
from rrl_bench.report.summary import build

from .synth import make_suite

REF, FLOOR = "RRL(EfficientNet-Lite0)", "RRL(EfficientNet-Lite0, floored scale)"
CONDS = ("clean", "light-position", "object-color")


def _ablations(path, reps=500):
    results, root = join(load_sources([path]))
    return build(results, root, reps=reps)[0]["ablations"]


@pytest.mark.parametrize("removed", [0.5, 0.0])
def test_the_share_of_the_drop_a_variant_removes_is_recovered(tmp_path, removed):
    """The reference loses 40 points under every distractor; the variant loses 40 x (1 - removed)
    from a clean 5 points lower: d and the share come back within their intervals."""
    path = make_suite(tmp_path, tasks=("adroit/hammer",), methods=(REF, FLOOR), conditions=CONDS, episodes=200,
                      base={REF: 0.95, FLOOR: 0.9}, drop={REF: 0.4, FLOOR: 0.4 * (1 - removed)})
    rows = {r["condition"]: r for r in _ablations(path)}
    assert set(rows) == set(CONDS) and {r["variant"] for r in rows.values()} == {FLOOR}
    clean = rows["clean"]["difference"]
    assert clean["ci_low"] <= -5 <= clean["ci_high"] and rows["clean"]["share"] is None
    for cond in CONDS[1:]:
        d, r = rows[cond]["difference"], rows[cond]
        assert d["ci_low"] <= 40 * removed <= d["ci_high"], (cond, d)
        assert r["reference_value"]["mean"] < -30 and abs(r["share"] - removed) < 0.2
        assert d["n_seeds"] == 3 and r["pairing"].startswith("3 seed(s) paired")


def test_no_ablation_without_both_methods_and_the_table_in_the_report(tmp_path):
    assert _ablations(make_suite(tmp_path / "a", tasks=("adroit/door",), methods=(FLOOR, "DAPG(State)"),
                                 conditions=CONDS, base={FLOOR: 0.8})) == []
    path = make_suite(tmp_path / "b", tasks=("adroit/door",), methods=(REF, FLOOR), conditions=CONDS,
                      base={FLOOR: 0.8})
    md = (write_report(path.parent, tmp_path / "r", gallery=False, reps=200).parent / "report.md").read_text()
    assert "## Ablations: a variant beside the method it changes" in md
    assert f"{FLOOR} vs {REF}" in md and "input scale floored at 0.01" in md
