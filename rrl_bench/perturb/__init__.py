"""Evaluation conditions: visual distractors and sensor perturbations.

Ids (`rrl-bench list distractors`): clean, light-position, light-direction, object-color,
random-object, all-visual, camera-pose, texture, sensor-noise, sensor-dropout, and any
preset a user adds in `distractors/*.toml` or $RRL_BENCH_DISTRACTORS (see presets.py).
Severity: `id@easy`, `id@medium` (default; the paper's ranges), `id@hard`, or a strength
`id@0.25` in [0, 1] (the hard ranges pulled towards the kind's neutral values; every
strength of one id shares its random draws). Combinations: `a+b@hard+c`.

A Condition enters a TaskEnv's life in three places:
  edit_spec(spec, task)   once, before compilation: the distractor rig (scene.py) and the
                          texture bank (textures.py), the same for every condition,
                          clean included, so the model's structure, and therefore its
                          physics, never depends on it
  attach(sim, task)       once, after compilation: the per-env ActiveCondition
  ActiveCondition         on_reset(rng) restores the clean scene and sets this episode's
                          runtime fields (light pos/dir, geom and material rgba, geom
                          materials, camera poses, rig geom type/size/pose); returns the
                          sampled parameters.
                          on_proprio(x, rng) corrupts proprioception (sensor kinds only)

Lights (lights.py): the scene's own lights are moved (as the paper moved Adroit's single
light); no light is added. Colours (colors.py) respect materials. Injected objects
(objects.py, placement.py) never collide and stay clear of everything all episode.
Camera poses (camera.py) move the policy's cameras; textures (textures.py) swap bank
materials onto the scene and the task objects. Sensor kinds (sensors.py) touch only proprio.
"""
from __future__ import annotations

from rrl_bench.perturb.condition import (
    CLEAN,
    CONDITIONS,
    ActiveCondition,
    Condition,
    UnknownConditionError,
    get_condition,
)
from rrl_bench.perturb.kinds import KINDS
from rrl_bench.perturb.params import PresetError
from rrl_bench.perturb.presets import DEFAULT_SEVERITY, SEVERITIES, load_presets

__all__ = [
    "CLEAN", "CONDITIONS", "KINDS", "SEVERITIES", "DEFAULT_SEVERITY", "ActiveCondition", "Condition",
    "PresetError", "UnknownConditionError", "get_condition", "load_presets",
]
