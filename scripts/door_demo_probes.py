"""[door] probes of the 25 human door demos against the released door policy's: cheap, state only.

    python scripts/door_demo_probes.py hinge              # both sets: how far the demos and BC on them open the door
    python scripts/door_demo_probes.py dapg traj200 STORE # DAPG(State, human demos), 20 x 200 trajectories, seed 0
    python scripts/door_demo_probes.py dapg dense STORE   # the same, 20 x 100, sign-corrected dense reward

`hinge`: the max door hinge angle of each demo (from its restored states) and of each closed-loop
episode of the paper's BC (5 epochs, BC seeds 0-2, 20 reset seeds each) on that set; the task's
success needs >= 1.35 rad on more than 25 steps. `dapg`: one run in STORE with the cpu profile's
DAPG config changed as named (a config of its own: its run id differs from the reference runs');
its sampled success per iteration is in STORE's curve.csv.
"""
from __future__ import annotations

import dataclasses
import sys

import mujoco
import numpy as np
import torch

import rrl_bench
from rrl_bench.algos.dapg import config as dapg_config
from rrl_bench.algos.dapg.bc_probe import train_bc
from rrl_bench.core import methods
from rrl_bench.demos import get_demos
from rrl_bench.util import seeding


def hinge(source: str) -> str:
    torch.set_num_threads(1)
    ds = get_demos("adroit/door", 25, source=source)
    env = rrl_bench.make("adroit/door", pixels=False)
    model = env.sim.model
    adr = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "door_hinge")]
    demos = []
    for ep in ds.episodes:
        angles = []
        for t in range(ep.length + 1):
            env.sim.set_sim_state(ep.sim_state(t))
            angles.append(float(env.sim.data.qpos[adr]))
        demos.append(max(angles))
    bc = []
    for s in (0, 1, 2):
        policy = train_bc(ds, 5, s)
        for i in range(20):
            obs, _ = env.reset(seed=seeding.episode_seed(0, i, "bc-probe-eval"))
            best = 0.0
            for _ in range(env.horizon):
                obs, _, terminated, truncated, _ = env.step(policy.act(obs["state"][None].astype(np.float32), rng=None)[0])
                best = max(best, float(env.sim.data.qpos[adr]))
                if terminated or truncated:
                    break
            bc.append(best)
    q = lambda a: np.round(np.percentile(a, [10, 50, 90]), 2).tolist()  # noqa: E731
    return (f"{source}: demos' max hinge p10/50/90 {q(demos)} rad, >= 1.35 in {sum(a >= 1.35 for a in demos)}/25; "
            f"BC closed loop (3 seeds x 20) p10/50/90 {q(bc)}, >= 1.0 in {sum(a >= 1.0 for a in bc)}/60, "
            f">= 1.35 in {sum(a >= 1.35 for a in bc)}/60")


def dapg(probe: str, store: str) -> None:
    from rrl_bench.cli import entry

    cfg = dapg_config.CONFIGS[("cpu", "state")]
    method = methods.METHODS["DAPG(State, human demos)"]
    if probe == "traj200":  # the paper's trajectories per iteration
        dapg_config.CONFIGS[("cpu", "state")] = dataclasses.replace(cfg, iterations=20, trajectories=200)
    elif probe == "dense":  # the sign-corrected dense reward (as RRL(Dense))
        dapg_config.CONFIGS[("cpu", "state")] = dataclasses.replace(cfg, iterations=20)
        method = dataclasses.replace(method, id="DAPG(State, human demos, dense)", reward="dense")
        methods.METHODS[method.id] = method
    else:
        raise SystemExit(f"unknown probe {probe!r}: traj200 or dense")
    suite = f"{store}/door-human-{probe}.toml"
    with open(suite, "w") as f:
        f.write(f'name = "door-human-{probe}"\nprofile = "cpu"\ntasks = ["adroit/door"]\nmethods = ["{method.id}"]\n'
                'seeds = [0]\nconditions = ["clean"]\n')
    sys.argv = ["rrl-bench", "run", "--suite", suite, "--store", store, "--workers", "1", "--no-report"]
    entry()


if __name__ == "__main__":
    if sys.argv[1:2] == ["hinge"]:
        print(hinge("human"))
        print(hinge("default"))
    elif sys.argv[1:2] == ["dapg"] and len(sys.argv) == 4:
        import os

        os.makedirs(sys.argv[3], exist_ok=True)
        dapg(sys.argv[2], sys.argv[3])
    else:
        raise SystemExit(__doc__)
