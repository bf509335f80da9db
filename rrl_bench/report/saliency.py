"""The report's attention-map section, for suites that ask for it (`saliency` in the suite file).

For each task and RRL-family method (DAPG-family on frozen ImageNet features) the lowest-seed
finished run gets `rrl-bench saliency --run` under the visual conditions it was evaluated on
(clean first), written under <report>/saliency/<task>/<method>/. A folder whose saliency.json
was made for the same run, conditions, episodes and steps is reused, so rewriting a report
does not recompute the maps. The section is one table of object-mass numbers with links to
the PNG folders; a run whose maps cannot be made (e.g. ImageNet weights not here) is a note.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from rrl_bench.report.figures import Figure
from rrl_bench.report.tables import Table

_METHODS = ("gradcam", "guided_backprop")
_LABELS = {"imagenet": "ImageNet top-1", "policy": "policy |action|", "gradcam": "Grad-CAM",
           "guided_backprop": "guided backprop"}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_")


def _candidates(results: dict) -> list[dict]:
    from rrl_bench.core.methods import find_method
    from rrl_bench.saliency.policy import DAPG_FAMILY

    best: dict[tuple[str, str], dict] = {}
    for r in results["runs"]:
        m = find_method(r["method"])
        if (m is None or m.algorithm not in DAPG_FAMILY or "features" not in m.observations or m.encoder == "vae"
                or r.get("status") != "done"):
            continue
        key = (r["task"], r["method"])
        if key not in best or r["seed"] < best[key]["seed"]:
            best[key] = r
    return [best[k] for k in sorted(best)]


def _visual(conditions) -> list[str]:
    from rrl_bench.perturb import get_condition

    return ["clean", *[c for c in conditions if c != "clean" and get_condition(c).visual]]


def _fresh(path: Path, run_id: str, conditions: list[str], request: dict) -> dict | None:
    try:
        old = json.loads((path / "saliency.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    same = (old.get("targets", {}).get("policy", {}).get("run_id") == run_id and old.get("conditions") == conditions
            and len(old["frames"]["seeds"]) == request["episodes"] and old["frames"]["steps"] == request["steps"])
    return old if same else None


def saliency_section(results: dict, store_root, out: Path,
                     progress=lambda msg: None) -> tuple[list[Table], list[tuple[str, Figure]], list[str]]:
    """([the attention-map table], [(PNG path relative to `out`, Figure)], notes): one figure per run and
    condition (the first episode's last frame); all empty when the suite did not ask for maps."""
    request = results.get("saliency")
    if not request or not isinstance(store_root, (str, Path)):
        return [], [], []
    from rrl_bench.saliency import SaliencyConfig, run

    done, notes = [], []
    for r in _candidates(results):
        conditions = _visual(r["conditions"])
        folder = Path(out) / "saliency" / _slug(r["task"]) / _slug(r["method"])
        summary = _fresh(folder, r["run_id"], conditions, request)
        if summary is None:
            progress(f"saliency: {r['task']} {r['method']} s{r['seed']}")
            try:
                summary = run(SaliencyConfig(task=r["task"], conditions=tuple(conditions), out=folder,
                                             run=Path(store_root) / "_store" / r["run_id"],
                                             episodes=request["episodes"], steps=tuple(request["steps"])))
            except ValueError as exc:
                notes.append(f"attention maps of {r['task']} {r['method']} s{r['seed']}: {str(exc).splitlines()[0]}")
                continue
        done.append((r, folder.relative_to(out), summary))
    if not done:
        return [], [], notes or ["attention maps: no finished RRL-family run (DAPG on frozen ImageNet features)"]
    conds = list(dict.fromkeys(c for _, _, s in done for c in s["conditions"]))
    rows = []
    for r, rel, s in done:
        weights = s["encoder"]["weights"]
        for target in s["targets"]:
            for m in _METHODS:
                cells = [_cell(s["summary"].get(c, {}).get(target, {}).get(m)) for c in conds]
                rows.append((r["task"], f"{r['method']} s{r['seed']} [{weights}]", _LABELS[target], _LABELS[m],
                             _cell(s["summary"]["clean"]["area"]), *cells, f"{rel.as_posix()}/"))
    note = ("Share of each map's mass on object or robot pixels (MuJoCo segmentation), mean over "
            f"{request['episodes']} evaluation-seed episodes x zero-action frames at steps "
            f"{', '.join(map(str, request['steps']))}; 'area' is those pixels' share of the frame (a uniform map's "
            "value). Targets: the encoder's ImageNet top-1 class, and the trained policy's mean-action norm. "
            "'-': the map was zero in every frame (no positive Grad-CAM evidence, or no gradient at all, e.g. a "
            "policy whose tanh units saturate). Per-frame PNGs and saliency.json (weights provenance) in the linked "
            "folders.")
    table = Table("saliency", "Attention maps: saliency on object and robot pixels", note,
                  ("task", "run", "target", "map", "area", *conds, "PNGs"), tuple(rows))
    return [table], _figures(done, out), notes


def _figures(done, out: Path) -> list[tuple[str, Figure]]:
    figures = []
    for r, rel, s in done:
        for cond in s["conditions"]:
            frame = s["per_condition"][cond]["frames"][len(s["frames"]["steps"]) - 1]  # episode 0, last step
            path = (rel / frame["png"]).as_posix()
            figures.append((path, Figure(f"saliency-{_slug(r['task'])}-{_slug(r['method'])}-{_slug(cond)}",
                                         f"Attention maps: {r['task']} {r['method']} s{r['seed']}, {cond}",
                                         f"{frame['png']} (seed {frame['seed']}, step {frame['step']}); "
                                         f"{s['encoder']['weights']} weights", (Path(out) / path).read_bytes())))
    return figures


def _cell(v) -> str:
    return "-" if v is None else f"{v:.2f}"
