"""Gaussian MLP policy with a state-independent log standard deviation.

As mjrl's ``MLP`` policy, which HERD trained with NPG: the mean is an MLP of the
(normalised) observation, tanh hidden layers, (32, 32) by default (HERD Table 3),
the last layer scaled down at initialisation so that the first actions are
nearly zero-mean; the log-std is one free parameter per action dimension,
clamped at ``min_log_std`` (-3) after every update so exploration never
collapses.
"""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np
import torch
from torch import nn

from herd_robosuite.learning.normalizer import RunningMeanStd
from herd_robosuite.learning.serialization import read_tensors, write_tensors

FORMAT_VERSION = 1
_ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU}


def mlp_layers(sizes: Sequence[int], activation: type[nn.Module], seed: int | None) -> list[nn.Module]:
    """Linear layers (float64) with ``activation`` between them, uniform(+-1/sqrt(fan_in)) init from ``seed``."""
    generator = torch.Generator().manual_seed(seed) if seed is not None else None
    layers: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
        linear = nn.Linear(n_in, n_out, dtype=torch.float64)
        bound = 1.0 / np.sqrt(n_in)
        with torch.no_grad():
            linear.weight.uniform_(-bound, bound, generator=generator)
            linear.bias.uniform_(-bound, bound, generator=generator)
        layers.append(linear)
        if i < len(sizes) - 2:
            layers.append(activation())
    return layers


def _layout(layout: Sequence[tuple[str, int]] | None, size: int, default_name: str) -> list[list]:
    if layout is None:
        return [[default_name, int(size)]]
    pairs = [[str(name), int(n)] for name, n in layout]
    if sum(n for _, n in pairs) != size:
        raise ValueError(f"{default_name} layout {pairs} adds up to {sum(n for _, n in pairs)}, expected {size}")
    return pairs


class GaussianMLPPolicy(nn.Module):
    """pi(a | s) = N(mu_theta(norm(s)), diag(exp(log_std))^2).

    :param obs_dim: length of the flat observation.
    :param act_dim: length of the flat action.
    :param hidden_sizes: widths of the hidden layers.
    :param activation: ``"tanh"`` (mjrl's choice) or ``"relu"``.
    :param init_log_std: initial log standard deviation: one value for every action
        dimension, or one per dimension.
    :param min_log_std: lower clamp of the log-std, applied after every update.
    :param normalize_obs: normalise observations by a running mean/std stored in
        the policy (updated by the trainer with :meth:`update_normalizer`).
    :param obs_clip: normalised observations are clipped to +-obs_clip.
    :param observation_layout: ``(name, size)`` pairs naming the parts of the observation.
    :param action_layout: ``(name, size)`` pairs naming the parts of the action.
    :param seed: seed of the weight initialisation (None: torch's global generator).
    """

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden_sizes: Sequence[int] = (32, 32),
        activation: str = "tanh",
        init_log_std: float | Sequence[float] = 0.0,
        min_log_std: float = -3.0,
        normalize_obs: bool = True,
        obs_clip: float = 10.0,
        observation_layout: Sequence[tuple[str, int]] | None = None,
        action_layout: Sequence[tuple[str, int]] | None = None,
        seed: int | None = None,
    ):
        super().__init__()
        if obs_dim < 1 or act_dim < 1:
            raise ValueError(f"obs_dim and act_dim must be positive, got {obs_dim} and {act_dim}")
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; expected one of {sorted(_ACTIVATIONS)}")
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        self.activation = activation
        self.min_log_std = float(min_log_std)
        self.normalize_obs = bool(normalize_obs)
        self.obs_clip = float(obs_clip)
        self.observation_layout = _layout(observation_layout, self.obs_dim, "observation")
        self.action_layout = _layout(action_layout, self.act_dim, "action")

        layers = mlp_layers((self.obs_dim, *self.hidden_sizes, self.act_dim), _ACTIVATIONS[activation], seed)
        with torch.no_grad():  # near-zero initial mean action, as mjrl
            layers[-1].weight.mul_(0.01)
            layers[-1].bias.mul_(0.0)
        self.mean_net = nn.Sequential(*layers)
        init = np.asarray(init_log_std, dtype=np.float64)
        if init.shape not in ((), (self.act_dim,)) or not np.all(np.isfinite(init)):
            raise ValueError(f"init_log_std must be a finite number or {self.act_dim} finite numbers, got {init_log_std!r}")
        self.log_std = nn.Parameter(torch.tensor(np.broadcast_to(init, (self.act_dim,)), dtype=torch.float64))
        self.register_buffer("obs_mean", torch.zeros(self.obs_dim, dtype=torch.float64))
        self.register_buffer("obs_var", torch.ones(self.obs_dim, dtype=torch.float64))
        self.register_buffer("obs_count", torch.tensor(1e-4, dtype=torch.float64))
        self.clamp_log_std_()

    # ------------------------------------------------------------------ forward
    def normalize(self, obs: torch.Tensor) -> torch.Tensor:
        obs = torch.as_tensor(obs, dtype=torch.float64)
        if not self.normalize_obs:
            return obs
        return torch.clamp((obs - self.obs_mean) / torch.sqrt(self.obs_var + 1e-8), -self.obs_clip, self.obs_clip)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Mean action of each observation."""
        return self.mean_net(self.normalize(obs))

    def log_prob(self, obs: torch.Tensor, actions: torch.Tensor, mean: torch.Tensor | None = None) -> torch.Tensor:
        mean = self.forward(obs) if mean is None else mean
        actions = torch.as_tensor(actions, dtype=torch.float64)
        z = (actions - mean) * torch.exp(-self.log_std)
        return -0.5 * (z**2).sum(-1) - self.log_std.sum() - 0.5 * self.act_dim * np.log(2 * np.pi)

    def mean_kl(self, obs: torch.Tensor, old_mean: torch.Tensor, old_log_std: torch.Tensor) -> torch.Tensor:
        """Mean over ``obs`` of KL(pi_old(.|s) || pi_theta(.|s)); its Hessian at
        theta = theta_old is the Fisher information matrix."""
        mean = self.forward(obs)
        log_std = self.log_std
        var, old_var = torch.exp(2 * log_std), torch.exp(2 * old_log_std)
        kl = log_std - old_log_std + (old_var + (old_mean - mean) ** 2) / (2 * var) - 0.5
        return kl.sum(-1).mean()

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = False, rng: np.random.Generator | None = None) -> np.ndarray:
        """One action for one observation (in-process use, e.g. evaluation)."""
        mean = self.forward(torch.as_tensor(obs, dtype=torch.float64)).numpy()
        if deterministic:
            return mean
        rng = np.random.default_rng() if rng is None else rng
        return mean + np.exp(self.log_std.numpy()) * rng.standard_normal(mean.shape)

    # ------------------------------------------------------------ maintenance
    @torch.no_grad()
    def clamp_log_std_(self) -> None:
        self.log_std.clamp_(min=self.min_log_std)

    @torch.no_grad()
    def update_normalizer(self, obs: np.ndarray, preserve_output: bool = True) -> None:
        """Merge a batch of raw observations into the running mean/std.

        With ``preserve_output`` (from the second batch on) the first layer is re-expressed in the new
        normalisation (W' = W diag(s'/s), b' = b + W (m' - m) / s), so the policy
        computes the same function wherever the clipping does not bind: the
        normalisation then only improves the conditioning of the gradient and
        never moves the policy behind the trust region's back.
        """
        first = [m for m in self.mean_net if isinstance(m, nn.Linear)][0]
        old_mean, old_std = self.obs_mean.clone(), torch.sqrt(self.obs_var + 1e-8)
        # The first batch replaces the (0, 1) prior outright: the freshly initialised
        # network's function is arbitrary, and preserving it would scale its random
        # input weights by each observation's spread (saturating tanh units).
        first_batch = float(self.obs_count) < 1.0
        update_moments(self.obs_mean, self.obs_var, self.obs_count, obs)
        if preserve_output and self.normalize_obs and not first_batch:
            new_std = torch.sqrt(self.obs_var + 1e-8)
            first.bias.add_(first.weight @ ((self.obs_mean - old_mean) / old_std))
            first.weight.mul_((new_std / old_std)[None, :])

    @torch.no_grad()
    def adopt_new_inputs(self, obs: np.ndarray, still: float = 1e-6, ratio: float = 100.0) -> list[int]:
        """Observations the policy has only ever seen constant, now varying: normalise them afresh.

        On the hand, the arm's and the synchronised joints' readings never change, so their
        running variance is ~0; once the robot evolves and they move, the old statistics
        would blow them up to the clipping bound (and :meth:`update_normalizer` would scale
        their weights by the ratio of spreads, a factor of ~1000). Such an input carried no
        information the policy could learn from: its statistics are replaced by this
        batch's and its first-layer weights start at zero, so the policy's output is
        unchanged. "Constant": a running variance of at most ``still`` (a standard
        deviation of 1 mm or 1 mrad); "varying": this batch's variance is ``ratio`` times that.
        Returns the adopted indices.
        """
        if not self.normalize_obs:
            return []
        obs = np.asarray(obs, dtype=np.float64).reshape(-1, self.obs_dim)
        variance = obs.var(axis=0)
        old = self.obs_var.numpy()
        new = np.flatnonzero((old <= still) & (variance > ratio * np.maximum(old, 1e-12)))
        if new.size:
            first = [m for m in self.mean_net if isinstance(m, nn.Linear)][0]
            index = torch.as_tensor(new)
            self.obs_mean[index] = torch.as_tensor(obs.mean(axis=0)[new])
            self.obs_var[index] = torch.as_tensor(variance[new])
            first.weight[:, index] = 0.0
        return [int(i) for i in new]

    def flat_parameters(self) -> torch.Tensor:
        return torch.nn.utils.parameters_to_vector(self.parameters()).detach().clone()

    @torch.no_grad()
    def set_flat_parameters(self, flat: torch.Tensor) -> None:
        torch.nn.utils.vector_to_parameters(flat, self.parameters())

    def actor_params(self) -> dict:
        """The policy as plain numpy arrays, for :class:`~herd_robosuite.learning.actor.NumpyGaussianActor`."""
        linears = [m for m in self.mean_net if isinstance(m, nn.Linear)]
        params: dict = {"n_layers": len(linears), "activation": self.activation, "obs_clip": self.obs_clip,
                        "normalize_obs": self.normalize_obs}
        for i, linear in enumerate(linears):
            params[f"w{i}"] = linear.weight.detach().numpy().copy()
            params[f"b{i}"] = linear.bias.detach().numpy().copy()
        params["log_std"] = self.log_std.detach().numpy().copy()
        params["obs_mean"] = self.obs_mean.numpy().copy()
        params["obs_var"] = self.obs_var.numpy().copy()
        return params

    def config(self) -> dict:
        """Everything needed to rebuild the architecture (stored beside the weights)."""
        return {
            "obs_dim": self.obs_dim,
            "act_dim": self.act_dim,
            "hidden_sizes": list(self.hidden_sizes),
            "activation": self.activation,
            "min_log_std": self.min_log_std,
            "normalize_obs": self.normalize_obs,
            "obs_clip": self.obs_clip,
            "observation_layout": self.observation_layout,
            "action_layout": self.action_layout,
        }

    @classmethod
    def from_config(cls, config: dict) -> "GaussianMLPPolicy":
        expected = {"obs_dim", "act_dim", "hidden_sizes", "activation", "min_log_std", "normalize_obs", "obs_clip",
                    "observation_layout", "action_layout"}
        missing = expected - set(config)
        if missing:
            raise ValueError(f"policy description lacks {sorted(missing)}")
        return cls(**{key: config[key] for key in expected})


@torch.no_grad()
def update_moments(mean: torch.Tensor, var: torch.Tensor, count: torch.Tensor, batch: np.ndarray) -> None:
    """Merge ``batch`` (n, d) into running moments held as tensors, in place."""
    rms = RunningMeanStd(tuple(mean.shape))
    rms.mean, rms.var, rms.count = mean.numpy().copy(), var.numpy().copy(), float(count)
    rms.update(np.asarray(batch, dtype=np.float64).reshape(-1, mean.shape[0]))
    mean.copy_(torch.from_numpy(rms.mean))
    var.copy_(torch.from_numpy(rms.var))
    count.fill_(rms.count)


def save_policy(policy: GaussianMLPPolicy, path: str | os.PathLike, extra: dict | None = None) -> None:
    """Save ``policy`` as a safetensors file (tensors only), its architecture,
    observation/action layout and normalisation described in the file's header.
    ``extra`` (JSON-serialisable: command, seed, wall time...) is stored too."""
    meta = {"kind": "policy", "format_version": FORMAT_VERSION, "class": "GaussianMLPPolicy",
            "config": policy.config(), "extra": extra or {}}
    write_tensors(path, policy.state_dict(), meta)


def load_policy(path: str | os.PathLike) -> GaussianMLPPolicy:
    """Load a policy written by :func:`save_policy`. Pickles are refused."""
    tensors, meta = read_tensors(path, kind="policy")
    if meta.get("class") != "GaussianMLPPolicy":
        raise ValueError(f"{path} holds a {meta.get('class')!r}, expected a GaussianMLPPolicy")
    if int(meta.get("format_version", -1)) > FORMAT_VERSION:
        raise ValueError(f"{path} has format version {meta['format_version']}, newer than this code ({FORMAT_VERSION})")
    policy = GaussianMLPPolicy.from_config(meta["config"])
    policy.load_state_dict(tensors, strict=True)
    policy.saved_extra = meta.get("extra", {})
    return policy
