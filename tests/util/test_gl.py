import os
import subprocess
import sys


def _python(code, **env):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, **env}, timeout=120)


def test_default_backend_is_egl_and_a_users_value_is_honoured():
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run([sys.executable, "-c", "import os, rrl_bench; print(os.environ['MUJOCO_GL'])"],
                         capture_output=True, text=True, env=env, timeout=60)
    assert out.stdout.strip() == "egl"
    assert _python("import os, rrl_bench; print(os.environ['MUJOCO_GL'])", MUJOCO_GL="osmesa").stdout.strip() == "osmesa"


def test_unusable_backend_fails_with_one_clear_line():
    out = _python("import rrl_bench\nrrl_bench.make('dmc/cartpole-swingup')", MUJOCO_GL="osmesa")
    assert out.returncode != 0
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("rrl_bench.util.gl.RenderBackendError: MUJOCO_GL='osmesa' cannot render")


def test_cli_reports_unusable_backend_in_one_line(tmp_path):
    out = subprocess.run([sys.executable, "-m", "rrl_bench.cli", "run", "--suite", "smoke", "--store", str(tmp_path / "r")],
                         capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "osmesa"}, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [out.stderr.strip()]  # exactly one line
    assert "MUJOCO_GL='osmesa' cannot render" in out.stderr and not (tmp_path / "r").exists()
