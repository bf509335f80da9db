"""Reading the DAPG authors' released policies without running their code."""
import os
import pickle
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import torch

from rrl_bench.demos.experts.released import WEIGHTS_DIR
from rrl_bench.demos.mjrl_policy import (PolicyWeights, UnsafePickleError, load_policy, read_mjrl_pickle,
                                         save_policy)

HAND_DAPG = Path(__file__).resolve().parents[3] / "shared" / "third_party" / "hand_dapg"


class _VariableFunctions:  # stands in for torch._C._VariableFunctions, which cannot be pickled itself
    pass


_VariableFunctions.__module__ = "rrl_test_vf"
_VF_GLOBAL, _TORCH_VF_GLOBAL = b"rrl_test_vf\n_VariableFunctions\n", b"torch._C\n_VariableFunctions\n"


class _TanhByName:
    """How mjrl pickles its nonlinearity: getattr(torch._C._VariableFunctions, "tanh")."""

    def __reduce__(self):
        return getattr, (_VariableFunctions, "tanh")


@pytest.fixture
def fake_mjrl(monkeypatch):
    """Modules named like mjrl's, so a pickle the test writes refers to mjrl classes."""
    mods = {}
    for name, cls in (("mjrl.utils.fc_network", "FCNetwork"), ("mjrl.policies.gaussian_mlp", "MLP")):
        mod = types.ModuleType(name)
        base = torch.nn.Module if cls == "FCNetwork" else object
        setattr(mod, cls, type(cls, (base,), {"__module__": name}))
        mods[name] = mod
    for name in ("mjrl", "mjrl.utils", "mjrl.policies"):
        monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    vf = types.ModuleType("rrl_test_vf")
    vf._VariableFunctions = _VariableFunctions
    mods["rrl_test_vf"] = vf
    for name, mod in mods.items():
        monkeypatch.setitem(sys.modules, name, mod)
    return mods["mjrl.utils.fc_network"].FCNetwork, mods["mjrl.policies.gaussian_mlp"].MLP


def _write_policy(path, fake_mjrl, sizes=(5, 8, 3), seed=0):
    FCNetwork, MLP = fake_mjrl
    torch.manual_seed(seed)
    net = FCNetwork()
    net.fc_layers = torch.nn.ModuleList(torch.nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:]))
    for name, n in (("in_shift", sizes[0]), ("in_scale", sizes[0]), ("out_shift", sizes[-1]), ("out_scale", sizes[-1])):
        setattr(net, name, torch.rand(n) + 0.5)
    net.nonlinearity = _TanhByName()
    policy = MLP()
    policy.model, policy.log_std = net, torch.nn.Parameter(-torch.ones(sizes[-1]))
    data = pickle.dumps(policy, protocol=3)  # protocol 3 has no frames: a GLOBAL can be renamed in place
    assert _VF_GLOBAL in data
    path.write_bytes(data.replace(_VF_GLOBAL, _TORCH_VF_GLOBAL))
    return net


def _direct(net, obs):
    """The mjrl FCNetwork forward pass, written against torch directly."""
    x = (torch.as_tensor(obs, dtype=torch.float32) - net.in_shift) / (net.in_scale + 1e-8)
    for layer in net.fc_layers[:-1]:
        x = torch.tanh(layer(x))
    return (net.fc_layers[-1](x) * net.out_scale + net.out_shift).detach().numpy()


def test_a_written_policy_reads_back_with_the_same_forward_pass(tmp_path, fake_mjrl):
    net = _write_policy(tmp_path / "p.pickle", fake_mjrl)
    p = read_mjrl_pickle(tmp_path / "p.pickle")
    obs = np.random.default_rng(0).standard_normal((7, 5))
    np.testing.assert_allclose(p.mean_action(obs), _direct(net, obs), rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(p.log_std, -np.ones(3))


def test_npz_round_trip_keeps_every_array(tmp_path, fake_mjrl):
    _write_policy(tmp_path / "p.pickle", fake_mjrl)
    p = read_mjrl_pickle(tmp_path / "p.pickle")
    q = load_policy(save_policy(p, tmp_path / "p.npz", {"licence": "Apache-2.0"}))
    for a, b in zip((*p.weights, *p.biases, p.in_shift, p.in_scale, p.out_shift, p.out_scale, p.log_std),
                    (*q.weights, *q.biases, q.in_shift, q.in_scale, q.out_shift, q.out_scale, q.log_std)):
        np.testing.assert_array_equal(a, b)
    assert q.meta["licence"] == "Apache-2.0" and q.meta["source_sha256"] == p.meta["source_sha256"]


class _RunsCode:
    def __reduce__(self):
        return os.system, (f"touch {self.flag}",)


def test_a_pickle_that_would_run_code_is_refused_before_it_runs(tmp_path):
    evil = _RunsCode()
    evil.flag = tmp_path / "ran"
    (tmp_path / "evil.pickle").write_bytes(pickle.dumps({"model": evil}))
    with pytest.raises(UnsafePickleError, match="refusing"):
        read_mjrl_pickle(tmp_path / "evil.pickle")
    assert not evil.flag.exists()


class _GetattrOnOther:
    def __reduce__(self):
        return getattr, (dict, "fromkeys")


def test_getattr_is_only_allowed_on_torch_function_names(tmp_path):
    (tmp_path / "p.pickle").write_bytes(pickle.dumps([_GetattrOnOther()], protocol=3))
    with pytest.raises(UnsafePickleError, match="getattr"):
        read_mjrl_pickle(tmp_path / "p.pickle")


def test_a_corrupt_policy_file_gives_one_line(tmp_path):
    (tmp_path / "p.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable policy file"):
        load_policy(tmp_path / "p.npz")


@pytest.mark.skipif(not HAND_DAPG.is_dir(), reason="the hand_dapg release is not in ../shared")
@pytest.mark.parametrize("task", ["door", "hammer", "pen", "relocate"])
def test_checked_in_weights_are_the_released_pickles(task):
    released = read_mjrl_pickle(HAND_DAPG / f"{task}-v0.pickle")
    ours = load_policy(WEIGHTS_DIR / f"{task}.npz")
    assert ours.meta["source_sha256"] == released.meta["source_sha256"]
    assert ours.meta["licence"] == "Apache-2.0" and ours.meta["source_commit"].startswith("9a1de23")
    obs = np.random.default_rng(1).standard_normal((4, ours.obs_dim))
    np.testing.assert_array_equal(ours.mean_action(obs), released.mean_action(obs))
    assert isinstance(ours, PolicyWeights)
