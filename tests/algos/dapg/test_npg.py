import numpy as np
import pytest
import torch

from rrl_bench.algos.dapg.bc import behaviour_clone
from rrl_bench.algos.dapg.gae import discount_cumsum, gae
from rrl_bench.algos.dapg.policy import GaussianMLP
from rrl_bench.algos.dapg.npg import conjugate_gradient, fisher_vector_product, npg_step, surrogate_gradient


def _tiny_policy(seed=0):
    torch.manual_seed(seed)
    policy = GaussianMLP(3, 2, hidden=(4,), seed=seed).double()
    with torch.no_grad():
        for p in policy.parameters():
            p.add_(0.3 * torch.randn_like(p))  # move off the tiny-init regime so the Fisher is not degenerate
    return policy


def test_fisher_vector_product_matches_explicit_fisher():
    policy = _tiny_policy()
    obs = torch.randn(50, 3, dtype=torch.float64)
    theta0 = policy.flat_params().clone()
    params = {n: p.detach() for n, p in policy.named_parameters()}
    buffers = dict(policy.named_buffers())
    with torch.no_grad():
        old_mean, old_log_std = policy.mean(obs), policy.log_std.clone()

    def kl_of(flat):  # mean KL(old || theta) as a pure function of the flat parameters
        i, new = 0, {}
        for n, p in params.items():
            new[n] = flat[i:i + p.numel()].view_as(p)
            i += p.numel()
        mean = torch.func.functional_call(policy, {**new, **buffers}, (obs,))
        log_std = new["log_std"]
        num = (old_mean - mean) ** 2 + torch.exp(2 * old_log_std) - torch.exp(2 * log_std)
        return (num / (2 * torch.exp(2 * log_std)) + log_std - old_log_std).sum(-1).mean()

    fisher = torch.autograd.functional.hessian(kl_of, theta0)
    fvp = fisher_vector_product(policy, obs, damping=0.0)
    v = torch.randn_like(theta0)
    explicit, implicit = fisher @ v, fvp(v)
    assert torch.linalg.norm(explicit - implicit) / torch.linalg.norm(explicit) < 1e-5
    damped = fisher_vector_product(policy, obs, damping=1e-4)(v)
    torch.testing.assert_close(damped, implicit + 1e-4 * v)


def test_conjugate_gradient_solves_spd_system():
    rng = np.random.default_rng(0)
    m = rng.standard_normal((6, 6))
    a = torch.as_tensor(m @ m.T + 6 * np.eye(6))
    b = torch.as_tensor(rng.standard_normal(6))
    x = conjugate_gradient(lambda v: a @ v, b, iters=10)
    np.testing.assert_allclose((a @ x).numpy(), b.numpy(), atol=1e-8)


def test_npg_step_kl_matches_the_normalised_step_size():
    policy = _tiny_policy(1)
    obs = torch.randn(200, 3, dtype=torch.float64)
    act = policy.mean(obs).detach() + torch.randn(200, 2, dtype=torch.float64)
    adv = torch.randn(200, dtype=torch.float64)
    with torch.no_grad():
        old_mean, old_log_std = policy.mean(obs), policy.log_std.clone()
    delta = 1e-3
    grad = surrogate_gradient(policy, obs, act, adv)
    npg_step(policy, grad, obs, delta, cg_iters=10, damping=1e-4)  # the paper code's settings
    with torch.no_grad():
        kl = float(policy.kl_from(obs, old_mean, old_log_std))
    assert kl == pytest.approx(delta / 2, rel=0.1)  # second-order KL of sqrt(delta/gFg) F^-1 g is delta/2


def test_bc_lowers_mse_and_sets_log_std_from_demo_spread():
    rng = np.random.default_rng(0)
    obs = rng.standard_normal((256, 5)).astype(np.float32)
    act = np.tanh(obs @ rng.standard_normal((5, 3))).astype(np.float32)
    policy = GaussianMLP(5, 3, hidden=(32, 32))
    stats = behaviour_clone(policy, obs, act, epochs=20, batch_size=32, lr=1e-3)
    assert stats["bc_mse_after"] < 0.5 * stats["bc_mse_before"]
    np.testing.assert_allclose(policy.log_std.detach().numpy(), np.log(act.std(0)), rtol=1e-5)


def test_gae_matches_hand_computation():
    r = np.array([1.0, 0.0, 2.0])
    v = np.array([0.5, 1.0, 1.5])
    g, lam = 0.9, 0.8
    # not terminated: bootstrap with the last value
    d = [r[0] + g * v[1] - v[0], r[1] + g * v[2] - v[1], r[2] + g * v[2] - v[2]]
    expected = [d[0] + g * lam * d[1] + (g * lam) ** 2 * d[2], d[1] + g * lam * d[2], d[2]]
    np.testing.assert_allclose(gae(r, v, False, g, lam), expected)
    d_term = d[:2] + [r[2] - v[2]]
    np.testing.assert_allclose(gae(r, v, True, g, lam)[-1], d_term[-1])
    np.testing.assert_allclose(discount_cumsum(r, g), [1 + 0.81 * 2, 0.9 * 2, 2])


def test_input_scale_floor_bounds_only_the_inputs_that_never_move():
    """input_scale_floor: an input constant on the demos gets scale `floor`, not ~0 (a 1e8 gain);
    the others keep mjrl's std, so the policy's output on the demos is unchanged for them."""
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(200, 4)).astype(np.float32)
    obs[:, 2] = 0.5  # a feature that never moves on the demos
    act = rng.normal(size=(200, 2)).astype(np.float32)
    plain, floored = GaussianMLP(4, 2, (8,), seed=0), GaussianMLP(4, 2, (8,), seed=0)
    plain.set_transforms(obs, act)
    floored.set_transforms(obs, act, scale_floor=0.01)
    assert float(plain.in_scale[2]) == 0.0 and float(floored.in_scale[2]) == pytest.approx(0.01)
    moved = [0, 1, 3]
    assert torch.equal(plain.in_scale[moved], floored.in_scale[moved])
    probe = torch.as_tensor(obs[:1].copy())
    probe[0, 2] += 1.0  # a distractor turns the feature on
    gain = lambda p: float((p.mean(probe) - p.mean(torch.as_tensor(obs[:1]))).abs().max())  # noqa: E731
    assert gain(floored) < gain(plain)
