import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import rrl_bench  # noqa: E402,F401  (sets the GL backend before any simulator import)


import importlib.util  # noqa: E402
import inspect  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

TESTS = Path(__file__).resolve().parent

# `ci`: checked on every landing (.ci/run runs `pytest -m ci` after `make test`), kept out of the
# few-minute default suite. A test parametrised over task ids runs its robosuite cases past lift there:
# each costs ~9 s (robosuite builds its model procedurally), and lift keeps the family in the default
# suite of every such test (pytest_collection_modifyitems below).
CI_ONLY_TASKS = ("robosuite/door", "robosuite/pick-place-can", "robosuite/stack")


@pytest.fixture
def load_script():
    """scripts/<name>.py as a module (the scripts are not a package), for tests of their functions."""
    scripts = Path(__file__).resolve().parents[1] / "scripts"

    def load(name: str):
        spec = importlib.util.spec_from_file_location(name, scripts / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    return load


@pytest.fixture
def torch_home(tmp_path, monkeypatch):
    """An empty torchvision cache: TORCH_HOME=<tmp>, so checkpoints live in <tmp>/hub/checkpoints."""
    monkeypatch.setenv("TORCH_HOME", str(tmp_path / "torch"))
    return tmp_path / "torch"


@pytest.fixture
def no_download(monkeypatch):
    """Any attempt to fetch weights fails the test: our download function and torch.hub's (which torchvision's
    weights API calls for an absent file), down to its urlopen."""
    import torch

    from rrl_bench.encoders import weights

    def refuse(*args, **kwargs):
        raise AssertionError("a download was attempted")

    monkeypatch.setattr(weights, "download_imagenet", refuse)
    monkeypatch.setattr(torch.hub, "download_url_to_file", refuse)
    monkeypatch.setattr(torch.hub, "urlopen", refuse)


# Parallel runs (`make test` uses pytest-xdist with --dist loadgroup): tests are spread one by one over
# the workers, except that a module whose tests share a module- or session-scoped fixture (a Ray
# instance, a trained agent, a rendered report) runs whole on one worker, so that fixture is built once,
# not once per worker, and two Ray instances never start side by side. Marks named xdist_group in a
# test file take precedence.
def _shares_a_fixture(item) -> bool:
    """Whether the test uses a module/package/session-scoped fixture defined under tests/ (pytest's own,
    such as tmp_path_factory, do not count)."""
    info = getattr(item, "_fixtureinfo", None)
    for defs in (info.name2fixturedefs.values() if info is not None else ()):
        for d in defs:
            if d.scope == "function":
                continue
            try:
                where = Path(inspect.getfile(d.func)).resolve()
            except (TypeError, OSError):
                continue
            if TESTS in where.parents:
                return True
    return False


@pytest.hookimpl(tryfirst=True)  # before pytest's own -m deselection reads the markers
def pytest_collection_modifyitems(config, items):
    for item in items:
        params = getattr(getattr(item, "callspec", None), "params", {})
        if params.get("task_id") in CI_ONLY_TASKS and item.get_closest_marker("slow") is None:
            item.add_marker(pytest.mark.ci)
    shared = {item.nodeid.split("::", 1)[0] for item in items if _shares_a_fixture(item)}
    for item in items:
        module = item.nodeid.split("::", 1)[0]
        if module in shared and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(name=module))
