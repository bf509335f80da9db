"""Headless OpenGL selection for MuJoCo.

MuJoCo reads MUJOCO_GL when it is first imported, so the default must be in place
before any simulator package is imported; a user's own value wins. When the chosen
backend cannot load, `import mujoco` itself fails deep inside PyOpenGL; we catch that
once here and turn it into one line (see require()).
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")
# PyOpenGL (used by dm_control and robosuite) must agree with MuJoCo's backend.
if os.environ["MUJOCO_GL"] in ("egl", "osmesa"):
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

# torch loads triton lazily (first optimizer, torchvision.ops); loading libtriton after a
# Mesa (llvmpipe) GL context exists segfaults the process, so load it first (~0.1 s).
try:
    import triton._C.libtriton  # noqa: F401
except ImportError:
    pass


class RenderBackendError(RuntimeError):
    """No OpenGL backend can render."""


def _message(exc: BaseException) -> str:
    text = str(exc).strip()
    reason = text.splitlines()[-1] if text else type(exc).__name__
    return (f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} cannot render ({type(exc).__name__}: {reason}); "
            "install EGL (apt-get install libegl1) or OSMesa (libosmesa6) and set MUJOCO_GL=egl|osmesa")


try:
    import mujoco  # noqa: F401

    IMPORT_ERROR = None
except Exception as _exc:  # the backend failed to load: every simulator import would fail the same way
    IMPORT_ERROR = _message(_exc)

_checked = False


def require() -> None:
    """Raise RenderBackendError (one line) if MuJoCo could not be imported with this backend."""
    if IMPORT_ERROR:
        raise RenderBackendError(IMPORT_ERROR)


def check_render() -> None:
    """Render one tiny frame, or raise RenderBackendError with a one-line reason."""
    global _checked
    require()
    if _checked:
        return
    import mujoco

    try:
        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><light pos='0 0 1'/><geom type='sphere' size='.1'/></worldbody></mujoco>"
        )
        with mujoco.Renderer(model, 8, 8) as renderer:
            renderer.update_scene(mujoco.MjData(model))
            renderer.render()
    except Exception as exc:  # any backend failure is reported the same way
        raise RenderBackendError(_message(exc)) from None
    _checked = True
