"""Headless OpenGL selection for MuJoCo.

MuJoCo reads MUJOCO_GL when it first creates a context, so the default must be in
place before any simulator package is imported; a user's own value wins.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")
# PyOpenGL (used by dm_control and robosuite) must agree with MuJoCo's backend.
if os.environ["MUJOCO_GL"] in ("egl", "osmesa"):
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

_checked = False


class RenderBackendError(RuntimeError):
    """No OpenGL backend can render."""


def check_render() -> None:
    """Render one tiny frame, or raise RenderBackendError with a one-line reason."""
    global _checked
    if _checked:
        return
    import mujoco

    backend = os.environ.get("MUJOCO_GL", "")
    try:
        model = mujoco.MjModel.from_xml_string(
            "<mujoco><worldbody><light pos='0 0 1'/><geom type='sphere' size='.1'/></worldbody></mujoco>"
        )
        with mujoco.Renderer(model, 8, 8) as renderer:
            renderer.update_scene(mujoco.MjData(model))
            renderer.render()
    except Exception as exc:  # any backend failure is reported the same way
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RenderBackendError(
            f"MUJOCO_GL={backend!r} cannot render ({reason}); install EGL (apt-get install libegl1) "
            "or OSMesa (libosmesa6) and set MUJOCO_GL=egl|osmesa"
        ) from None
    _checked = True
