"""Dependencies run one way, low to high:

    util <- tasks <- perturb <- envs <- encoders <- demos <- core <- algos <- run <- saliency <- bench <- report <- cli

Every import counts, function-level ones included (a late import hides an arrow, it does not
remove it), and so does a lazy lookup by module name (`importlib.import_module("rrl_bench...")`
and string tables of module paths). The package root is the public facade (`rrl_bench.make`,
`__version__`): anything may read its version, and it may import anything.
"""
import ast
from pathlib import Path

import pytest

import rrl_bench

PKG = Path(rrl_bench.__file__).parent
LAYERS = ("util", "tasks", "perturb", "envs", "encoders", "demos", "core", "algos", "run", "saliency", "bench",
          "report", "cli")
RANK = {name: i for i, name in enumerate(LAYERS)}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PKG.rglob("*.py")}


def _resolve(name: str) -> str | None:
    """The package module a dotted name lives in (`a.b.func` -> `a.b`)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(path: Path) -> dict[str, set[str]]:
    """module imported -> names taken from it, over the whole file (function bodies included)."""
    out: dict[str, set[str]] = {}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.startswith("rrl_bench"):
            for alias in node.names:
                full = f"{node.module}.{alias.name}"
                target = full if full in MODULES else _resolve(node.module)
                out.setdefault(target, set()).update(() if target == full else (alias.name,))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("rrl_bench"):
                    out.setdefault(_resolve(alias.name), set())
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            name = node.value.split(":")[0]  # a module path spelled as data (an entry-point group names a package)
            if name in MODULES and MODULES[name].name != "__init__.py":
                out.setdefault(name, set())
        elif isinstance(node, ast.ImportFrom) and node.level:
            raise AssertionError(f"{path}: relative import; spell the absolute module")
    return out


def graph() -> dict[str, dict[str, set[str]]]:
    return {m: {t: names for t, names in imports_of(p).items() if t and t != m} for m, p in MODULES.items()}


def layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None  # None: the package root


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(sorted(edges.get(root, ()))))]
        index[root] = low[root] = counter[0]; counter[0] += 1; stack.append(root); on.add(root)  # noqa: E702
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]; counter[0] += 1; stack.append(w); on.add(w)  # noqa: E702
                    work.append((w, iter(sorted(edges.get(w, ())))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop(); on.discard(w); comp.append(w)  # noqa: E702
                    if w == v:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
    return found


def test_every_folder_has_a_layer():
    folders = {p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders == set(LAYERS), f"folders without a layer: {sorted(folders - set(LAYERS))}"
    loose = sorted(p.name for p in PKG.glob("*.py") if p.name != "__init__.py")
    assert not loose, f"modules at the package root (put each in its layer): {loose}"


def test_no_import_points_up():
    up = []
    for src, targets in graph().items():
        for dst in targets:
            a, b = layer(src), layer(dst)
            if a is not None and b is not None and RANK[b] > RANK[a]:
                up.append(f"{src} -> {dst}")
    assert not up, "imports that point up a layer:\n  " + "\n  ".join(sorted(up))


def test_tasks_never_import_perturb():
    bad = [f"{m} -> {t}" for m, ts in graph().items() if layer(m) == "tasks" for t in ts if layer(t) == "perturb"]
    assert not bad, bad


def test_no_private_name_crosses_a_layer():
    bad = []
    for src, targets in graph().items():
        for dst, names in targets.items():
            private = sorted(n for n in names if n.startswith("_") and not n.startswith("__"))
            hidden = dst.rsplit(".", 1)[-1].startswith("_") and not dst.endswith("__init__")
            if layer(src) != layer(dst) and (private or hidden):
                bad.append(f"{src} takes {private or dst} from {dst}")
    assert not bad, bad


def test_no_import_cycle():
    edges = {m: set(ts) - {"rrl_bench"} for m, ts in graph().items()}
    found = cycles(edges)
    assert not found, "import cycles:\n  " + "\n  ".join(" <-> ".join(c) for c in found)


@pytest.mark.parametrize("edges, expected", [
    ({"a": {"b"}, "b": {"c"}, "c": set()}, []),
    ({"a": {"b"}, "b": {"a"}}, [["a", "b"]]),
    ({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}, [["a", "b", "c"]]),
])
def test_the_cycle_finder_finds_cycles(edges, expected):
    assert cycles(edges) == expected


def test_no_module_under_algos_spells_the_store_layout():
    for path in (PKG / "algos").rglob("*.py"):
        text = path.read_text()
        for spelled in ('"_demos"', '"_vae"', '"_store"', "parent.parent"):
            assert spelled not in text, f"{path.relative_to(PKG)} spells the store layout ({spelled}); use ctx.store"
