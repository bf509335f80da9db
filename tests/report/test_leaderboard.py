"""leaderboard.csv: refusal of unofficial rows, concurrent appends, formula escaping, ranking."""
import csv
import json
import multiprocessing as mp
from pathlib import Path

import pytest
from click.testing import CliRunner

from rrl_bench.cli import main
from rrl_bench.report import leaderboard as lb
from rrl_bench.report.paper import paper_rows

from .synth import make_suite

REPO = Path(__file__).resolve().parents[2]


def _cli(*args):
    return CliRunner().invoke(main, ["leaderboard", *map(str, args)])


@pytest.mark.parametrize("kw, reason", [({"profile": "smoke"}, "smoke"), ({"weights": "random"}, "random")])
def test_unofficial_rows_are_refused_unless_allowed(tmp_path, kw, reason):
    results = make_suite(tmp_path / "s", tasks=("adroit/door",), methods=("RRL",), seeds=(0,), **kw)
    board = tmp_path / "lb.csv"
    res = _cli("add", results, "--file", board)
    assert res.exit_code == 1 and reason in res.output and "--allow-unofficial" in res.output
    assert not board.exists()
    res = _cli("add", results, "--file", board, "--allow-unofficial")
    assert res.exit_code == 0, res.output
    rows = lb.read(board)
    assert rows and all(r["source"] == "rrl-bench-unofficial" for r in rows)


def test_official_add_writes_schema_rows_and_skips_duplicates(suite, tmp_path):
    board = tmp_path / "lb.csv"
    assert _cli("add", suite, "--file", board).exit_code == 0
    header = board.read_text().splitlines()[0]
    assert tuple(header.split(",")) == lb.LEADERBOARD_COLUMNS
    rows = lb.read(board)
    assert len(rows) == 2 * 3 * 3  # tasks x methods x conditions
    r = next(r for r in rows if r["method"] == "RRL" and r["condition"] == "clean" and r["task"] == "adroit/door")
    assert (r["suite"], r["encoder"], r["weights"], r["n_seeds"], r["source"]) == (
        "synth-quick", "resnet34", "imagenet", 3, "rrl-bench")
    assert r["env_steps"] == 4000 and "h@4M" in r["compute"] and r["code_version"] == "0.1.0+gabc1234"
    res = _cli("add", suite, "--file", board)
    assert "added 0 rows, skipped 18" in res.output and len(lb.read(board)) == 18


def test_replace_supersedes_the_rows_of_the_same_slot_only(suite, tmp_path):
    board = tmp_path / "lb.csv"
    paper = paper_rows()[0]
    lb.append(board, [paper])
    assert _cli("add", suite, "--file", board).exit_code == 0
    rows = lb.read(board)
    newer = [{**r, "mean": r["mean"] + 1, "n_seeds": 4} for r in rows if r["source"] == "rrl-bench"]
    assert lb.append(board, newer[:2]) == (2, 0, 0)  # without replace: both versions stay
    assert len(lb.read(board)) == 1 + 18 + 2
    assert lb.append(board, newer, replace=True) == (16, 2, 18)
    after = lb.read(board)
    assert len(after) == 1 + 18 and after[0]["source"] == "paper"
    assert all(r["n_seeds"] == 4 for r in after if r["source"] == "rrl-bench")


def _adder(path, worker, batches):
    for b in range(batches):
        lb.append(path, [{**paper_rows()[0], "suite": f"w{worker}", "task": f"t{b}", "mean": float(i)}
                         for i in range(3)])


def test_two_concurrent_adds_lose_no_row(tmp_path):
    board = tmp_path / "lb.csv"
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_adder, args=(str(board), w, 40)) for w in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    rows = lb.read(board)
    assert len(rows) == 2 * 40 * 3
    assert {(r["suite"], r["task"], r["mean"]) for r in rows} == {
        (f"w{w}", f"t{b}", float(i)) for w in range(2) for b in range(40) for i in range(3)}
    assert board.read_text().count("suite,task,method") == 1


def test_formula_like_cells_are_escaped_and_round_trip(tmp_path):
    nasty = ["=HYPERLINK(\"http://x\",\"y\")", "+1+2", "-2+3", "@SUM(A1:A2)", "\tcmd", "\rcmd"]
    rows = [{**paper_rows()[0], "method": m, "mean": -2.5, "ci_low": -3.0} for m in nasty]
    board = tmp_path / "lb.csv"
    lb.append(board, rows)
    with open(board, newline="") as f:
        raw = list(csv.DictReader(f))
    assert [r["method"] for r in raw] == ["'" + m for m in nasty]
    for r in raw:  # no cell at all may start a formula; numbers are plain numbers
        assert not any(v.startswith(("=", "+", "@", "\t", "\r")) for v in r.values())
        assert r["mean"] == "-2.5" and float(r["ci_low"]) == -3.0
    assert [r["method"] for r in lb.read(board)] == nasty
    assert lb.escape_cell("RRL(VAE)") == "RRL(VAE)" and lb.unescape_cell("'plain") == "'plain"


def test_non_numeric_values_are_refused(tmp_path):
    with pytest.raises(lb.LeaderboardError):
        lb.append(tmp_path / "lb.csv", [{**paper_rows()[0], "mean": "=1+1"}])
    assert not (tmp_path / "lb.csv").exists()


def test_show_ranks_within_task_and_condition(suite, tmp_path):
    board = tmp_path / "lb.csv"
    _cli("add", suite, "--file", board)
    res = _cli("show", "--file", board, "--task", "adroit/door", "--condition", "clean")
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("| ") and "rank" not in ln]
    assert len(lines) == 3
    means = [float(ln.split("|")[7]) for ln in lines]
    assert means == sorted(means, reverse=True) and [ln.split("|")[1].strip() for ln in lines] == ["1", "2", "3"]
    assert "no rows" in _cli("show", "--file", board, "--task", "dmc/none").output


def test_committed_leaderboard_holds_the_paper_rows():
    committed = lb.read(REPO / "leaderboard.csv")
    key = lambda r: (r["suite"], r["task"], r["method"], r["env_steps"], r["mean"])  # noqa: E731
    have = {key(r) for r in committed}
    want = [lb.decode_row(dict(zip(lb.LEADERBOARD_COLUMNS, lb.encode_row(r)))) for r in paper_rows()]
    assert {key(r) for r in want} <= have
    assert len(want) == 6 * 6 * 2 + 4
    cup = next(r for r in committed if r["task"] == "dmc/cup-catch" and r["method"] == "RAD" and r["env_steps"] == 1e5)
    assert (cup["mean"], cup["ci_low"], cup["ci_high"], cup["source"]) == (840.0, 661.0, 1019.0, "paper")


@pytest.fixture
def cpu_profile(monkeypatch):
    """The `cpu` profile (official); a stand-in where this checkout's profiles do not have it yet."""
    from rrl_bench.core.profiles import PROFILES, Profile

    if "cpu" not in PROFILES:
        monkeypatch.setitem(PROFILES, "cpu", Profile("cpu", "stand-in", 25, 128, None, True, 0))
    assert PROFILES["cpu"].official


def test_joined_reference_rows_are_official_and_show_beside_the_papers(cpu_profile, tmp_path):
    root = tmp_path / "reference"
    methods = ("RRL(EfficientNet-Lite0)", "DAPG(State)")
    make_suite(root, suite="door", profile="cpu", tasks=("adroit/door",), methods=methods, seed=1)
    make_suite(root, suite="hammer", profile="cpu", tasks=("adroit/hammer",), methods=methods, seed=2)
    res = CliRunner().invoke(main, ["report", str(root), "--join", "--name", "reference", "--out",
                                    str(root / "report"), "--no-gallery", "--reps", "200"])
    assert res.exit_code == 0, res.output
    board = tmp_path / "lb.csv"
    assert _cli("add-paper", "--file", board).exit_code == 0
    res = _cli("add", root / "report" / "results.json", "--file", board)  # no --allow-unofficial needed
    assert res.exit_code == 0, res.output
    ours = [r for r in lb.read(board) if r["suite"] == "reference-cpu"]
    assert len(ours) == 2 * 2 * 3 and {r["source"] for r in ours} == {"rrl-bench"}
    rrl = next(r for r in ours if (r["task"], r["method"], r["condition"]) == ("adroit/door", methods[0], "clean"))
    assert (rrl["weights"], rrl["n_seeds"], rrl["encoder"]) == ("imagenet", 3, "efficientnet_lite0")
    res = _cli("show", "--file", board, "--task", "adroit/door", "--condition", "clean")
    lines = [ln for ln in res.output.splitlines() if ln.startswith("| ") and "rank" not in ln]
    cells = [[c.strip() for c in ln.split("|")[1:-1]] for ln in lines]
    assert {(c[4], c[10]) for c in cells} == {("RRL", "paper"), (methods[0], "rrl-bench"), ("DAPG(State)", "rrl-bench")}
    assert [c[0] for c in cells] == ["1", "2", "3"]  # one ranking: the paper's row and ours side by side


def test_an_official_profile_the_leaderboard_does_not_know_by_name_is_accepted(monkeypatch, tmp_path):
    from rrl_bench.core.profiles import PROFILES, Profile

    monkeypatch.setitem(PROFILES, "lab-2026", Profile("lab-2026", "a lab's own budget", 10, 128, None, True, 0))
    results = make_suite(tmp_path / "s", profile="lab-2026", tasks=("adroit/door",), methods=("RRL",), seeds=(0,))
    board = tmp_path / "lb.csv"
    res = _cli("add", results, "--file", board)
    assert res.exit_code == 0, res.output
    assert {r["source"] for r in lb.read(board)} == {"rrl-bench"}
