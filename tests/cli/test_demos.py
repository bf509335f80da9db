import pickle

import numpy as np
from click.testing import CliRunner

import rrl_bench
from rrl_bench.cli.demos import cli
from rrl_bench.demos.format import load_demos

from demo_helpers import RandomExpert


def test_generate_then_reuse_then_show(tmp_path):
    runner = CliRunner()
    args = ["generate", "--task", "mjrl/reacher", "--n", "2", "--seed", "4", "--cache-dir", str(tmp_path)]
    first = runner.invoke(cli, args)
    assert first.exit_code == 0, first.output
    assert "wrote" in first.output and "2 demos from metaworld.policies.SawyerReachV3Policy" in first.output
    again = runner.invoke(cli, [*args, "--out", str(tmp_path / "copy.h5")])
    assert again.exit_code == 0 and "reused" in again.output
    shown = runner.invoke(cli, ["show", str(tmp_path / "copy.h5")])
    assert shown.exit_code == 0, shown.output
    assert "2 episodes, length min/mean/max 150/150.0/150" in shown.output and "success rate 100%" in shown.output
    assert "source: expert metaworld.policies.SawyerReachV3Policy" in shown.output
    assert len([ln for ln in shown.output.splitlines() if ln.strip().endswith(tuple("0123456789")) and " yes " in ln]) == 2


def test_dmc_generate_and_bad_files_fail_with_one_line(tmp_path):
    runner = CliRunner()
    res = runner.invoke(cli, ["generate", "--task", "dmc/walker-walk", "--cache-dir", str(tmp_path)])
    assert res.exit_code != 0 and "no DMC demonstrations" in res.output and len(res.output.strip().splitlines()) == 1
    (tmp_path / "bad.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 50)
    res = runner.invoke(cli, ["show", str(tmp_path / "bad.h5")])
    assert res.exit_code != 0 and len(res.output.strip().splitlines()) == 1


def test_import_pickle_writes_a_loadable_set(tmp_path):
    env = rrl_bench.make("adroit/hammer", pixels=False)
    obs, _ = env.reset(seed=0)
    init = {k: v for k, v in env.sim.get_sim_state().items() if k != "obs"}
    expert = RandomExpert(0)
    actions = np.array([expert.act(env) for _ in range(5)], np.float32)
    (tmp_path / "hammer-v0_demos.pickle").write_bytes(pickle.dumps([{"actions": actions, "init_state_dict": init}]))
    out = tmp_path / "hammer.h5"
    res = CliRunner().invoke(cli, ["import", str(tmp_path / "hammer-v0_demos.pickle"), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "source: dataset hammer-v0_demos.pickle (hand_dapg-pickle" in res.output
    ds = load_demos(out)
    assert ds.task_id == "adroit/hammer" and ds.episodes[0].length == 5


def test_mounted_under_the_main_cli():
    from rrl_bench.cli import main

    res = CliRunner().invoke(main, ["demos", "--help"])
    assert res.exit_code == 0 and all(cmd in res.output for cmd in ("generate", "import", "show"))
