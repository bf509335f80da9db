"""The GPU benchmark script runs here on the CPU at tiny sizes, prints one JSON line and passes its checks."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "gpu_bench.py"


@pytest.mark.ci  # ~12 s; .ci/run runs it on every landing
def test_gpu_bench_cpu_mode_with_tiny_sizes_passes_its_own_checks():
    proc = subprocess.run([sys.executable, str(SCRIPT), "--device", "cpu", "--tiny"], capture_output=True, text=True,
                          timeout=300)
    lines = [line for line in proc.stdout.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stdout + proc.stderr
    res = json.loads(lines[0])
    assert proc.returncode == 0 and res["ok"], res.get("checks")
    assert set(res["checks"]) == {"frames", "features", "layouts", "rates"}
    row = res["encoders"]["efficientnet_lite0"]
    assert row["feature_check"]["relative_l2"] < row["feature_check"]["relative_l2_between_frames"]
    assert set(row["layouts"]) == {"simple,workers=0", "overlapped,workers=2"} and row["layouts_identical"]
    assert res["precision"] == "bf16" and res["gl_renderer"]


def test_gpu_bench_without_cuda_says_so_in_one_line():
    import torch

    if torch.cuda.is_available():
        return
    proc = subprocess.run([sys.executable, str(SCRIPT)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert json.loads(proc.stdout.strip())["error"].startswith("CUDA is not available")
