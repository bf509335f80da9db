"""rrl-bench: robustness benchmark built around RRL (frozen ResNet features + DAPG)."""
from rrl_bench import _gl  # noqa: F401  (sets MUJOCO_GL before anything imports mujoco)

__version__ = "0.1.0"


def make(task_id: str, condition: str = "clean", seed: int | None = None, **kwargs):
    """Build a task environment; see `rrl_bench.tasks.make` for the keyword arguments."""
    _gl.require()
    from rrl_bench.tasks import make as _make

    return _make(task_id, condition=condition, seed=seed, **kwargs)


__all__ = ["make", "__version__"]
