import h5py
import numpy as np
import pytest

from rrl_bench.demos.format import DemoFormatError, DemoSet, Episode, load_demos, make_episode, save_demos
from demo_helpers import synthetic_episode


def test_round_trip_keeps_every_field_and_dtype(tmp_path, synthetic_set):
    path = save_demos(synthetic_set, tmp_path / "set.h5").path
    back = load_demos(path)
    assert (back.task_id, back.horizon, back.source, back.metadata) == \
        (synthetic_set.task_id, synthetic_set.horizon, synthetic_set.source, synthetic_set.metadata)
    for a, b in zip(synthetic_set.episodes, back.episodes, strict=True):
        for name in ("states", "proprio", "actions", "rewards", "success"):
            assert getattr(b, name).dtype == getattr(a, name).dtype
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
        assert b.sim_states.keys() == a.sim_states.keys()
        for k in a.sim_states:
            np.testing.assert_array_equal(b.sim_states[k], a.sim_states[k])
        assert (b.seed, b.info, b.length) == (a.seed, a.info, a.length)
    assert back.episodes[0].states.shape == (6, 3) and back.episodes[0].actions.shape == (5, 2)


def test_sim_state_equal_to_states_is_stored_once_and_read_back(tmp_path):
    ep = synthetic_episode()
    ep = make_episode(ep.states, ep.proprio, ep.actions, ep.rewards, ep.success, {**ep.sim_states, "obs": ep.states})
    path = save_demos(DemoSet("mjrl/reacher", 150, {}, (ep,)), tmp_path / "s.h5").path
    with h5py.File(path) as f:
        assert isinstance(f["episode_000000/sim_state"].get("obs", getlink=True), h5py.SoftLink)
    np.testing.assert_array_equal(load_demos(path).episodes[0].sim_states["obs"], ep.states)


def test_unknown_seed_round_trips_as_none(tmp_path):
    ep = synthetic_episode()
    ep = Episode(**{**ep.__dict__, "seed": None})
    assert load_demos(save_demos(DemoSet("mjrl/reacher", 150, {}, (ep,)), tmp_path / "s.h5").path).episodes[0].seed is None


@pytest.mark.parametrize("field,value,match", [
    ("actions", np.zeros((5, 2), np.float64), "actions has dtype float64, expected float32"),
    ("states", np.zeros((5, 3)), r"states has shape \(5, 3\), expected \(6, n\)"),
    ("success", np.zeros(4, bool), "success has shape"),
    ("rewards", np.full(5, np.nan), "rewards contains NaN"),
])
def test_bad_episode_fields_are_rejected(tmp_path, field, value, match):
    ep = Episode(**{**synthetic_episode().__dict__, field: value})
    with pytest.raises(DemoFormatError, match=match):
        save_demos(DemoSet("mjrl/reacher", 150, {}, (ep,)), tmp_path / "x.h5")


def test_sim_state_rows_must_match_states():
    ep = synthetic_episode(T=5)
    with pytest.raises(DemoFormatError, match=r"sim_state/qpos has shape \(5, 4\)"):
        make_episode(ep.states, ep.proprio, ep.actions, ep.rewards, ep.success, {"qpos": np.zeros((5, 4))})


def test_episodes_must_agree_on_widths_and_keys(tmp_path):
    a, b = synthetic_episode(S=3), synthetic_episode(S=4)
    with pytest.raises(DemoFormatError, match="episode 1 states width"):
        save_demos(DemoSet("mjrl/reacher", 150, {}, (a, b)), tmp_path / "x.h5")
    assert not list(tmp_path.iterdir())  # nothing written, not even a temp file


def _one_line(e):
    msg = str(e.value)
    assert "\n" not in msg
    return msg


def test_truncated_file_is_rejected_with_one_line(tmp_path, synthetic_set):
    path = save_demos(synthetic_set, tmp_path / "set.h5").path
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(DemoFormatError) as e:
        load_demos(path)
    assert "truncated or corrupt" in _one_line(e) and str(path) in _one_line(e)


def test_garbage_and_missing_files_are_rejected(tmp_path):
    (tmp_path / "junk.h5").write_bytes(b"not hdf5 at all" * 10)
    with pytest.raises(DemoFormatError):
        load_demos(tmp_path / "junk.h5")
    with pytest.raises(DemoFormatError, match="no such demo file"):
        load_demos(tmp_path / "absent.h5")


def test_flipped_data_bytes_are_caught_by_checksums(tmp_path, synthetic_set):
    path = save_demos(synthetic_set, tmp_path / "set.h5").path
    with h5py.File(path) as f:
        offset = f["episode_000000/actions"].id.get_chunk_info(0).byte_offset
    data = bytearray(path.read_bytes())
    data[offset + 8] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(DemoFormatError) as e:
        load_demos(path)
    _one_line(e)


def test_missing_datasets_and_foreign_files_are_rejected(tmp_path, synthetic_set):
    path = save_demos(synthetic_set, tmp_path / "set.h5").path
    with h5py.File(path, "a") as f:
        del f["episode_000001/rewards"]
    with pytest.raises(DemoFormatError, match="episode_000001 lacks rewards"):
        load_demos(path)
    with h5py.File(path, "a") as f:
        del f["episode_000001"]
    with pytest.raises(DemoFormatError, match="expected 2 episode groups, found 1"):
        load_demos(path)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(DemoFormatError, match="not an rrl-bench demo file"):
        load_demos(tmp_path / "other.h5")


def test_overwrite_is_atomic(tmp_path, synthetic_set, monkeypatch):
    path = save_demos(synthetic_set, tmp_path / "set.h5").path
    before = path.read_bytes()
    import rrl_bench.demos.format as fmt

    def boom(group, ep):
        raise RuntimeError("disk full")

    monkeypatch.setattr(fmt, "_write_episode", boom)
    with pytest.raises(RuntimeError):
        save_demos(synthetic_set, path)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["set.h5"]
