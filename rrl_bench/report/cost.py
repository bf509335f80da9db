"""Compute cost of a run: seconds per phase, encoder FLOPs, and the cost at 4M env steps.

Training seconds come from the learning curve's `*_s` columns (each row holds that
row's own seconds, so they sum); evaluation seconds from the eval records. The 4M-step
projection is linear in env steps, as in the paper's Figure 5 (left), whose compute
"does not include the cost of simulation" (Appendix I): `learning_s` below leaves out
simulate and render, the phases a real robot would not pay for in compute.

An encoder trained for the benchmark (RRL(VAE)'s VAE: collecting frames, then training) is
built once per task and shared by the task's runs, so its seconds are `pretrain_s`, beside
the run's own training and evaluation seconds, never summed into them.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from rrl_bench.core.methods import EXTERNAL_PREFIX
from rrl_bench.report.aggregate import group_key
from rrl_bench.report.load import read_curve

PROJECT_STEPS = 4_000_000
_TOTAL_COLUMNS = ("iteration_s", "wall_s")  # whole-row wall time, not a phase
_NOT_LEARNING = ("simulate", "render")


@dataclass(frozen=True)
class RunCost:
    run_id: str
    task: str
    method: str
    encoder: str
    weights: str
    profile: str
    seed: int
    device: str
    env_steps: int
    train_total_s: float
    train_phases_s: dict[str, float] = field(default_factory=dict)
    eval_s: dict[str, float] = field(default_factory=dict)
    cameras: int = 0
    flops_per_frame: float | None = None
    frames: int = 0  # frames through the encoder during training: env steps x cameras
    total_flops: float | None = None
    flops_recounted: bool = False  # counted after training (scripts/recount_sac_flops.py), not by the run
    pretrain_s: dict[str, float] = field(default_factory=dict)  # shared encoder build, e.g. {"vae collect": s}

    @property
    def pretrain_total_s(self) -> float:
        return sum(self.pretrain_s.values())

    @property
    def learning_s(self) -> float:
        """Training seconds without simulation and rendering (the paper's definition)."""
        return sum(v for k, v in self.train_phases_s.items() if k not in _NOT_LEARNING)

    def projected_s(self, steps: int = PROJECT_STEPS) -> dict[str, float]:
        """Seconds per phase at `steps` env steps, linear in steps; {} without env steps."""
        if self.env_steps <= 0:
            return {}
        scale = steps / self.env_steps
        return {k: v * scale for k, v in self.train_phases_s.items()}

    def to_dict(self) -> dict:
        return {**asdict(self), "learning_s": self.learning_s, "pretrain_total_s": self.pretrain_total_s,
                "projected_4m_s": self.projected_s(),
                "projected_4m_learning_s": sum(v for k, v in self.projected_s().items() if k not in _NOT_LEARNING)}


def shared_build_s(costs: list[dict]) -> float | None:
    """Encoder build seconds of a group of runs (RunCost.to_dict rows): one build serves a
    task's runs, so the mean over the runs that have one, not a sum; None if none has."""
    built = [c["pretrain_total_s"] for c in costs if c.get("pretrain_total_s")]
    return sum(built) / len(built) if built else None


def _env_steps(rows: list[dict]) -> int:
    for col in ("env_steps", "samples"):
        vals = [r[col] for r in rows if col in r and math.isfinite(r[col])]
        if vals:
            return int(max(vals))
    return 0


def train_phases(rows: list[dict]) -> tuple[dict[str, float], float]:
    """({phase: seconds}, total seconds) summed over the curve's rows."""
    phases: dict[str, float] = {}
    for col in rows[0] if rows else ():
        if col.endswith("_s") and col not in _TOTAL_COLUMNS:
            phases[col[:-2]] = sum(r[col] for r in rows if math.isfinite(r.get(col, math.nan)))
    total_col = next((c for c in _TOTAL_COLUMNS if rows and c in rows[0]), None)
    total = sum(r[total_col] for r in rows if math.isfinite(r[total_col])) if total_col else sum(phases.values())
    other = total - sum(phases.values())
    if other > 0.01 * total:  # bookkeeping between phases, e.g. GAE and logging
        phases["other"] = other
    return phases, total


def _cameras(task: str) -> int:
    from rrl_bench.tasks.registry import TASKS

    spec = TASKS.get(task)
    return len(spec.cameras) if spec else 1


def _needs_pixels(method: str) -> bool:
    from rrl_bench.core.methods import find_method

    spec = find_method(method)
    return bool(spec and spec.needs_pixels)


def _pretrain(prov: dict) -> dict[str, float]:
    vae = prov.get("vae") or {}
    return {f"vae {k[:-2]}": float(vae[k]) for k in ("collect_s", "train_s") if vae.get(k) is not None}


def run_cost(run: dict, store_root, suite_device: str) -> RunCost:
    rows = read_curve(store_root, run.get("curve"))
    phases, total = train_phases(rows)
    steps = _env_steps(rows)
    eval_s: dict[str, float] = {}
    for summary in run["conditions"].values():
        for k, v in (summary.get("seconds") or {}).items():
            eval_s[k] = eval_s.get(k, 0.0) + float(v)
    prov = run.get("provenance") or {}
    flops = prov.get("flops_per_image")
    cams = _cameras(run["task"]) if _needs_pixels(run["method"]) else 0
    frames = steps * cams
    # DAPG family: the frozen encoder's forward per frame (its policy and NPG steps are
    # <2% of it); SAC family: what the trainer counted (updates and acting, see training_flops)
    total_flops = float(flops) * frames if flops else (prov.get("flops") or {}).get("total")
    where = (prov.get("machine") or {}).get("cpu") or suite_device  # runs from before the machine record: the suite's
    device = f"{prov['device']} on {where}" if prov.get("device") else where
    key = group_key(run)
    return RunCost(run["run_id"], key.task, key.method, key.encoder, key.weights, key.profile, int(run["seed"]),
                   device, steps, total, phases, eval_s, cams, float(flops) if flops else None, frames,
                   float(total_flops) if total_flops else None, bool((prov.get("flops") or {}).get("recounted")),
                   _pretrain(prov))


def suite_costs(results: dict, store_root) -> list[RunCost]:
    dev = (results.get("provenance") or {}).get("device") or "unknown device"
    # a joined report (load.join) records each run's own source machine
    # an external policy trained elsewhere: the suite saw none of its training
    return [run_cost(r, store_root, r.get("source_device") or dev) for r in results["runs"]
            if r.get("status") == "done" and not str(r["method"]).startswith(EXTERNAL_PREFIX)]
