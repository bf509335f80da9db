"""Dependencies run one way (tasks <- perturb <- encoders <- algos <- saliency <- runner <- report):
trainers ask the store for shared inputs and never import the driver."""
import ast
from pathlib import Path

import rrl_bench

PKG = Path(rrl_bench.__file__).parent
ABOVE_ALGOS = ("rrl_bench.run.shared_inputs", "rrl_bench.run.runner", "rrl_bench.run.executor", "rrl_bench.run.ray_executor",
               "rrl_bench.report", "rrl_bench.cli")


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    return names


def test_no_module_under_algos_spells_the_store_layout():
    for path in (PKG / "algos").rglob("*.py"):
        text = path.read_text()
        for spelled in ('"_demos"', '"_vae"', '"_store"', "parent.parent"):
            assert spelled not in text, f"{path.relative_to(PKG)} spells the store layout ({spelled}); use ctx.store"


def test_algos_never_import_the_layers_above_them():
    for path in (PKG / "algos").rglob("*.py"):
        bad = {m for m in _imports(path) if m.startswith(ABOVE_ALGOS)}
        assert not bad, f"{path.relative_to(PKG)} imports {sorted(bad)}"


def test_demos_and_encoders_never_import_algos():
    for folder in ("demos", "encoders", "tasks", "perturb"):
        for path in (PKG / folder).rglob("*.py"):
            if path.name == "cli.py":  # a family's command-line front end sits above every layer
                continue
            bad = {m for m in _imports(path) if m.startswith(("rrl_bench.algos",) + ABOVE_ALGOS)}
            assert not bad, f"{path.relative_to(PKG)} imports {sorted(bad)}"


def test_saliency_never_imports_the_layers_above_it():
    for path in (PKG / "saliency").rglob("*.py"):
        if path.name == "cli.py":  # the command-line front end borrows the main command's error type
            continue
        bad = {m for m in _imports(path) if m.startswith(ABOVE_ALGOS)}
        assert not bad, f"{path.relative_to(PKG)} imports {sorted(bad)}"


def test_lower_layers_never_import_saliency():
    for folder in ("tasks", "perturb", "encoders", "algos", "demos"):
        for path in (PKG / folder).rglob("*.py"):
            bad = {m for m in _imports(path) if m.startswith("rrl_bench.saliency")}
            assert not bad, f"{path.relative_to(PKG)} imports {sorted(bad)}"
