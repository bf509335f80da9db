"""Object mass and the object/robot masks from MuJoCo's segmentation render."""
import numpy as np
import pytest

import rrl_bench
from rrl_bench.saliency.masks import Segmenter, object_geoms, object_mass, robot_geoms
from rrl_bench.tasks import get_task


def test_object_mass_is_one_on_the_mask_area_share_when_uniform_and_in_between_otherwise():
    rng = np.random.default_rng(0)
    mask = np.zeros((12, 12), bool)
    mask[2:6, 3:9] = True
    on_mask = np.where(mask, rng.uniform(0.1, 1.0, mask.shape), 0.0)
    assert object_mass(on_mask, mask) == 1.0
    assert object_mass(np.where(mask, 0.0, 1.0), mask) == 0.0
    assert object_mass(np.ones(mask.shape), mask) == pytest.approx(mask.mean())
    value = object_mass(rng.uniform(0, 1, mask.shape), mask)
    assert 0.0 < value < 1.0
    assert object_mass(np.zeros(mask.shape), mask) is None  # nothing to share out


def test_object_mass_rejects_negative_maps_and_shape_mismatch():
    with pytest.raises(ValueError, match="non-negative"):
        object_mass(-np.ones((4, 4)), np.ones((4, 4), bool))
    with pytest.raises(ValueError, match="differ in shape"):
        object_mass(np.ones((4, 4)), np.ones((4, 5), bool))


def test_door_masks_cover_door_and_hand_and_not_the_injected_object():
    task = get_task("adroit/door")
    env = rrl_bench.make(task.id, condition="random-object", image_size=32, shadow_size=0)
    model = env.sim.model
    objects, robot = object_geoms(model, task), robot_geoms(model)
    names = {model.body(model.geom_bodyid[g]).name for g in objects}
    assert names == {"frame", "door", "latch"}
    assert model.geom("V_palm").id in robot and not objects & robot
    rig = {g for g in range(model.ngeom) if model.body(model.geom_bodyid[g]).name == "rrl_distractors"}
    assert not rig & (objects | robot)
    seg = Segmenter(model, 32, objects, robot)
    try:
        env.reset(seed=0)
        masks = seg.masks(env.sim.data, model.camera("top").id)
    finally:
        seg.close()
        env.close()
    assert masks.shape == (2, 32, 32)
    assert masks[0].any() and masks[1].any() and not (masks[0] & masks[1]).any()
    assert not (masks[0] | masks[1]).all()  # the table and floor are neither
