"""Natural policy gradient (Kakade 2001) as mjrl implements it, in torch.

One update from a batch of episodes:

1. advantages by GAE (gamma 0.995, lambda 0.97, HERD Table 3) with the value
   baseline's predictions, the time limit bootstrapped (see :mod:`gae`), then
   whitened;
2. the vanilla gradient g of the importance-sampled surrogate at theta_old;
3. the natural direction x ~ F^-1 g by conjugate gradient (10 iterations) with
   exact Fisher-vector products: F v is the Hessian-vector product of the mean
   KL(pi_old || pi_theta) at theta_old, by double back-propagation, plus
   damping * v;
4. the normalised step theta += sqrt(delta / g^T x) * x, which moves the policy
   by a KL of about delta / 2 whatever the scale of the rewards. mjrl takes it
   unchecked; here the KL actually reached is measured and, only where it
   exceeds ``max_kl_factor * delta`` (the quadratic model broke down, e.g. on
   saturated tanh units), the step is halved until it does not;
5. log-std clamped, then the baseline refitted on the lambda-returns (after the
   policy step, as mjrl).

With a ``parameter_mask`` (0 for parameters to hold, e.g. the weights of a
robot's idle actions and observations, :mod:`idle`) the step is the natural
gradient within the free parameters: the gradient and every Fisher-vector
product are restricted to them, so CG solves F_ff x = g_f and the held
parameters never move.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch

from herd_robosuite.learning.baseline import ValueBaseline
from herd_robosuite.learning.cg import conjugate_gradient
from herd_robosuite.learning.gae import compute_gae
from herd_robosuite.learning.policies import GaussianMLPPolicy


@dataclass
class Batch:
    """Flattened episodes with their advantages and value targets."""

    obs: np.ndarray
    actions: np.ndarray
    timesteps: np.ndarray
    advantages: np.ndarray
    returns: np.ndarray


def fisher_vector_product(
    policy: GaussianMLPPolicy,
    obs: torch.Tensor,
    old_mean: torch.Tensor,
    old_log_std: torch.Tensor,
    vector: torch.Tensor,
    damping: float,
) -> torch.Tensor:
    """(F + damping I) v with F the Hessian of the mean KL at the current parameters."""
    params = list(policy.parameters())
    kl = policy.mean_kl(obs, old_mean, old_log_std)
    grads = torch.autograd.grad(kl, params, create_graph=True)
    flat_grad = torch.cat([g.reshape(-1) for g in grads])
    hvp = torch.autograd.grad(torch.dot(flat_grad, vector), params)
    return torch.cat([h.reshape(-1) for h in hvp]).detach() + damping * vector


class NPG:
    """Natural policy gradient with a value baseline.

    :param policy: the Gaussian policy to improve (updated in place).
    :param baseline: the value function (refitted in place after every step).
    :param step_size: delta of the normalised step sqrt(delta / g^T F^-1 g);
        1e-4 is HERD's (Table 3), a fine-tuning step; learning from scratch on
        dense-reward tasks works with mjrl's 0.05-0.1.
    :param gamma: discount factor.
    :param gae_lambda: GAE's lambda.
    :param cg_iterations: conjugate-gradient steps.
    :param cg_damping: added to the Fisher matrix's diagonal.
    :param fvp_fraction: fraction of the batch used in the Fisher-vector products
        (1.0: all of it, exact; mjrl's ``hvp_sample_frac``).
    :param max_kl_factor: the step is halved (at most 10 times) while the measured
        mean KL exceeds ``max_kl_factor * step_size`` (4x the KL the step aims
        at); None takes every step unchecked, as mjrl.
    :param parameter_mask: None, or 1/0 per flat parameter of ``policy``: 0 holds it fixed.
    """

    def __init__(
        self,
        policy: GaussianMLPPolicy,
        baseline: ValueBaseline,
        step_size: float = 1e-4,
        gamma: float = 0.995,
        gae_lambda: float = 0.97,
        cg_iterations: int = 10,
        cg_damping: float = 1e-4,
        fvp_fraction: float = 1.0,
        max_kl_factor: float | None = 2.0,
        parameter_mask: torch.Tensor | None = None,
    ):
        if step_size <= 0:
            raise ValueError(f"step_size must be positive, got {step_size}")
        if not 0.0 < fvp_fraction <= 1.0:
            raise ValueError(f"fvp_fraction must lie in (0, 1], got {fvp_fraction}")
        self.policy, self.baseline = policy, baseline
        self.step_size, self.gamma, self.gae_lambda = float(step_size), float(gamma), float(gae_lambda)
        self.cg_iterations, self.cg_damping, self.fvp_fraction = int(cg_iterations), float(cg_damping), fvp_fraction
        self.max_kl_factor = max_kl_factor
        self.parameter_mask = None
        if parameter_mask is not None:
            mask = torch.as_tensor(parameter_mask, dtype=torch.float64)
            if mask.shape != policy.flat_parameters().shape:
                raise ValueError(f"parameter_mask has shape {tuple(mask.shape)}, the policy has "
                                 f"{policy.flat_parameters().numel()} parameters")
            self.parameter_mask = mask

    def build_batch(self, episodes: Sequence) -> Batch:
        """GAE per episode with the baseline's current predictions (before its refit)."""
        if not episodes:
            raise ValueError("no episodes to learn from")
        obs, actions, timesteps, advantages, returns = [], [], [], [], []
        for ep in episodes:
            n = len(ep.rewards)
            t = np.arange(n) + ep.start_timestep
            values = self.baseline.predict(ep.obs, t)
            last_value = 0.0
            if not ep.terminated:  # the time limit (or sampler horizon) cut it: bootstrap V(s_T)
                last_value = float(self.baseline.predict(ep.final_obs[None], np.array([n + ep.start_timestep]))[0])
            adv, ret = compute_gae(ep.rewards, values, last_value, bool(ep.terminated), self.gamma, self.gae_lambda)
            obs.append(ep.obs), actions.append(ep.actions), timesteps.append(t)
            advantages.append(adv), returns.append(ret)
        return Batch(np.concatenate(obs), np.concatenate(actions), np.concatenate(timesteps),
                     np.concatenate(advantages), np.concatenate(returns))

    def update(self, episodes: Sequence, fvp_rng: np.random.Generator | None = None) -> dict:
        """One NPG step and one baseline fit; returns diagnostics."""
        batch = self.build_batch(episodes)
        adv = batch.advantages
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        obs = torch.as_tensor(batch.obs, dtype=torch.float64)
        actions = torch.as_tensor(batch.actions, dtype=torch.float64)
        adv_t = torch.as_tensor(adv)
        policy = self.policy
        with torch.no_grad():
            old_mean = policy(obs)
            old_log_std = policy.log_std.detach().clone()
            old_logp = policy.log_prob(obs, actions, mean=old_mean)

        params = list(policy.parameters())
        logp = policy.log_prob(obs, actions)
        surrogate = (torch.exp(logp - old_logp) * adv_t).mean()
        grad = torch.cat([g.reshape(-1) for g in torch.autograd.grad(surrogate, params)]).detach()
        mask = self.parameter_mask
        if mask is not None:
            grad = grad * mask

        if self.fvp_fraction < 1.0:
            rng = fvp_rng if fvp_rng is not None else np.random.default_rng(0)
            n = len(obs)
            idx = torch.as_tensor(rng.choice(n, size=max(1, int(self.fvp_fraction * n)), replace=False))
            fvp_obs, fvp_mean = obs[idx], old_mean[idx]
        else:
            fvp_obs, fvp_mean = obs, old_mean

        def fvp(v: torch.Tensor) -> torch.Tensor:
            product = fisher_vector_product(policy, fvp_obs, fvp_mean, old_log_std, v, self.cg_damping)
            return product if mask is None else product * mask

        direction = conjugate_gradient(fvp, grad, iterations=self.cg_iterations)
        g_dot_x = float(torch.dot(grad, direction))
        alpha = float(np.sqrt(abs(self.step_size / (g_dot_x + 1e-20))))
        theta_old = policy.flat_parameters()
        backtracks = 0
        while True:
            policy.set_flat_parameters(theta_old + alpha * direction)
            policy.clamp_log_std_()
            with torch.no_grad():
                kl = float(policy.mean_kl(obs, old_mean, old_log_std))
            if self.max_kl_factor is None or kl <= self.max_kl_factor * self.step_size or backtracks >= 10:
                break
            alpha *= 0.5
            backtracks += 1
        with torch.no_grad():
            new_logp = policy.log_prob(obs, actions)
            surrogate_after = float((torch.exp(new_logp - old_logp) * adv_t).mean())
        stats = {
            "surrogate_before": float(surrogate.detach()),
            "surrogate_after": surrogate_after,
            "kl": kl,
            "step_alpha": alpha,
            "step_backtracks": backtracks,
            "grad_norm": float(grad.norm()),
            "mean_std": float(torch.exp(policy.log_std.detach()).mean()),
        }
        stats.update(self.baseline.fit(batch.obs, batch.timesteps, batch.returns))
        stats["samples"] = int(len(batch.obs))
        return stats
