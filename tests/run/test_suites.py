import subprocess
import sys

import pytest

from rrl_bench.run.suites import SuiteError, load_suite, shipped_suites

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
    from rrl_bench.run import trainers

    monkeypatch.setitem(trainers.TRAINERS, "dapg", "rrl_bench.algos.not_written_yet")
    path = _write(tmp_path, GOOD.replace('methods = ["random"]', 'methods = ["DAPG(State)"]'))
    with pytest.raises(SuiteError, match=r"method 'DAPG\(State\)' has no trainer \(algorithm 'dapg': rrl_bench.algos.not_written_yet\)"):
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


SWEEP = GOOD + 'sweep = {factor = "object-color", levels = [0, 0.25, 0.5, 0.75, 1.0]}\n'


def test_a_sweep_expands_to_one_condition_per_level(tmp_path):
    suite = load_suite(str(_write(tmp_path, SWEEP)))
    assert suite.conditions == ("clean", "object-color@0", "object-color@0.25", "object-color@0.5",
                                "object-color@0.75", "object-color@1")
    assert suite.sweeps[0].factor == "object-color" and suite.sweeps[0].levels == (0, 0.25, 0.5, 0.75, 1)
    two = GOOD + '[[sweep]]\nfactor = "texture"\nlevels = [0, 1]\n[[sweep]]\nfactor = "camera-pose"\nlevels = [0, 0.5]\n'
    assert load_suite(str(_write(tmp_path, two))).conditions[1:] == ("texture@0", "texture@1", "camera-pose@0",
                                                                     "camera-pose@0.5")


@pytest.mark.parametrize("sweep, expected", [
    ('sweep = 3', "field 'sweep': expected a table"),
    ('sweep = {factor = "object-color"}', "field 'sweep': missing key 'levels'"),
    ('sweep = {factor = "object-color", levels = [0, 1], steps = 3}', "field 'sweep': unknown key 'steps'"),
    ('sweep = {factor = "fog", levels = [0, 1]}', "unknown condition 'fog'"),
    ('sweep = {factor = "object-color@hard", levels = [0, 1]}', "field 'sweep.factor': expected one condition id"),
    ('sweep = {factor = "object-color", levels = [0, 1.5]}', "strength '1.5' in 'object-color@1.5' is outside [0, 1]"),
    ('sweep = {factor = "object-color", levels = [0.5]}', "field 'sweep.levels': expected a list of at least two"),
    ('sweep = {factor = "object-color", levels = [1, 0]}', "field 'sweep.levels': levels must ascend"),
    ('sweep = {factor = "object-color", levels = [0, 0.5, 0.50]}', "field 'sweep.levels': repeated level"),
    ('sweep = {factor = "object-color", levels = ["low", "high"]}', "field 'sweep.levels': expected a list"),
])
def test_malformed_sweeps_give_one_line_errors(tmp_path, sweep, expected):
    path = _write(tmp_path, GOOD + sweep + "\n")
    with pytest.raises(SuiteError) as err:
        load_suite(str(path))
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(str(path)) and expected in msg
