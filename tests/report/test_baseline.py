"""The committed CI baseline matches the smoke suite it gates."""
import json
from pathlib import Path

from rrl_bench.report.compare import load_scores
from rrl_bench.run.suites import load_suite

BASELINE = Path(__file__).resolve().parents[2] / "reports" / "baselines" / "smoke.json"


def test_smoke_baseline_covers_the_smoke_suite():
    suite = load_suite("smoke", check_available=False)
    data = json.loads(BASELINE.read_text())
    scores = load_scores(BASELINE)
    have = {(s["task"], s["method"], s["condition"], s["profile"]) for s in scores}
    want = {(t, m, c, suite.profile) for t in suite.tasks for m in suite.methods for c in suite.conditions}
    assert have == want, f"stale baseline; regenerate with: {data['regenerate']}"
    assert data["official"] is False and data["suite_id"] == suite.suite_id
