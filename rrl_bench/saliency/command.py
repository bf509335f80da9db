"""`rrl-bench saliency`: attention maps of an encoder (and a trained policy) under each condition.

    cfg = SaliencyConfig(task="adroit/door", encoder="efficientnet_lite0", conditions=("clean", "object-color"),
                         out=Path("saliency"))
    summary = run(cfg)       # writes <out>/<condition>/*.png and <out>/saliency.json

Per condition the headline number is the object mass: the share of each map's mass on
object or robot pixels, averaged over frames; `shift` is each condition's minus clean's.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from rrl_bench.encoders.preprocess import preprocess
from rrl_bench.run.evaluate import eval_seeds
from rrl_bench.perturb import get_condition
from rrl_bench.saliency import frames as F
from rrl_bench.saliency.attribution import grad_cam, guided_backprop, magnitude, prepare_for_guided_backprop
from rrl_bench.saliency.figure import write_frame
from rrl_bench.saliency.masks import object_mass
from rrl_bench.saliency.models import GRADCAM_LAYERS, gradcam_layer, imagenet_classifier
from rrl_bench.util.files import atomic_write_json
from rrl_bench.tasks import get_task
from rrl_bench.tasks.env import DEFAULT_SHADOW_SIZE

DEFAULT_IMAGE_SIZE = 128
MASK_ROLES = ("object", "robot", "either")  # "either" (object or robot pixels) is the headline
METHODS = ("gradcam", "guided_backprop")
CHUNK = 8  # frames per attribution batch (bounds the memory of the backward pass)


class SaliencyError(ValueError):
    """Bad saliency input: one line naming the option."""


@dataclass(frozen=True)
class SaliencyConfig:
    task: str
    conditions: tuple[str, ...]
    out: Path
    encoder: str | None = None  # default: the run's encoder, else resnet34
    weights: str = "imagenet"  # imagenet | random | PATH (ignored with a run: the run's weights)
    run: Path | None = None  # a DAPG-family run directory: adds the policy target
    episodes: int = 2
    image_size: int | None = None  # default: the run's profile, else 128
    steps: tuple[int, ...] = (0, 20)  # zero-action steps at which frames are taken (0: the reset frame)
    action: str = "norm"  # policy target: "norm" of the mean action, or an action index
    seed: int = 0  # random-weight init
    device: str = "cpu"

    def __post_init__(self):
        task = get_task(self.task)  # UnknownTaskError names the choices
        if not self.conditions:
            raise SaliencyError("--conditions: give at least one condition id")
        for c in self.conditions:
            get_condition(c)  # one line for an unknown id or severity
        if len(set(self.conditions)) != len(self.conditions):
            raise SaliencyError(f"--conditions lists a condition twice: {','.join(self.conditions)}")
        if self.encoder is not None and self.encoder not in GRADCAM_LAYERS:
            raise SaliencyError(f"--encoder {self.encoder!r}: saliency supports {', '.join(GRADCAM_LAYERS)}")
        if not 1 <= self.episodes <= 100:
            raise SaliencyError(f"--episodes must be in 1..100, got {self.episodes}")
        if self.image_size is not None and not 16 <= self.image_size <= 1024:
            raise SaliencyError(f"--image-size must be in 16..1024, got {self.image_size}")
        if not self.steps or any(s < 0 or s >= task.horizon for s in self.steps) or list(self.steps) != sorted(set(self.steps)):
            raise SaliencyError(f"--steps must be increasing, distinct, in 0..{task.horizon - 1} for {task.id}, "
                                f"got {','.join(map(str, self.steps))}")
        if self.action != "norm" and not str(self.action).isdigit():
            raise SaliencyError(f"--action must be 'norm' or an action index, got {self.action!r}")
        if self.run is not None and not Path(self.run).is_dir():
            raise SaliencyError(f"--run {self.run}: not a directory")


def _input(encoder, frames: np.ndarray, mean=None, std=None) -> torch.Tensor:
    """uint8 (N, H, W, 3) -> the encoder's (N, 3, h, w) input: same resize and centre crop as training."""
    spec = encoder.spec
    x = torch.from_numpy(np.ascontiguousarray(frames)).to(encoder.device)
    return preprocess(x, encoder.input_size, spec.crop_fraction, spec.mean if mean is None else mean,
                      spec.std if std is None else std)


def _resample_masks(encoder, masks: np.ndarray) -> np.ndarray:
    """bool (N, R, H, W) -> soft (N, R, h, w) in [0, 1], through the same resize and crop as the frames."""
    n, r, h, w = masks.shape
    as_frames = np.repeat((masks.reshape(n * r, h, w, 1) * 255).astype(np.uint8), 3, axis=-1)
    soft = _input(encoder, as_frames, (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))[:, 0]
    return soft.clamp(0, 1).cpu().numpy().reshape(n, r, *soft.shape[-2:])


def _attribute(model, layer, x: torch.Tensor, target) -> tuple[np.ndarray, np.ndarray]:
    cams, grads = [], []
    for i in range(0, len(x), CHUNK):
        t = target[i:i + CHUNK] if isinstance(target, list) else target
        cams.append(grad_cam(model, layer, x[i:i + CHUNK], t))
        grads.append(guided_backprop(model, x[i:i + CHUNK], t))
    return np.concatenate(cams), np.concatenate(grads)


def _masses(cam: np.ndarray, grads: np.ndarray, masks: np.ndarray) -> dict:
    """{method: {role: share}} for one frame."""
    maps = {"gradcam": cam, "guided_backprop": magnitude(grads[None])[0]}
    return {m: {role: object_mass(maps[m], masks[r]) for r, role in enumerate(MASK_ROLES)} for m in METHODS}


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def _setup(cfg: SaliencyConfig):
    """(encoder, weights, image_size, shadow_size, run policy or None)."""
    from rrl_bench.algos.features import build_feature_encoder

    if cfg.run is None:
        size = cfg.image_size or DEFAULT_IMAGE_SIZE
        encoder = build_feature_encoder(cfg.encoder or "resnet34", cfg.weights, size, cfg.device, cfg.seed)
        return encoder, cfg.weights, size, DEFAULT_SHADOW_SIZE, None
    from rrl_bench.saliency.policy import load_run

    run = load_run(cfg.run, cfg.device)
    if run.spec.task != cfg.task:
        raise SaliencyError(f"--run {cfg.run} was trained on {run.spec.task}, not --task {cfg.task}")
    if cfg.encoder is not None and cfg.encoder != run.encoder.name:
        raise SaliencyError(f"--encoder {cfg.encoder} differs from the run's encoder {run.encoder.name}; leave it out")
    if cfg.image_size is not None and cfg.image_size != run.image_size:
        raise SaliencyError(f"--image-size {cfg.image_size} differs from the run's frames ({run.image_size} px, "
                            f"profile {run.spec.profile}); leave it out")
    if cfg.action != "norm" and int(cfg.action) >= run.policy.act_dim:
        raise SaliencyError(f"--action {cfg.action}: the policy has {run.policy.act_dim} action dimensions")
    return run.encoder, run.spec.encoder_weights, run.image_size, run.shadow_size, run


@dataclass
class _Explainer:
    """What one command explains: the encoder, its ImageNet-class model, Grad-CAM's layer, the run's policy."""

    encoder: object
    classifier: object
    layer: torch.nn.Module
    run: object | None
    action: str

    def maps(self, pixels: np.ndarray, feats, proprio: np.ndarray, camera: int):
        """(network input, top-1 classes, {target: (Grad-CAM maps, guided gradients)}) for one camera's frames."""
        x = _input(self.encoder, pixels)
        top = self.classifier.top1(x)
        maps = {"imagenet": _attribute(self.classifier.module, self.layer, x, top)}
        if self.run is not None:
            maps["policy"] = _attribute(self.run.target(self.action, feats, proprio, camera), self.layer, x, 0)
        return x, top, maps


def _condition(cfg: SaliencyConfig, task, cond: str, seeds: list[int], ex: _Explainer, size: int, shadow: int,
               out: Path) -> dict:
    """Render one condition's frames, write their PNGs; returns the condition's numbers."""
    fr = F.collect(task, cond, seeds, cfg.steps, size, shadow)
    feats = ex.encoder.encode(fr.pixels) if ex.run is not None else None  # (F, n_cams, D)
    names = ex.classifier.names
    frames_out = []
    for c, camera in enumerate(task.cameras):
        x, top, maps = ex.maps(fr.pixels[:, c], feats, fr.proprio, c)
        shown = _input(ex.encoder, fr.pixels[:, c], (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)).permute(0, 2, 3, 1).cpu().numpy()
        masks = _resample_masks(ex.encoder, fr.masks[:, c])
        for i in range(len(x)):
            png = Path(cond) / f"ep{seeds.index(fr.seeds[i])}_t{fr.steps[i]:03d}_{camera}.png"
            mass = {name: _masses(cam[i], grads[i], masks[i]) for name, (cam, grads) in maps.items()}
            labels = {"imagenet": f"class {top[i]} ({names[top[i]][:16]})", "policy": f"policy {cfg.action}"}
            panels = [(labels[name], maps[name][0][i], maps[name][1][i], mass[name]["gradcam"]["either"],
                       mass[name]["guided_backprop"]["either"]) for name in maps]
            write_frame(out / png, shown[i], masks[i][2], panels,
                        f"{task.id} {cond} seed {fr.seeds[i]} t={fr.steps[i]} {camera}")
            frames_out.append({"seed": fr.seeds[i], "step": fr.steps[i], "camera": camera, "png": str(png),
                               "top1": {"index": top[i], "name": names[top[i]]},
                               "area": {role: float(masks[i][r].mean()) for r, role in enumerate(MASK_ROLES)},
                               "mass": mass})
    targets = ["imagenet"] + (["policy"] if ex.run is not None else [])
    return {
        "frames": frames_out,
        "area": _mean(f["area"]["either"] for f in frames_out),
        "object_mass": {name: {m: _mean(f["mass"][name][m]["either"] for f in frames_out) for m in METHODS}
                        for name in targets},
        # frames whose map was zero everywhere; the means above leave them out
        "zero_maps": {name: {m: sum(f["mass"][name][m]["either"] is None for f in frames_out) for m in METHODS}
                      for name in targets},
        "condition_params": fr.params[::len(cfg.steps)],  # one per episode
    }


def run(cfg: SaliencyConfig, progress=lambda msg: None) -> dict:
    t0 = time.perf_counter()
    task = get_task(cfg.task)
    conditions = list(cfg.conditions) if "clean" in cfg.conditions else ["clean", *cfg.conditions]
    encoder, weights, size, shadow, policy_run = _setup(cfg)
    classifier = imagenet_classifier(encoder, weights, cfg.seed)
    prepare_for_guided_backprop(encoder.module)  # forward unchanged; ReLU6 becomes a ReLU Captum can guide
    ex = _Explainer(encoder, classifier, gradcam_layer(encoder), policy_run, cfg.action)
    seeds = eval_seeds(cfg.episodes)
    out = Path(cfg.out)
    targets = {"imagenet": classifier.describe()}
    if policy_run is not None:
        targets["policy"] = {"target": "L2 norm of the policy's mean action" if cfg.action == "norm"
                             else f"|mean action dimension {cfg.action}|", **policy_run.describe()}
    per_condition = {}
    for cond in conditions:
        progress(f"{cond}: rendering {len(seeds)} episodes x {len(cfg.steps)} frames")
        per_condition[cond] = _condition(cfg, task, cond, seeds, ex, size, shadow, out)
    clean = per_condition["clean"]["object_mass"]
    shift = {cond: {name: {m: (None if v[name][m] is None or clean[name][m] is None else v[name][m] - clean[name][m])
                           for m in METHODS} for name in targets}
             for cond, v in ((c, per_condition[c]["object_mass"]) for c in conditions if c != "clean")}
    summary = {
        "task": task.id, "conditions": conditions,
        "encoder": encoder.describe(), "weights": weights, "gradcam_layer": GRADCAM_LAYERS[encoder.name],
        "targets": targets, "image_size": size, "shadow_size": shadow,
        "frames": {"seeds": seeds, "steps": list(cfg.steps), "actions": "zero (every actuator at mid-range)",
                   "seed_source": "rrl_bench.run.evaluate.eval_seeds"},
        "mass": "share of each map's mass on object or robot pixels (MuJoCo segmentation), mean over frames; "
                "Grad-CAM after ReLU, guided backprop as |gradient| summed over colour channels; frames whose map is "
                "zero everywhere are left out of the mean (per_condition.*.zero_maps counts them)",
        "summary": {cond: {"area": per_condition[cond]["area"], **per_condition[cond]["object_mass"]}
                    for cond in conditions},
        "shift": shift,
        "per_condition": per_condition,
        "seconds": round(time.perf_counter() - t0, 2),
    }
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "saliency.json", summary)
    return summary


def parse_list(text: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in str(text).split(",") if p.strip())


def parse_steps(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(p) for p in parse_list(text))
    except ValueError:
        raise SaliencyError(f"--steps takes comma-separated integers, got {text!r}") from None


__all__ = ["SaliencyConfig", "SaliencyError", "run", "parse_list", "parse_steps"]
