"""Value baseline: an MLP regression of lambda-returns, fitted after the policy step.

Features follow mjrl's ``MLPBaseline``: the observation, normalised by a running
mean/std held here and clipped, plus powers of the time step (t / time_scale)^k,
which let the value follow the non-stationary state distribution within an
episode. Targets are standardised with output-preserving rescaling (as in
Pop-Art): when the target statistics change, the last layer is adjusted so the
predictions stay the same before the new fit starts.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn

from herd_robosuite.learning.policies import mlp_layers, update_moments


class ValueBaseline(nn.Module):
    """V(s, t) as an MLP.

    :param obs_dim: observation length.
    :param hidden_sizes: hidden widths, (32, 32) by default (HERD Table 3).
    :param time_features: number of powers of t / time_scale appended (0 to disable).
    :param time_scale: divides the time step; the episode horizon is a good choice.
    :param learning_rate: Adam step size of the regression.
    :param epochs: passes over the batch per fit.
    :param batch_size: minibatch size of the regression.
    :param obs_clip: normalised observations are clipped to +-obs_clip.
    :param seed: seed of the initialisation and of the minibatch shuffling.
    """

    def __init__(
        self,
        obs_dim: int,
        hidden_sizes: Sequence[int] = (32, 32),
        time_features: int = 3,
        time_scale: float = 1000.0,
        learning_rate: float = 1e-3,
        epochs: int = 5,
        batch_size: int = 64,
        obs_clip: float = 10.0,
        seed: int | None = None,
    ):
        super().__init__()
        if time_features < 0:
            raise ValueError(f"time_features must be >= 0, got {time_features}")
        if time_scale <= 0:
            raise ValueError(f"time_scale must be positive, got {time_scale}")
        self.obs_dim = int(obs_dim)
        self.hidden_sizes = tuple(int(h) for h in hidden_sizes)
        self.time_features, self.time_scale = int(time_features), float(time_scale)
        self.epochs, self.batch_size, self.obs_clip = int(epochs), int(batch_size), float(obs_clip)
        self.net = nn.Sequential(*mlp_layers((self.obs_dim + self.time_features, *self.hidden_sizes, 1), nn.Tanh, seed))
        self.register_buffer("obs_mean", torch.zeros(self.obs_dim, dtype=torch.float64))
        self.register_buffer("obs_var", torch.ones(self.obs_dim, dtype=torch.float64))
        self.register_buffer("obs_count", torch.tensor(1e-4, dtype=torch.float64))
        self.register_buffer("target_mean", torch.tensor(0.0, dtype=torch.float64))
        self.register_buffer("target_std", torch.tensor(1.0, dtype=torch.float64))
        self.optimizer = torch.optim.Adam(self.net.parameters(), lr=learning_rate)
        self._shuffle = np.random.default_rng(seed)

    def features(self, obs: np.ndarray, timesteps: np.ndarray) -> torch.Tensor:
        obs = torch.from_numpy(np.array(obs, dtype=np.float64).reshape(-1, self.obs_dim))  # a copy: Ray's arrays are read-only
        norm = torch.clamp((obs - self.obs_mean) / torch.sqrt(self.obs_var + 1e-8), -self.obs_clip, self.obs_clip)
        t = torch.as_tensor(np.asarray(timesteps, dtype=np.float64).reshape(-1, 1)) / self.time_scale
        powers = [t**k for k in range(1, self.time_features + 1)]
        return torch.cat([norm, *powers], dim=1)

    @torch.no_grad()
    def predict(self, obs: np.ndarray, timesteps: np.ndarray) -> np.ndarray:
        """V of each (observation, time step) pair."""
        out = self.net(self.features(obs, timesteps)).squeeze(-1)
        return (out * self.target_std + self.target_mean).numpy()

    @torch.no_grad()
    def _rescale_targets(self, targets: np.ndarray) -> None:
        new_mean = float(targets.mean())
        new_std = float(max(targets.std(), 1e-6))
        old_mean, old_std = float(self.target_mean), float(self.target_std)
        last = [m for m in self.net if isinstance(m, nn.Linear)][-1]
        last.weight.mul_(old_std / new_std)
        last.bias.mul_(old_std).add_(old_mean - new_mean).div_(new_std)
        self.target_mean.fill_(new_mean)
        self.target_std.fill_(new_std)

    def fit(self, obs: np.ndarray, timesteps: np.ndarray, returns: np.ndarray) -> dict:
        """Regress ``returns`` on the features; returns the error before and after,
        as the fraction of the returns' variance left unexplained."""
        returns = np.asarray(returns, dtype=np.float64).reshape(-1)
        obs = np.asarray(obs, dtype=np.float64).reshape(-1, self.obs_dim)
        if len(returns) != len(obs):
            raise ValueError(f"{len(obs)} observations but {len(returns)} returns")
        with torch.no_grad():  # new normalisation, first layer re-expressed so predictions stay put
            first = [m for m in self.net if isinstance(m, nn.Linear)][0]
            old_mean, old_std = self.obs_mean.clone(), torch.sqrt(self.obs_var + 1e-8)
            first_batch = float(self.obs_count) < 1.0  # the prior is replaced outright (see the policy)
            update_moments(self.obs_mean, self.obs_var, self.obs_count, obs)
            if not first_batch:
                new_std = torch.sqrt(self.obs_var + 1e-8)
                w_obs = first.weight[:, : self.obs_dim]
                first.bias.add_(w_obs @ ((self.obs_mean - old_mean) / old_std))
                w_obs.mul_((new_std / old_std)[None, :])
        variance = float(returns.var()) + 1e-8
        before = float(np.mean((self.predict(obs, timesteps) - returns) ** 2)) / variance
        self._rescale_targets(returns)
        x = self.features(obs, timesteps)
        y = (torch.as_tensor(returns) - self.target_mean) / self.target_std
        n = len(y)
        for _ in range(self.epochs):
            order = torch.as_tensor(self._shuffle.permutation(n))
            for start in range(0, n, self.batch_size):
                idx = order[start : start + self.batch_size]
                loss = ((self.net(x[idx]).squeeze(-1) - y[idx]) ** 2).mean()
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
        after = float(np.mean((self.predict(obs, timesteps) - returns) ** 2)) / variance
        return {"value_error_before": before, "value_error_after": after}

    # The Adam moments belong to the checkpoint so a resumed run continues exactly.
    def optimizer_tensors(self) -> tuple[dict[str, torch.Tensor], dict]:
        state = self.optimizer.state_dict()
        tensors, steps = {}, {}
        for key, slot in state["state"].items():
            for name, value in slot.items():
                if name == "step":
                    steps[str(key)] = float(value)
                else:
                    tensors[f"{key}.{name}"] = value
        return tensors, {"steps": steps, "shuffle_state": self._shuffle.bit_generator.state}

    def load_optimizer_tensors(self, tensors: dict[str, torch.Tensor], meta: dict) -> None:
        state = self.optimizer.state_dict()
        restored = {}
        for key, step in meta["steps"].items():
            restored[int(key)] = {
                "step": torch.tensor(step),
                "exp_avg": tensors[f"{key}.exp_avg"].clone(),
                "exp_avg_sq": tensors[f"{key}.exp_avg_sq"].clone(),
            }
        state["state"] = restored
        self.optimizer.load_state_dict(state)
        shuffle_state = meta["shuffle_state"]
        self._shuffle.bit_generator.state = shuffle_state
