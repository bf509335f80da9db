import subprocess
import sys

import pytest

from rrl_bench.suites import SuiteError, load_suite, shipped_suites

GOOD = """
name = "t"
profile = "smoke"
tasks = ["dmc/cartpole-swingup"]
methods = ["random"]
seeds = [0]
conditions = ["clean"]
"""


def _write(tmp_path, text):
    path = tmp_path / "suite.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, expected", [
    (GOOD.replace('tasks = ["dmc/cartpole-swingup"]', 'tasks = ["adroit/dor"]'),
     "field 'tasks': unknown value 'adroit/dor'"),
    (GOOD.replace('methods = ["random"]', 'methods = ["RRL2"]'), "field 'methods': unknown value 'RRL2'"),
    (GOOD.replace('profile = "smoke"', 'profile = "huge"'), "field 'profile': unknown profile 'huge'"),
    (GOOD.replace('seeds = [0]', 'seeds = [-1]'), "field 'seeds': must be a non-empty list of non-negative integers"),
    (GOOD.replace('seeds = [0]', 'seeds = "0"'), "field 'seeds'"),
    (GOOD.replace('conditions = ["clean"]', 'conditions = ["fog"]'), "field 'conditions': unknown condition 'fog'"),
    (GOOD.replace('conditions = ["clean"]', 'conditions = []'), "field 'conditions': must not be empty"),
    (GOOD.replace('name = "t"\n', ''), "field 'name': missing (required)"),
    (GOOD + 'budget = 3\n', "field 'budget': unknown field"),
    (GOOD.replace('tasks = ["dmc/cartpole-swingup"]', 'tasks = "dmc/cartpole-swingup"'), "field 'tasks': must be a list of strings"),
    (GOOD.replace('seeds = [0]', 'seeds = [0, 0]'), "field 'seeds': duplicate entries"),
    (GOOD + 'eval_episodes = 0\n', "field 'eval_episodes': must be a positive integer"),
    (GOOD.replace('profile = "smoke"', 'profile = smoke'), "not valid TOML"),
])
def test_malformed_suites_give_one_line_errors(tmp_path, text, expected):
    path = _write(tmp_path, text)
    with pytest.raises(SuiteError) as err:
        load_suite(str(path))
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(str(path)) and expected in msg


def test_method_not_available_yet_is_named(tmp_path, monkeypatch):
    from rrl_bench import methods

    monkeypatch.setitem(methods.ALGORITHMS, "dapg", ("rrl_bench.algos.not_written_yet", "[dapg]"))
    path = _write(tmp_path, GOOD.replace('methods = ["random"]', 'methods = ["DAPG(State)"]'))
    with pytest.raises(SuiteError, match=r"method 'DAPG\(State\)' is not available yet \(its algorithm comes with \[dapg\]\)"):
        load_suite(str(path))


def test_cli_rejects_bad_suite_with_exit_code_and_no_work(tmp_path):
    path = _write(tmp_path, GOOD.replace('tasks = ["dmc/cartpole-swingup"]', 'tasks = ["nope/x"]'))
    store = tmp_path / "store"
    out = subprocess.run([sys.executable, "-m", "rrl_bench.cli", "run", "--suite", str(path), "--store", str(store)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].startswith("Error: ")
    assert "field 'tasks': unknown value 'nope/x'" in out.stderr
    assert not store.exists(), "validation must happen before any work"


def test_shipped_suites_parse_and_smoke_is_small():
    suites = {s.name: s for s in shipped_suites()}
    assert {"smoke", "adroit-distractors", "adroit", "mjrl", "dmc"} <= set(suites)
    assert suites["smoke"].profile == "smoke"
    assert set(suites["adroit-distractors"].tasks) == {"adroit/pen", "adroit/door", "adroit/hammer", "adroit/relocate"}
