"""An external policy for `rrl-bench evaluate --policy module:factory` (docs/evaluate-your-own.md).

    rrl-bench evaluate --policy examples.external_policy:door_expert --task adroit/door \
        --conditions clean,object-color,sensor-noise --episodes 25 --store my-policies

A factory returns an object with act(obs) -> action for one observation dict as
`rrl_bench.make` returns it. Here the object wraps a policy checked in with the reference
results (door DAPG(State), seed 0), so its numbers can be compared with the built-in
evaluator's (`rrl-bench evaluate --policy <that file>`); your own factory would load your
network instead.
"""
import hashlib
from pathlib import Path

import numpy as np

POLICY = Path(__file__).resolve().parents[1] / "reports/reference/_store/f79c823e32435186/policy.safetensors"


class DoorExpert:
    needs_pixels = False  # it reads `state` only: no frames need rendering

    def __init__(self, path: Path = POLICY):
        from rrl_bench.run.policies import load_policy

        self.agent = load_policy(path)
        # what the weights are: a new checkpoint behind the same code is then a new run (--store)
        self.identity = hashlib.sha256(path.read_bytes()).hexdigest()

    def act(self, obs: dict) -> np.ndarray:
        return self.agent.act({k: v[None] for k, v in obs.items()})[0]


def door_expert() -> DoorExpert:
    return DoorExpert()
