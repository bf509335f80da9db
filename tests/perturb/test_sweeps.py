"""Strength levels (`id@0.25`): one random stream for every level, pixel change growing with strength."""
from __future__ import annotations

import numpy as np
import pytest

from rrl_bench.perturb import UnknownConditionError, get_condition

from .conftest import Switch, build

LEVELS = (0, 0.25, 0.5, 0.75, 1)
FACTORS = ("light-position", "light-direction", "light-intensity", "light-color", "object-color", "camera-pose",
           "camera-fov", "texture", "moving-light", "camera-jitter", "moving-background")
SEEDS = (0, 1, 2)


@pytest.mark.parametrize("task_id", ["adroit/door", "dmc/walker-walk"])
def test_pixel_change_grows_with_strength_on_the_same_seeds(task_id):
    env = build(task_id, size=32)
    conds = Switch(env, [f"{f}@{s}" for f in FACTORS for s in LEVELS])
    base = {s: conds.use("clean").reset(seed=s)[0]["pixels"].astype(np.int16) for s in SEEDS}
    for f in FACTORS:
        change = np.array([[np.abs(conds.use(f"{f}@{lv}").reset(seed=s)[0]["pixels"] - base[s]).mean() for s in SEEDS]
                           for lv in LEVELS])  # (level, seed): mean |pixel - clean pixel|
        again = np.array([np.abs(conds.use(f"{f}@0.5").reset(seed=s)[0]["pixels"] - base[s]).mean() for s in SEEDS])
        assert np.array_equal(again, change[2]), f"{task_id} {f}: a level is not reproducible"
        if not (f == "object-color" and task_id == "adroit/door"):  # door's textured wood: docs/conditions.md
            assert change[0].max() == 0, f"{task_id} {f}: strength 0 is not clean"
        mean = change.mean(axis=1)
        assert np.all(np.diff(mean) >= 0) and mean[-1] > mean[1] > mean[0], f"{task_id} {f}: {np.round(mean, 2)}"
        assert np.all(np.diff(change, axis=0) >= 0), f"{task_id} {f}: not monotone per seed {np.round(change, 2)}"
    env.close()


def test_levels_share_their_draws():
    """Strength s scales the hard draw towards the neutral light: q_s = n + s (q_1 - n), same seed."""
    env = build("adroit/door", pixels=False)
    conds = Switch(env, ["light-position@0.3", "light-position@1"])
    n = np.array(dict(get_condition("light-position@0").components)["light_position"].low)
    q = {lv: np.array(conds.use(f"light-position@{lv}").reset(seed=4)[1]["condition_params"]
                      ["light_position"]["lights"][0]["sample"]) for lv in ("0.3", "1")}
    assert np.allclose(q["0.3"], n + 0.3 * (q["1"] - n))
    assert not np.allclose(q["1"], n)
    env.close()


def test_strength_ids():
    c = get_condition("light-position@0.250")
    assert c.id == "light-position@0.25" and c.seed_key == "light-position@strength"
    assert get_condition("light-position@hard").seed_key == "light-position@hard"  # existing ids keep their draws
    assert get_condition("object-color").seed_key == "object-color"
    hard = dict(get_condition("camera-pose@hard").components)["camera_pose"]
    assert dict(get_condition("camera-pose@1").components)["camera_pose"] == hard  # 1 = the hard ranges
    assert dict(get_condition("camera-pose@0").components)["camera_pose"].shift == (0.0, 0.0)
    for bad, fragment in [("light-position@2", "outside [0, 1]"),                           ("light-position@-0.1", "outside [0, 1]"), ("light-position@x", "unknown severity 'x'")]:
        with pytest.raises(UnknownConditionError, match=fragment.replace("[", r"\[").replace("]", r"\]")) as exc:
            get_condition(bad)
        assert "\n" not in str(exc.value)


def test_injected_objects_and_dropouts_vanish_at_strength_zero_and_grow_with_it():
    env = build("adroit/door", size=32)
    ids = [f"{f}@{lv}" for f in ("random-object", "moving-object") for lv in (0, 0.5, 1)]
    conds = Switch(env, ids)
    seeds = (0, 1, 2, 3)
    base = {s: conds.use("clean").reset(seed=s)[0]["pixels"].astype(np.int16) for s in seeds}
    for f in ("random-object", "moving-object"):
        change = {lv: np.mean([np.abs(conds.use(f"{f}@{lv}").reset(seed=s)[0]["pixels"] - base[s]).mean()
                               for s in seeds]) for lv in (0, 0.5, 1)}
        assert change[0] == 0 and change[1] > change[0.5] > 0, f"{f}: {change}"
    env.close()
    hard = dict(get_condition("sensor-dropout@1").components)["sensor_dropout"]
    assert hard == dict(get_condition("sensor-dropout@hard").components)["sensor_dropout"]
    env = build("adroit/door", "sensor-dropout@0", pixels=False)
    ref = build("adroit/door", pixels=False)
    for e in (env, ref):
        e.reset(seed=5)
    zeros = np.zeros(env.action_space.shape)
    for _ in range(30):
        assert np.array_equal(env.step(zeros)[0]["proprio"], ref.step(zeros)[0]["proprio"])
    env.close()
    ref.close()


def test_a_kind_without_a_neutral_has_no_strength():
    from dataclasses import dataclass

    from rrl_bench.perturb.params import Number, Params

    @dataclass(frozen=True)
    class Fixed(Params):
        KIND = "fixed"
        FIELDS = {"x": Number(1.0)}
        x: float = 1.0

    with pytest.raises(ValueError, match="fixed has no continuous strength"):
        Fixed().at_strength(0.5)
