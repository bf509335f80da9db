#!/usr/bin/env python
"""GPU benchmark of RRL's visual pipeline, one command, one JSON line (same as `rrl-bench bench gpu`).

    python scripts/gpu_bench.py                      # on a CUDA machine: fp16 encoder, EGL render on the GPU
    python scripts/gpu_bench.py --device cpu --tiny  # the same code here, in seconds

See rrl_bench/bench/gpu.py for what it measures and checks; exit status 1 if a check fails.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from rrl_bench.bench.gpu import command  # noqa: E402

if __name__ == "__main__":
    command()
