"""Trained reach policies on disk: safetensors weights plus JSON metadata, no pickle.

A policy file holds the SB3 policy's ``state_dict`` (actor and critic, so a
policy can be trained further: experience copy), the observation normaliser's
running mean and variance, and as metadata the algorithm, the environment
settings it was trained with and how it was trained. Loading rebuilds the SB3
policy network from those settings and fills in the tensors, so a file handed
over by someone else is only ever parsed as numbers and JSON. Files are written
to a temporary name and renamed, so a crash never leaves half a checkpoint.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import torch
from safetensors import safe_open
from safetensors.torch import save_file

from herd_robosuite.reach.algorithms import ALGORITHMS, NET_ARCH, check_algo
from herd_robosuite.tasks.reach.env import ObservationConfig, ReachEnv
from herd_robosuite.tasks.reach.reward import RewardConfig

FORMAT = "herd-reach-policy/1"
OBS_CLIP = 10.0


def save_policy(path: str | Path, policy: torch.nn.Module, meta: dict, obs_mean=None, obs_var=None) -> Path:
    """Write ``policy``'s weights and ``meta`` (must hold ``algo`` and ``env``) atomically."""
    path = Path(path)
    for key in ("algo", "env"):
        if key not in meta:
            raise ValueError(f"policy metadata needs {key!r}")
    tensors = {f"policy.{k}": v.detach().cpu().contiguous() for k, v in policy.state_dict().items()}
    if obs_mean is not None:
        tensors["obs_rms.mean"] = torch.as_tensor(np.asarray(obs_mean), dtype=torch.float64)
        tensors["obs_rms.var"] = torch.as_tensor(np.asarray(obs_var), dtype=torch.float64)
    return _write_policy_file(path, tensors, meta)


def _write_policy_file(path: Path, tensors: dict, meta: dict) -> Path:
    """Write a policy file atomically: a reader sees the old file or the new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    save_file(tensors, str(tmp), metadata={"format": FORMAT, "meta": json.dumps(meta)})
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)
    return path


def copy_policy_file(source: str | Path, target: str | Path, extra_meta: dict) -> Path:
    """Copy a policy file with ``extra_meta`` merged into its metadata (atomically)."""
    meta, tensors = read_policy_file(source)
    return _write_policy_file(Path(target), tensors, dict(meta, **extra_meta))


def read_policy_file(path: str | Path) -> tuple[dict, dict]:
    """(metadata, tensors) of a policy file, with a clear error for anything else."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"policy file not found: {path}")
    try:
        with safe_open(str(path), framework="pt") as handle:
            header = handle.metadata() or {}
            tensors = {key: handle.get_tensor(key) for key in handle.keys()}
    except Exception as err:  # safetensors raises its own error types for bad headers
        raise ValueError(f"{path} is not a safetensors policy file ({err})") from None
    if header.get("format") != FORMAT:
        raise ValueError(f"{path} is not a herd reach policy (format {header.get('format')!r}, expected {FORMAT!r})")
    return json.loads(header["meta"]), tensors


def env_from_meta(env_meta: dict, **overrides) -> ReachEnv:
    """The environment a policy was trained in (``overrides`` replace settings)."""
    kwargs = dict(env_meta)
    kwargs["reward"] = RewardConfig(**kwargs.get("reward", {}))
    kwargs["observation"] = ObservationConfig(**kwargs.get("observation", {}))
    kwargs.update(overrides)
    return ReachEnv(**kwargs)


def build_sb3_policy(algo: str, observation_space, action_space) -> torch.nn.Module:
    """An untrained SB3 policy network of the architecture the trainer uses."""
    algo = check_algo(algo)
    policy_class = ALGORITHMS[algo].policy_aliases["MlpPolicy"]
    extra = {"n_critics": 1} if algo == "ddpg" else {}  # SB3's DDPG is TD3's policy with one critic
    return policy_class(observation_space, action_space, lambda _: 0.0, net_arch=list(NET_ARCH), **extra)


def _block(layout: list[tuple[str, int]], name: str) -> slice | None:
    """Where the observation block ``name`` lies in an observation of ``layout`` (None: not observed)."""
    start = 0
    for block, size in layout:
        if block == name:
            return slice(start, start + size)
        start += size
    return None


class ReachPolicy:
    """A trained policy ready to act: normalises observations, returns the mean action."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.meta, tensors = read_policy_file(self.path)
        self.algo = check_algo(self.meta["algo"])
        probe = env_from_meta(self.meta["env"])
        self.observation_space, self.action_space = probe.observation_space, probe.action_space
        # A residual env observes the reference's action (ReachEnv refuses one that does not).
        self._reference_slice = _block(probe.layout, "reference_action") if self.residual else None
        probe.close()
        self.policy = build_sb3_policy(self.algo, self.observation_space, self.action_space)
        state = {k[len("policy."):]: v for k, v in tensors.items() if k.startswith("policy.")}
        try:
            self.policy.load_state_dict(state)
        except RuntimeError as err:
            raise ValueError(f"{self.path}: weights do not fit a {self.algo} policy for this environment ({err})") from None
        self.policy.set_training_mode(False)
        self.obs_mean = tensors["obs_rms.mean"].numpy() if "obs_rms.mean" in tensors else None
        self.obs_var = tensors["obs_rms.var"].numpy() if "obs_rms.var" in tensors else None

    @property
    def robot(self) -> str:
        return self.meta["env"]["robot"]

    def state_dict(self) -> dict:
        return self.policy.state_dict()

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_mean is None:
            return obs
        return np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + 1e-8), -OBS_CLIP, OBS_CLIP).astype(np.float32)

    @property
    def residual(self) -> bool:
        """Trained as a residual on the physical reference (``action_mode="residual"``)."""
        return self.meta["env"].get("action_mode") == "residual"

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The mean action; a residual policy's is added to the reference's it observes (a velocity action)."""
        obs = np.asarray(obs, dtype=np.float32)
        action, _ = self.policy.predict(self.normalize(obs), deterministic=True)
        if self.residual:
            action = np.clip(obs[self._reference_slice] + action, -1.0, 1.0)
        return action

    def make_env(self, **overrides) -> ReachEnv:
        """The env the policy runs in; a residual policy's takes its (summed) velocity actions."""
        if self.residual:
            overrides = {"action_mode": "velocity", **overrides}
        return env_from_meta(self.meta["env"], **overrides)
