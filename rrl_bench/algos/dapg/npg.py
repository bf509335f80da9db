"""Natural policy gradient pieces: Fisher-vector products, conjugate gradient, the step.

Follows mjrl: F v is the Hessian of the mean KL (double backward) plus damping * v; CG
starts from zero; the step is alpha = sqrt(delta / (g^T F^-1 g + 1e-20)) along F^-1 g,
so the second-order KL of the step is delta / 2.
"""
from __future__ import annotations

from typing import Callable

import torch

from rrl_bench.algos.dapg.policy import GaussianMLP


def flat_grad(y: torch.Tensor, params, create_graph: bool = False) -> torch.Tensor:
    grads = torch.autograd.grad(y, params, create_graph=create_graph)
    return torch.cat([g.reshape(-1) for g in grads])


def fisher_vector_product(policy: GaussianMLP, obs: torch.Tensor, damping: float = 1e-4
                          ) -> Callable[[torch.Tensor], torch.Tensor]:
    """v -> (Hessian of mean KL at the current policy) v + damping v."""
    params = list(policy.parameters())
    with torch.no_grad():
        old_mean, old_log_std = policy.mean(obs), policy.log_std.detach().clone()
    kl = policy.kl_from(obs, old_mean, old_log_std)
    grad_kl = flat_grad(kl, params, create_graph=True)

    def fvp(v: torch.Tensor) -> torch.Tensor:
        hv = torch.autograd.grad(grad_kl @ v, params, retain_graph=True)  # CG calls this repeatedly
        return torch.cat([g.reshape(-1) for g in hv]) + damping * v

    return fvp


def conjugate_gradient(matvec: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int = 10,
                       tol: float = 1e-10) -> torch.Tensor:
    """Solve A x = b for symmetric positive definite A given only x -> A x, starting from x = 0."""
    x = torch.zeros_like(b)
    r, p = b.clone(), b.clone()
    rr = r @ r
    for _ in range(iters):
        if rr < tol:
            break
        Ap = matvec(p)
        alpha = rr / (p @ Ap)
        x += alpha * p
        r -= alpha * Ap
        rr_new = r @ r
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def surrogate_gradient(policy: GaussianMLP, obs: torch.Tensor, act: torch.Tensor, adv: torch.Tensor) -> torch.Tensor:
    """Gradient of mean(pi/pi_old * A) at pi = pi_old, i.e. of mean(log pi * A)."""
    logp = policy.log_prob(obs, act)
    ratio = torch.exp(logp - logp.detach())
    return flat_grad((ratio * adv).mean(), list(policy.parameters()))


def npg_step(policy: GaussianMLP, grad: torch.Tensor, fisher_obs: torch.Tensor, delta: float,
             cg_iters: int = 10, damping: float = 1e-4) -> dict:
    """theta += sqrt(delta / (g^T F^-1 g)) F^-1 g, with F from `fisher_obs` only."""
    fvp = fisher_vector_product(policy, fisher_obs, damping)
    direction = conjugate_gradient(fvp, grad, cg_iters)
    gFg = float(grad @ direction)
    alpha = (delta / (abs(gFg) + 1e-20)) ** 0.5
    policy.set_flat_params(policy.flat_params() + alpha * direction)
    policy.clamp_log_std()
    return {"alpha": alpha, "gFg": gFg}
