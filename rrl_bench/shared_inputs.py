"""Inputs that several runs share (demo sets, trained VAEs), built once before runs start.

Every method of a task reads the same cached demo set, and RRL(VAE) the same cached VAE.
Built lazily inside parallel workers, each worker would build its own copy at once (the
pen expert alone takes minutes). The executors call `prepare` in the driver first, so the
runs only ever load. The builders also lock their cache entry, so two separate commands
on one store wait for each other rather than build twice.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from rrl_bench.methods import get_method
from rrl_bench.profiles import PROFILES
from rrl_bench.store import RunSpec
from rrl_bench.tasks import get_task

DEMO_SEED = 0  # one demo set per task, shared by every method (as the paper's 25 demos)


@dataclass(frozen=True)
class DemoSetInput:
    task: str
    n: int

    @property
    def label(self) -> str:
        return f"demos {self.task} (n={self.n})"

    def build(self, store_root: Path, workers: int) -> None:
        from rrl_bench.demos import get_demos

        get_demos(self.task, self.n, seed=DEMO_SEED, cache_dir=store_root / "_demos", workers=workers,
                  progress=True)


@dataclass(frozen=True)
class VAEInput:
    task: str
    profile: str

    @property
    def label(self) -> str:
        return f"vae {self.task} ({self.profile})"

    def build(self, store_root: Path, workers: int) -> None:
        from rrl_bench.algos.vae_encoder import vae_entry

        vae_entry(get_task(self.task), PROFILES[self.profile], store_root, progress=True)


def shared_inputs(spec: RunSpec) -> list:
    """What this run reads that other runs may read too, in build order (demos before the VAE)."""
    method, task = get_method(spec.method), get_task(spec.task)
    if task.family == "dmc":  # no expert demonstrations on DMC; the VAE trains on random actions
        return [VAEInput(task.id, spec.profile)] if method.encoder == "vae" else []
    needs = []
    if method.algorithm in ("dapg", "bc") and method.demos:
        from rrl_bench.algos.dapg import config_for

        needs.append(DemoSetInput(task.id, config_for(spec.profile, task.id, method.needs_pixels).n_demos))
    elif method.algorithm == "sac" and method.demos:
        from rrl_bench.algos.sac import input_kind
        from rrl_bench.algos.sac_config import config_for

        needs.append(DemoSetInput(task.id, config_for(spec.profile, task, input_kind(method.observations)).n_demos))
    if method.encoder == "vae":
        from rrl_bench.algos.dapg import config_for

        needs += [DemoSetInput(task.id, config_for(spec.profile, task.id, pixels=True).n_demos),
                  VAEInput(task.id, spec.profile)]
    return list(dict.fromkeys(needs))


def prepare(specs: list[RunSpec], store_root: str | Path, workers: int = 1, progress: bool = True) -> list:
    """Build every shared input the specs need, each once; returns what was built or found."""
    needs = list(dict.fromkeys(n for spec in specs for n in shared_inputs(spec)))
    needs.sort(key=lambda n: isinstance(n, VAEInput))  # a VAE replays demos, so demos come first
    for need in tqdm(needs, desc="shared inputs", unit="input", disable=not progress or not needs):
        need.build(Path(store_root), workers)
    return needs
