import json
import os
import pickle

import h5py
import numpy as np
import pytest

import rrl_bench
from rrl_bench.demos.format import load_demos, save_demos
from rrl_bench.demos.minari_import import import_minari
from rrl_bench.demos.pickle_import import import_pickle
from rrl_bench.demos.rebuild import DemoImportError
from rrl_bench.demos.replay import render_demos
from rrl_bench.demos.safe_pickle import UnsafePickleError

from demo_helpers import RandomExpert

TASK_KEYS = ("qpos", "qvel", "door_body_pos")


def _door_episodes(lengths=(12, 9)):
    """Live random-action door episodes: (observations T+1, actions, sim states T+1, reset seed)."""
    env = rrl_bench.make("adroit/door", pixels=False)
    out = []
    for i, T in enumerate(lengths):
        obs, _ = env.reset(seed=i)
        expert = RandomExpert(i)
        O, A, S = [obs["state"]], [], [env.sim.get_sim_state()]
        for _ in range(T):
            a = np.asarray(expert.act(env), np.float32)
            obs, *_ = env.step(a)
            O.append(obs["state"])
            A.append(a)
            S.append(env.sim.get_sim_state())
        out.append((np.array(O), np.array(A), {k: np.stack([s[k] for s in S]) for k in TASK_KEYS}, i))
    return out


@pytest.fixture(scope="module")
def door():
    return _door_episodes()


def _write_minari(root, episodes, state_where="infos/state", metadata_json=True, initial_keys=()):
    """A dataset in Minari's documented HDF5 layout: <root>/D4RL/door/human-v2/data/main_data.hdf5."""
    data = root / "D4RL" / "door" / "human-v2" / "data"
    data.mkdir(parents=True)
    meta = {"dataset_id": "D4RL/door/human-v2", "minari_version": "0.5.4", "total_episodes": len(episodes),
            "env_spec": json.dumps({"id": "AdroitHandDoor-v1", "max_episode_steps": 300})}
    with h5py.File(data / "main_data.hdf5", "w") as f:
        if not metadata_json:
            f.attrs.update(meta)
        for i, (O, A, S, seed) in enumerate(episodes):
            g = f.create_group(f"episode_{i}")
            g.attrs.update({"id": i, "total_steps": len(A), "seed": seed})
            g["observations"], g["actions"] = O, A
            g["rewards"] = np.zeros(len(A))
            g["terminations"], g["truncations"] = np.zeros(len(A), bool), np.zeros(len(A), bool)
            infos = g.create_group("infos")
            infos["success"] = np.zeros(len(O), bool)
            if state_where:
                st = g.require_group(state_where)
                for k in TASK_KEYS:
                    if k not in initial_keys:
                        st[k] = S[k]
            for k in initial_keys:
                g.attrs[f"options/initial_state_dict/{k}"] = S[k][0]
    if metadata_json:
        (data / "metadata.json").write_text(json.dumps(meta))
    return data


def test_minari_import_restores_every_recorded_step(tmp_path, monkeypatch, door):
    _write_minari(tmp_path, door)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    ds = import_minari("D4RL/door/human-v2")  # found by id under Minari's root; task from the env id
    assert ds.task_id == "adroit/door" and ds.source["id"] == "D4RL/door/human-v2"
    assert ds.source["version"] == "0.5.4" and [e.length for e in ds.episodes] == [12, 9]
    for ep, (O, A, S, seed) in zip(ds.episodes, door):
        assert ep.seed == seed and ep.info["import_mode"] == "restored"
        np.testing.assert_array_equal(ep.sim_states["qpos"], S["qpos"])
        np.testing.assert_array_equal(ep.actions, A)
        assert ep.info["step_qpos_max_abs_diff"] < 1e-9  # our physics steps s_t to the recorded s_t+1
        assert 0 <= ep.info["obs_max_abs_diff"] < 0.05
    back = load_demos(save_demos(ds, tmp_path / "door.h5").path)
    assert sum(len(b.frames) for b in render_demos(back, episodes=[1], image_size=16, shadow_size=0)) == 10


def test_minari_folder_path_root_attrs_and_initial_state_options(tmp_path, door):
    # older layout: metadata in the file's attrs; door position only in the reset options
    data = _write_minari(tmp_path, door, state_where="infos", metadata_json=False, initial_keys=("door_body_pos",))
    ds = import_minari(data.parent)
    assert ds.task_id == "adroit/door" and ds.episodes[0].info["import_mode"] == "restored"
    np.testing.assert_array_equal(ds.episodes[0].sim_states["door_body_pos"][-1], door[0][2]["door_body_pos"][0])


def test_minari_without_simulator_state_is_refused(tmp_path, door):
    data = _write_minari(tmp_path, door, state_where=None)
    with pytest.raises(DemoImportError, match="cannot restore the simulator") as e:
        import_minari(data / "main_data.hdf5")
    assert "\n" not in str(e.value)
    with pytest.raises(DemoImportError, match="not found"):
        import_minari("D4RL/door/absent-v9")


def _paths(door, with_infos=False):
    paths = []
    for O, A, S, _ in door:
        p = {"observations": O[:-1], "actions": A, "rewards": np.zeros(len(A)),
             "init_state_dict": {k: S[k][0] for k in TASK_KEYS}}
        if with_infos:
            p["env_infos"] = {k: S[k][:-1] for k in TASK_KEYS}
        paths.append(p)
    return paths


def test_pickle_import_resimulates_from_the_initial_state(tmp_path, door, monkeypatch):
    """Without a per-step state or an observation layout (test_observed_import.py), actions replay open loop."""
    monkeypatch.setattr("rrl_bench.demos.rebuild.has_layout", lambda task_id: False)
    path = tmp_path / "door-v0_demos.pickle"
    path.write_bytes(pickle.dumps(_paths(door)))
    ds = import_pickle(path)  # task from the file name, as hand_dapg names them
    assert ds.task_id == "adroit/door" and ds.source["format"] == "hand_dapg-pickle"
    for ep, (O, A, S, _) in zip(ds.episodes, door):
        assert ep.info["import_mode"] == "resimulated" and ep.seed is None
        assert ep.info["obs_max_abs_diff"] == 0.0  # the same simulator: open loop is exact
        np.testing.assert_array_equal(ep.states, O)


def test_pickle_with_per_step_infos_is_restored(tmp_path, door):
    path = tmp_path / "demos.pkl"
    path.write_bytes(pickle.dumps({"paths": _paths(door, with_infos=True)}))
    ds = import_pickle(path, task_id="adroit/door")
    assert all(e.info["import_mode"] == "restored" for e in ds.episodes)
    np.testing.assert_array_equal(ds.episodes[0].sim_states["qpos"][:-1], door[0][2]["qpos"][:-1])


def test_demos_longer_than_the_horizon_are_kept_or_truncated(tmp_path):
    long_ep = _door_episodes(lengths=(205,))
    path = tmp_path / "door_long.pickle"
    path.write_bytes(pickle.dumps(_paths(long_ep)))
    kept = import_pickle(path)
    assert kept.episodes[0].length == 205 and kept.metadata["n_longer_than_horizon"] == 1
    cut = import_pickle(path, long="truncate")
    ep = cut.episodes[0]
    assert ep.length == 200 and ep.states.shape[0] == 201 and ep.info == {**ep.info, "truncated": True,
                                                                          "original_length": 205}
    np.testing.assert_array_equal(ep.states, kept.episodes[0].states[:201])


def test_pickle_errors_are_one_line(tmp_path, door):
    (tmp_path / "demos.pickle").write_bytes(pickle.dumps(_paths(door)))
    with pytest.raises(DemoImportError, match="cannot tell the task"):
        import_pickle(tmp_path / "demos.pickle")
    (tmp_path / "door.pickle").write_bytes(pickle.dumps({"observations": 1}))
    with pytest.raises(DemoImportError, match="expected a list of path dicts"):
        import_pickle(tmp_path / "door.pickle")
    bad = _paths(door)
    bad[0]["actions"] = bad[0]["actions"][:, :5]
    (tmp_path / "door2.pickle").write_bytes(pickle.dumps(bad))
    with pytest.raises(DemoImportError, match="actions have width 5, adroit/door takes 28"):
        import_pickle(tmp_path / "door2.pickle")


def test_pickle_import_refuses_code(tmp_path):
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    (tmp_path / "door.pickle").write_bytes(pickle.dumps([Evil()]))
    with pytest.raises(UnsafePickleError):
        import_pickle(tmp_path / "door.pickle")
    assert not marker.exists()
