"""The DAPG authors' released Adroit policies as demonstrators (the default Adroit experts).

    python -m rrl_bench.demos.experts.released ../shared/third_party/hand_dapg   # re-convert

The weights are the four policies of the hand_dapg release (`dapg/policies/*-v0.pickle`),
converted once by `rrl_bench.demos.mjrl_policy` into `released/<task>.npz` beside this file
(source, commit and Apache-2.0 licence in `released/README.md` and in each file's meta).
The expert is Markovian: its action is the policy's mean for the state observation the
learner also sees, clipped to the action space, so behaviour cloning can imitate it.
"""
from __future__ import annotations

import hashlib
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np

from rrl_bench.demos.mjrl_policy import PolicyWeights, load_policy, read_mjrl_pickle, save_policy

WEIGHTS_DIR = Path(__file__).with_name("released")
TASKS = ("door", "hammer", "pen", "relocate")
SOURCE = {"source_repo": "aravindr93/hand_dapg", "source_commit": "9a1de23df6574e1b94e1da742e3326eb1f61c013",
          "source_path": "dapg/policies/{task}-v0.pickle", "licence": "Apache-2.0",
          "authors": "Rajeswaran, Kumar, Gupta, Vezzani, Schulman, Todorov, Levine (RSS 2018)"}


@lru_cache(maxsize=None)
def _weights(task: str) -> tuple[PolicyWeights, str]:
    path = WEIGHTS_DIR / f"{task}.npz"
    return load_policy(path), hashlib.sha256(path.read_bytes()).hexdigest()


class ReleasedPolicyExpert:
    """Mean action of the released DAPG policy for `adroit/<task>`."""

    def __init__(self, task: str):
        self.policy, digest = _weights(task)
        self.name = f"hand_dapg/{task}-v0 (released DAPG policy, mean action)"
        self.version = f"npz-{digest[:12]}"

    def reset(self, env) -> None:  # stateless
        pass

    def act(self, env) -> np.ndarray:
        action = self.policy.mean_action(env.sim.state())
        return np.clip(action, env.action_space.low, env.action_space.high)


def make_released_expert(task_id: str, seed: int) -> ReleasedPolicyExpert:
    task = task_id.split("/", 1)[1]
    if task not in TASKS:
        raise NotImplementedError(f"no released policy for {task_id}")
    return ReleasedPolicyExpert(task)


def convert_release(src_dir: str | Path, out_dir: str | Path = WEIGHTS_DIR) -> list[Path]:
    """Convert the four release pickles into project npz files with their provenance."""
    out = []
    for task in TASKS:
        meta = {k: v.format(task=task) for k, v in SOURCE.items()}
        out.append(save_policy(read_mjrl_pickle(Path(src_dir) / f"{task}-v0.pickle"), Path(out_dir) / f"{task}.npz",
                               meta))
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: python -m rrl_bench.demos.experts.released HAND_DAPG_DIR")
    for p in convert_release(sys.argv[1]):
        print(f"wrote {p}")
