"""One place that lists every registry for `rrl-bench list`."""
from __future__ import annotations


def describe(what: str) -> list[dict]:
    if what == "tasks":
        from rrl_bench.tasks.registry import TASKS

        return [t.describe() for t in TASKS.values()]
    if what == "methods":
        from rrl_bench.core.methods import METHODS, find_method, package_methods
        from rrl_bench.run.trainers import unavailable_reason

        rows = [{**m.describe(), "available": unavailable_reason(m) is None} for m in METHODS.values()]
        for name, ep in sorted(package_methods().items()):  # installed packages' methods (entry points)
            if name not in METHODS:
                rows.append({**find_method(name).describe(), "available": True, "entry_point": ep.value})
        return rows
    if what == "profiles":
        from rrl_bench.core.profiles import PROFILES

        return [p.describe() for p in PROFILES.values()]
    if what == "suites":
        from rrl_bench.run.suites import shipped_suites

        return [s.describe() for s in shipped_suites()]
    if what == "distractors":
        from rrl_bench.perturb import CONDITIONS

        return [_describe(c) for c in CONDITIONS.values()]
    if what == "encoders":
        from rrl_bench.encoders import describe_all

        return describe_all()  # built-ins plus installed entry-point plug-ins
    raise ValueError(f"unknown registry {what!r}")


def _describe(item) -> dict:
    if hasattr(item, "describe"):
        return item.describe()
    return {"id": item.id, "description": item.description}
