"""Kept policies of runs: written once a run has trained, loaded to evaluate it again later.

    <run dir>/policy.safetensors     (format: rrl_bench.algos.artifact)
    agent = load_policy(path)        acts exactly as the trained agent did

A run can then be evaluated under a condition it never saw (`rrl-bench evaluate`) without its
training files.
"""
from __future__ import annotations

import importlib
import json
from pathlib import Path

import torch

from rrl_bench.algos.artifact import PolicyFileError, read
from rrl_bench.core.store import RunSpec

POLICY_FILE = "policy.safetensors"

# artifact family -> the module whose from_artifact(tensors, meta, device) rebuilds it
FAMILIES = {
    "random": "rrl_bench.algos.random_policy",
    "dapg": "rrl_bench.algos.dapg.trainer",
    "sac": "rrl_bench.algos.sac.trainer",
}

__all__ = ["POLICY_FILE", "PolicyFileError", "export_policy", "load_policy", "policy_meta", "policy_path", "spec_of"]


def policy_path(run_dir: Path | str) -> Path:
    return Path(run_dir) / POLICY_FILE


def export_policy(agent, run_dir: Path | str, spec: RunSpec) -> Path | None:
    """Write the run's kept policy unless it has one already; None for an agent that cannot export."""
    path = policy_path(run_dir)
    if path.exists() or not hasattr(agent, "export"):
        return None
    # torch's thread count: matmul and conv sums may split differently with another one
    meta = {"run": json.loads(spec.canonical()), "run_id": spec.run_id, "torch_threads": torch.get_num_threads()}
    return agent.export(path, meta)


def policy_meta(path: Path | str) -> dict:
    """The metadata of a policy file (PolicyFileError when missing or corrupt)."""
    return read(path)[1]


def load_policy(path: Path | str, device: str = "cpu"):
    """The Agent a kept policy holds; PolicyFileError (one line) for a missing or corrupt file."""
    tensors, meta = read(path)
    module = FAMILIES.get(meta.get("family"))
    if module is None:
        raise PolicyFileError(f"{path}: unknown policy family {meta.get('family')!r} (known: {', '.join(FAMILIES)})")
    try:
        return importlib.import_module(module).from_artifact(tensors, meta, device)
    except PolicyFileError as exc:
        raise PolicyFileError(f"{path}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:  # metadata that does not say what the family needs
        raise PolicyFileError(f"{path}: malformed policy metadata ({type(exc).__name__}: {exc})") from None


def spec_of(meta: dict) -> RunSpec:
    """The RunSpec a policy file was trained as."""
    fields = RunSpec.__dataclass_fields__
    return RunSpec(**{k: v for k, v in meta["run"].items() if k in fields})
