"""Demonstrations: on-disk format, experts, importers, cached generation and pixel replay.

    demos = get_demos("mjrl/peg-insertion", n=25, seed=0)   # generated once, then cached
    for ep in demos.episodes: ep.states, ep.actions, ep.sim_states, ...
    for batch in render_demos(demos, condition="clean", image_size=84): batch.frames

See format.py for the file layout, rebuild.py for how imports are restored.
"""
from rrl_bench.demos.format import DemoFormatError, DemoSet, Episode, load_demos, save_demos
from rrl_bench.demos.generate import ExpertError, get_demos
from rrl_bench.demos.replay import DemoReplayError, FrameBatch, render_demos

__all__ = ["get_demos", "load_demos", "save_demos", "render_demos", "DemoSet", "Episode", "FrameBatch",
           "DemoFormatError", "DemoReplayError", "ExpertError"]
