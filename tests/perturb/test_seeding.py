"""Episode parameters come from (reset seed, condition) only: same in every process."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from .conftest import build

CASES = [("adroit/door", "all-visual@hard"), ("dmc/walker-walk", "all-visual"),
         ("mjrl/reacher", "random-object@hard+sensor-dropout"), ("dmc/cup-catch", "light-position+object-color")]
SEEDS = [0, 7, 123456]

SCRIPT = """
import json, sys
import rrl_bench
from rrl_bench.envs.factory import make
out = {}
for task, cond in json.loads(sys.argv[1]):
    env = make(task, condition=cond, pixels=False)
    out[task + "|" + cond] = [env.reset(seed=s)[1]["condition_params"] for s in json.loads(sys.argv[2])]
    env.close()
print(json.dumps(out))
"""


def params_here():
    out = {}
    for task, cond in CASES:
        env = build(task, cond, pixels=False)
        out[f"{task}|{cond}"] = [env.reset(seed=s)[1]["condition_params"] for s in SEEDS]
        env.close()
    return json.loads(json.dumps(out))


def test_parameters_identical_across_processes():
    here = params_here()
    proc = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(CASES), json.dumps(SEEDS)],
                          capture_output=True, text=True, timeout=300, check=True)
    there = json.loads(proc.stdout.strip().splitlines()[-1])
    assert there == here


def test_parameters_depend_on_seed_and_condition_only():
    env = build("adroit/hammer", "all-visual", pixels=False)
    a = [env.reset(seed=s)[1]["condition_params"] for s in (3, 4, 3)]
    assert a[0] == a[2] and a[0] != a[1]  # a previous episode leaves nothing behind
    assert env.episode_params == a[2]
    env2 = build("adroit/hammer", "all-visual", pixels=False)
    assert env2.reset(seed=4)[1]["condition_params"] == a[1]
    other = build("adroit/hammer", "all-visual@hard", pixels=False)
    assert other.reset(seed=3)[1]["condition_params"] != a[0]
    for e in (env, env2, other):
        e.close()


def test_model_fields_follow_the_parameters_and_restore():
    env = build("adroit/door", "all-visual", pixels=False)
    m = env.sim.model
    pristine = {f: getattr(m, f).copy() for f in ("light_pos", "light_dir", "geom_rgba", "mat_rgba", "geom_size")}
    params = env.reset(seed=1)[1]["condition_params"]
    light = params["light_position"]["lights"][0]
    assert np.allclose(m.light_pos[0], light["pos"])
    assert np.allclose(m.light_dir[0], params["light_direction"]["lights"][0]["dir"])
    env.active_condition.scene.restore()
    for f, v in pristine.items():
        assert np.array_equal(getattr(m, f), v), f
    env.close()
