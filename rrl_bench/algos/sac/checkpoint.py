"""Checkpoints for SAC-family runs: SB3 model + replay buffer + loop state, switched atomically.

train/
  checkpoint.json          pointer to the latest periodic checkpoint (atomic rewrite)
  final.json               pointer to the final one; present = training finished
  periodic-<steps>/        model.zip (SB3: networks, optimizers, temperature, counters),
                           buffer/ (filled part of the replay buffer, its sampling RNG),
                           rng.pt (torch and action-space RNG states), state.json (loop state)
  final-<steps>/           model.zip, encoder.pt (conv encoder weights, pixel methods), state.json

A checkpoint directory is written under a temporary name and renamed; only then does
the pointer move, and older directories are deleted after that. A kill at any moment
leaves the previous checkpoint intact. Periodic checkpoints are taken at episode ends,
so a resumed run restarts the episode that had just been reset: nothing is cut short
and, with the restored RNG states, the run continues as if it had not been stopped.
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import torch

from rrl_bench.util.files import atomic_write_json, read_json


class Checkpointer:
    def __init__(self, train_dir: Path):
        self.dir = Path(train_dir)

    def _pointer(self, kind: str) -> Path:
        return self.dir / ("final.json" if kind == "final" else "checkpoint.json")

    def latest(self, kind: str) -> Path | None:
        """The directory of the last complete checkpoint of this kind ("periodic" | "final")."""
        pointer = self._pointer(kind)
        if not pointer.exists():
            return None
        path = self.dir / read_json(pointer)["dir"]
        return path if path.is_dir() else None

    def save(self, kind: str, steps: int, model, state: dict, buffer=None, encoder=None) -> Path:
        name = f"{kind}-{steps:010d}"
        tmp = self.dir / f".{name}.tmp-{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir(parents=True)
        model.save(tmp / "model.zip")
        if buffer is not None:
            buffer.save(tmp / "buffer")
        if encoder is not None:
            torch.save(encoder.state_dict(), tmp / "encoder.pt")
        torch.save({"torch": torch.get_rng_state(),
                    "action_space": model.action_space.np_random.bit_generator.state}, tmp / "rng.pt")
        (tmp / "state.json").write_text(json.dumps(state))
        final = self.dir / name
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        atomic_write_json(self._pointer(kind), {"dir": name, "steps": steps})
        self._prune(keep=final, final=kind == "final")
        return final

    def _prune(self, keep: Path, final: bool) -> None:
        """Drop superseded checkpoints (all periodic ones once the final exists: buffers are big)."""
        for path in self.dir.iterdir():
            if not path.is_dir() or path == keep:
                continue
            if path.name.startswith("periodic-") or (path.name.startswith(".") and ".tmp-" in path.name):
                shutil.rmtree(path, ignore_errors=True)
        if final:
            self._pointer("periodic").unlink(missing_ok=True)

    @staticmethod
    def state(path: Path) -> dict:
        return json.loads((path / "state.json").read_text())

    @staticmethod
    def restore_rng(path: Path, model) -> None:
        rng = torch.load(path / "rng.pt", weights_only=False)
        torch.set_rng_state(rng["torch"])
        model.action_space.np_random.bit_generator.state = rng["action_space"]
