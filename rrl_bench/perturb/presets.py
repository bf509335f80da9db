"""Condition presets: data files `distractors/<id>.toml`, one condition per file.

    id = "light-position"                 # optional; must equal the file name
    description = "Move the scene lights"  # required, one line
    include = ["other-id", ...]           # optional: other presets' kinds, same severity
    [easy.light_position]                 # one table per severity and kind
    low = [-1.3, -1.3, 3.5]
    ...
    [medium.light_position]
    [hard.light_position]

Every preset defines easy, medium and hard (directly or through `include`); omitted
fields take the kind's default (the paper's medium value). Presets are read from the
repository's `distractors/` folder and from every folder in $RRL_BENCH_DISTRACTORS
(os.pathsep-separated), so a user adds a condition without touching code. Any problem
raises PresetError with one line naming the file and the field.
"""
from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

from rrl_bench.perturb.kinds import KINDS
from rrl_bench.perturb.params import Params, PresetError
from rrl_bench.util.resources import shipped_dir, user_dirs

SEVERITIES = ("easy", "medium", "hard")
DEFAULT_SEVERITY = "medium"
BUILTIN_DIR = shipped_dir("distractors")
ENV_VAR = "RRL_BENCH_DISTRACTORS"
RESERVED = ("clean",)
_ID = re.compile(r"^[a-z0-9][a-z0-9-]*$")
_TOP_KEYS = ("id", "description", "include", *SEVERITIES)


@dataclass(frozen=True)
class Preset:
    id: str
    description: str
    source: str
    include: tuple[str, ...]
    levels: tuple[tuple[str, tuple[tuple[str, Params], ...]], ...]  # (severity, ((kind, params), ...))

    def own(self, severity: str) -> tuple[tuple[str, Params], ...]:
        return dict(self.levels).get(severity, ())


def preset_dirs() -> list[Path]:
    return ([BUILTIN_DIR] if BUILTIN_DIR.is_dir() else []) + user_dirs(ENV_VAR)


def parse_preset(path: Path) -> Preset:
    where = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise PresetError(f"{where}: invalid TOML: {str(exc).splitlines()[0]}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PresetError(f"{where}: cannot read: {exc}") from None
    unknown = [k for k in data if k not in _TOP_KEYS]
    if unknown:
        raise PresetError(f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(_TOP_KEYS)}")
    pid = data.get("id", path.stem)
    if not isinstance(pid, str) or not _ID.match(pid):
        raise PresetError(f"{where}: id: expected lowercase letters, digits and '-', got {pid!r}")
    if pid != path.stem:
        raise PresetError(f"{where}: id {pid!r} must match the file name {path.stem!r}")
    if pid in RESERVED:
        raise PresetError(f"{where}: id {pid!r} is reserved")
    desc = data.get("description")
    if not isinstance(desc, str) or not desc.strip() or "\n" in desc.strip():
        raise PresetError(f"{where}: description: expected a non-empty one-line string")
    include = data.get("include", [])
    if not (isinstance(include, list) and all(isinstance(i, str) for i in include)):
        raise PresetError(f"{where}: include: expected a list of preset ids, got {include!r}")
    levels = []
    for sev in SEVERITIES:
        if sev not in data:
            if not include:
                raise PresetError(f"{where}: missing [{sev}] table (every preset defines easy, medium and hard)")
            continue
        table = data[sev]
        if not isinstance(table, dict):
            raise PresetError(f"{where}: {sev}: expected a table of kinds, got {table!r}")
        if not table and not include:
            raise PresetError(f"{where}: {sev}: no perturbation kinds; add e.g. [{sev}.light_position]")
        entries = []
        for kind, params in table.items():
            if kind not in KINDS:
                raise PresetError(f"{where}: {sev}.{kind}: unknown kind; allowed: {', '.join(KINDS)}")
            entries.append((kind, _parse_params(kind, params, where, sev)))
        levels.append((sev, tuple(entries)))
    return Preset(pid, desc.strip(), where, tuple(include), tuple(levels))


def _parse_params(kind: str, table, where: str, sev: str) -> Params:
    try:
        return KINDS[kind].params.parse(table, f"{sev}.{kind}")
    except PresetError as exc:
        raise PresetError(f"{where}: {exc}") from None


def load_presets(dirs: list[Path] | None = None) -> dict[str, Preset]:
    """Every preset in `dirs` (default: preset_dirs()), validated, includes resolved."""
    presets: dict[str, Preset] = {}
    for d in preset_dirs() if dirs is None else dirs:
        d = Path(d)
        if not d.is_dir():
            raise PresetError(f"{d}: preset folder does not exist (from ${ENV_VAR} or the repository)")
        for path in sorted(d.glob("*.toml")):
            p = parse_preset(path)
            if p.id in presets:
                raise PresetError(f"{path}: condition {p.id!r} is already defined in {presets[p.id].source}")
            presets[p.id] = p
    for p in presets.values():
        for sev in SEVERITIES:
            resolve(p.id, sev, presets)
    return presets


def resolve(pid: str, severity: str, presets: dict[str, Preset], _stack: tuple[str, ...] = ()):
    """The (kind, params, preset id) list of preset `pid` at `severity`, includes expanded."""
    p = presets[pid]
    if pid in _stack:
        raise PresetError(f"{p.source}: include cycle: {' -> '.join((*_stack, pid))}")
    out = []
    for inc in p.include:
        if inc not in presets:
            raise PresetError(f"{p.source}: include: unknown preset {inc!r}")
        out.extend(resolve(inc, severity, presets, (*_stack, pid)))
    out.extend((kind, params, pid) for kind, params in p.own(severity))
    kinds = [k for k, _, _ in out]
    dup = next((k for k in kinds if kinds.count(k) > 1), None)
    if dup:
        raise PresetError(f"{p.source}: {severity}: kind {dup!r} is applied twice (through include)")
    return out
