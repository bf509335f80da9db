"""Count the training FLOPs of a finished SAC-family run that was trained before runs counted them.

    python scripts/recount_sac_flops.py reports/reference/_store/<run-id> [--write]

FLOPs depend on the networks' shapes and batch sizes, not on their weights, so a fresh model
at the run's config is counted the way the trainer counts (`training_flops`: one update round
with the actor step and one without, one CURL step, one policy forward, all on the real update
code), then scaled by the updates, CURL steps and env steps the run recorded. `--write` puts
the result in the run's provenance.json as `flops`, with `recounted` saying how it was made.
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv

from rrl_bench.core.context import RunContext
from rrl_bench.algos.sac import trainer as sac
from rrl_bench.algos.sac.config import config_for
from rrl_bench.algos.sac.obs import SacTrainEnv
from rrl_bench.core.methods import get_method
from rrl_bench.core.profiles import PROFILES
from rrl_bench.core.store import RunSpec, RunStore
from rrl_bench.util.files import atomic_write_json
from rrl_bench.tasks import get_task
from rrl_bench.envs.factory import make


def recount(run_dir: Path) -> dict:
    spec_d, prov = (json.loads((run_dir / f).read_text()) for f in ("spec.json", "provenance.json"))
    for key in ("updates", "contrastive_steps", "env_steps"):
        if key not in prov:
            raise SystemExit(f"{run_dir}: provenance.json has no {key!r}: not a finished SAC-family run")
    spec = RunSpec(spec_d["task"], spec_d["method"], spec_d["seed"], spec_d["profile"], spec_d["encoder_weights"])
    with tempfile.TemporaryDirectory() as root:
        ctx = RunContext(spec, get_method(spec.method), get_task(spec.task), PROFILES[spec.profile],
                         RunStore(root).begin(spec))
        variant = ctx.method.option("variant")
        cfg = config_for(spec.profile, ctx.task, sac.input_kind(ctx.method.observations))
        encoder = sac._frozen_encoder(ctx) if variant == "features" else None
        view = sac.make_view(ctx, cfg, sac.raw_space(ctx), encoder)
        horizon = ctx.profile.horizon(ctx.task.horizon)
        env = SacTrainEnv(make(spec.task, image_size=ctx.profile.image_size, pixels=view.needs_pixels,
                               shadow_size=ctx.profile.shadow_size, horizon=horizon), view, 0)
        vec = DummyVecEnv([lambda: env])
        try:
            model = sac._new_model(ctx, cfg, variant, view, vec, horizon)
            model.set_logger(Logger(None, []))
            model.contrastive_steps = min(model.contrastive_steps, 1)  # one CURL step is counted, then scaled
            obs, rng = vec.reset(), np.random.default_rng(0)
            for _ in range(cfg.batch_size + 1):
                action = rng.uniform(-1, 1, (1, *vec.action_space.shape)).astype(np.float32)
                nxt, reward, done, infos = vec.step(action)
                model.replay_buffer.add(obs, nxt, action, reward, done, infos)
                obs = nxt
            model.num_timesteps = 0
            model.train(gradient_steps=max(2, cfg.actor_update_freq), batch_size=cfg.batch_size)
            per_curl = model.flops["contrastive"]
            model.flops["contrastive"] = None if per_curl is None else per_curl * prov["contrastive_steps"]
            model.contrastive_done = prov["contrastive_steps"]
            model._n_updates, model.num_timesteps = prov["updates"], prov["env_steps"]
            flops = sac.training_flops(model, view, cfg)
        finally:
            vec.close()
    flops["recounted"] = ("scripts/recount_sac_flops.py: a fresh model at the run's config, counted as "
                          "training_flops counts, scaled by the run's updates, CURL steps and env steps")
    return flops


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dirs", nargs="+", type=Path)
    ap.add_argument("--write", action="store_true", help="store the count in each run's provenance.json")
    args = ap.parse_args(argv)
    for run_dir in args.run_dirs:
        flops = recount(run_dir)
        print(json.dumps({"run": str(run_dir), "flops": flops}))
        if args.write:
            path = run_dir / "provenance.json"
            atomic_write_json(path, {**json.loads(path.read_text()), "flops": flops})
    return 0


if __name__ == "__main__":
    sys.exit(main())
