"""Presets: the built-in set loads; malformed files are rejected with one line; ids parse."""
from __future__ import annotations

import textwrap

import pytest

from rrl_bench.perturb import CONDITIONS, PresetError, UnknownConditionError, get_condition, load_presets
from rrl_bench.perturb.presets import BUILTIN_DIR, ENV_VAR, SEVERITIES, resolve

REQUIRED = ("clean", "light-position", "light-direction", "object-color", "random-object", "all-visual",
            "sensor-noise", "sensor-dropout", "camera-pose", "texture", "light-intensity", "light-color",
            "camera-fov", "moving-light", "camera-jitter", "moving-object", "moving-background", "object-mass",
            "object-friction", "joint-damping", "object-size")

GOOD = """
description = "a test preset"
[easy.light_position]
low = [-1.2, -1.2, 3.8]
high = [-0.8, -0.8, 4.2]
[medium.light_position]
[hard.light_position]
low = [-3, -3, 1]
high = [3, 3, 6]
"""


def write(tmp_path, name, text):
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_builtin_presets_load_and_registry_lists_required_ids():
    presets = load_presets([BUILTIN_DIR])
    for pid in presets:
        for sev in SEVERITIES:
            assert resolve(pid, sev, presets)
    assert set(REQUIRED) <= set(CONDITIONS)
    for cid, cond in CONDITIONS.items():
        d = cond.describe()
        assert d["id"] == cid and d["description"]


def test_all_visual_has_the_four_visual_kinds():
    kinds = [k for k, _ in get_condition("all-visual").components]
    assert kinds == ["light_position", "light_direction", "object_color", "random_object"]


def test_medium_is_the_papers_range():
    (kind, p), = get_condition("light-position").components
    assert p.low == (-1.0, -1.0, 2.0) and p.high == (0.5, 0.5, 5.0)
    (_, p), = get_condition("light-direction").components
    assert p.low == (-0.25, -0.25, -1.0) and p.high == (0.25, 0.25, -0.5)
    (_, p), = get_condition("object-color").components
    assert p.scale == (0.8, 1.2) and p.offset == (-0.52, 0.52)
    (_, p), = get_condition("random-object").components
    assert p.size == (0.03, 0.04) and set(p.types) == {"sphere", "capsule", "ellipsoid", "cylinder", "box"}
    (_, p), = get_condition("sensor-noise").components
    assert p.std == 0.02


@pytest.mark.parametrize("text, fragment", [
    ("description = 'x'\n[easy.light_position]\nlow = [1, 2]\n[medium.light_position]\n[hard.light_position]\n",
     "easy.light_position.low: expected a list of 3 numbers"),
    ("description = 'x'\n[easy.light_position]\nlow = [1, 1, 1]\nhigh = [0, 0, 0]\n[medium.light_position]\n"
     "[hard.light_position]\n", "exceeds high"),
    ("description = 'x'\n[easy.light_position]\n[medium.light_position]\n", "missing [hard] table"),
    ("description = 'x'\n[easy.fog]\n[medium.fog]\n[hard.fog]\n", "easy.fog: unknown kind"),
    ("description = 'x'\n[easy.sensor_noise]\nsigma = 1\n[medium.sensor_noise]\n[hard.sensor_noise]\n",
     "unknown field 'sigma'"),
    ("description = 'x'\ncolour = 1\n[easy.sensor_noise]\n[medium.sensor_noise]\n[hard.sensor_noise]\n",
     "unknown key 'colour'"),
    ("[easy.sensor_noise]\n[medium.sensor_noise]\n[hard.sensor_noise]\n", "description"),
    ("description = 'x'\n[easy\n", "invalid TOML"),
    ("description = 'x'\n[easy.random_object]\ncount = 9\n[medium.random_object]\n[hard.random_object]\n",
     "easy.random_object.count"),
    ("description = 'x'\n[easy.random_object]\ntypes = ['torus']\n[medium.random_object]\n[hard.random_object]\n",
     "unknown 'torus'"),
    ("description = 'x'\n[easy.object_color]\nscale = [1.2, 0.8]\n[medium.object_color]\n[hard.object_color]\n",
     "low 1.2 is above high 0.8"),
    ("description = 'x'\n[easy.light_direction]\nlow = [-1, -1, -1]\nhigh = [1, 1, 1]\n[medium.light_direction]\n"
     "[hard.light_direction]\n", "zero vector"),
    ("description = 'x'\n[easy]\n[medium.sensor_noise]\n[hard.sensor_noise]\n", "no perturbation kinds"),
    ("description = 'x'\n[easy.sensor_noise]\nstd = 'big'\n[medium.sensor_noise]\n[hard.sensor_noise]\n",
     "expected a number"),
    ("description = 'x'\ninclude = ['nope']\n", "unknown preset 'nope'"),
])
def test_malformed_preset_is_rejected_with_one_line(tmp_path, text, fragment):
    write(tmp_path, "bad", text)
    with pytest.raises(PresetError) as exc:
        load_presets([tmp_path])
    msg = str(exc.value)
    assert fragment in msg, msg
    assert "\n" not in msg
    assert "bad.toml" in msg


def test_id_must_match_file_and_not_clash(tmp_path):
    write(tmp_path, "mine", 'id = "other"\n' + GOOD)
    with pytest.raises(PresetError, match="must match the file name"):
        load_presets([tmp_path])
    (tmp_path / "mine.toml").unlink()
    write(tmp_path, "light-position", GOOD)
    with pytest.raises(PresetError, match="already defined"):
        load_presets([BUILTIN_DIR, tmp_path])


def test_include_cycle_and_duplicate_kind(tmp_path):
    write(tmp_path, "a", 'description = "a"\ninclude = ["b"]\n')
    write(tmp_path, "b", 'description = "b"\ninclude = ["a"]\n')
    with pytest.raises(PresetError, match="include cycle"):
        load_presets([tmp_path])
    (tmp_path / "a.toml").unlink()
    (tmp_path / "b.toml").unlink()
    write(tmp_path, "c", GOOD)
    write(tmp_path, "d", 'description = "d"\ninclude = ["c"]\n' + GOOD.split("\n", 2)[2])
    with pytest.raises(PresetError, match="applied twice"):
        load_presets([tmp_path])


def test_user_preset_from_env_var_needs_no_code(tmp_path, monkeypatch):
    write(tmp_path, "dim-light", GOOD)
    monkeypatch.setenv(ENV_VAR, str(tmp_path))
    CONDITIONS.reload()
    try:
        cond = get_condition("dim-light@hard")
        assert cond.id == "dim-light@hard"
        assert cond.components[0][1].high == (3.0, 3.0, 6.0)
        assert "dim-light" in CONDITIONS
    finally:
        monkeypatch.delenv(ENV_VAR)
        CONDITIONS.reload()
    with pytest.raises(UnknownConditionError):
        get_condition("dim-light")


def test_condition_ids_parse():
    assert get_condition("light-position").id == "light-position"
    assert get_condition("light-position@medium").id == "light-position"
    assert get_condition("light-position@hard").components[0][1].high == (2.0, 2.0, 6.0)
    combo = get_condition("light-position@hard+sensor-noise")
    assert combo.id == "light-position@hard+sensor-noise"
    assert [k for k, _ in combo.components] == ["light_position", "sensor_noise"]
    assert combo.visual and combo.sensor
    assert get_condition("clean+object-color").id == "object-color"
    assert get_condition("clean").components == ()


@pytest.mark.parametrize("bad, fragment", [
    ("fog", "unknown condition 'fog'"),
    ("light-position@extreme", "unknown severity 'extreme'"),
    ("object-color+object-color@hard", "appears twice"),
    ("all-visual+light-position", "applies light_position twice"),
    ("", "empty condition id"),
])
def test_bad_condition_ids(bad, fragment):
    with pytest.raises(UnknownConditionError) as exc:
        get_condition(bad)
    assert fragment in str(exc.value) and "\n" not in str(exc.value)
