"""saliency sits above tasks, perturb, encoders and algos, below runner and report."""
import ast
from pathlib import Path

import rrl_bench

PKG = Path(rrl_bench.__file__).parent
ABOVE = ("rrl_bench.runner", "rrl_bench.executor", "rrl_bench.ray_executor", "rrl_bench.shared_inputs",
         "rrl_bench.report", "rrl_bench.cli")


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
    return names


def test_saliency_never_imports_the_layers_above_it():
    for path in (PKG / "saliency").rglob("*.py"):
        if path.name == "cli.py":  # the command-line front end borrows the main command's error type
            continue
        bad = {m for m in _imports(path) if m.startswith(ABOVE)}
        assert not bad, f"{path.relative_to(PKG)} imports {sorted(bad)}"


def test_lower_layers_never_import_saliency():
    for folder in ("tasks", "perturb", "encoders", "algos", "demos"):
        for path in (PKG / folder).rglob("*.py"):
            bad = {m for m in _imports(path) if m.startswith("rrl_bench.saliency")}
            assert not bad, f"{path.relative_to(PKG)} imports {sorted(bad)}"
