"""One episode in one environment: the code every sampler backend runs.

Kept apart from the process management so that the serial, process and Ray
backends produce bit-identical episodes: an episode depends only on its seed,
its start state and the policy's arrays, never on which worker ran it or what
that worker ran before.
"""
from __future__ import annotations

import numbers
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from herd_robosuite.learning.actor import NumpyGaussianActor
from herd_robosuite.learning.idle import IdleParts


@dataclass
class Episode:
    """One rollout, as arrays.

    ``obs[t]`` is the observation at which ``actions[t]`` was taken and
    ``rewards[t]`` received; ``final_obs`` follows the last action (its value is
    bootstrapped when the episode was ``truncated``). ``actions`` are the sampled
    actions before clipping to the action bounds (the policy's own samples, as
    the gradient needs). ``successes`` holds ``info["success"]`` per step, or is
    None when the env never reports it. ``extras`` holds every other numeric
    info entry reported at every step.
    """

    index: int
    seed: int
    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    final_obs: np.ndarray
    terminated: bool
    truncated: bool
    successes: np.ndarray | None = None
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    start_index: int | None = None
    start_timestep: int = 0
    alpha: tuple | None = None
    switch_s: float = 0.0  # seconds spent moving the env to ``alpha`` (``set_alpha``) before the episode

    @property
    def length(self) -> int:
        return int(len(self.rewards))

    @property
    def total_reward(self) -> float:
        return float(np.sum(self.rewards))

    @property
    def success(self) -> bool | None:
        """The success flag of the last step (envs report a cumulative flag), None if unreported."""
        if self.successes is None or len(self.successes) == 0:
            return None
        return bool(self.successes[-1])


@dataclass(frozen=True)
class EpisodeRequest:
    """What a worker needs to run one episode."""

    index: int
    seed: int
    horizon: int
    deterministic: bool = False
    random_actions: bool = False
    start_state: Any = None
    start_index: int | None = None
    alpha: tuple | None = None  # the robot to run it on (``env.set_alpha``), None: the env's as it is


@dataclass(frozen=True)
class EnvDescription:
    """Shapes and bounds of an env, reported by each worker once it has built its env."""

    obs_dim: int
    act_dim: int
    action_low: np.ndarray
    action_high: np.ndarray
    observation_layout: list | None
    action_layout: list | None
    max_episode_steps: int | None
    idle_parts: IdleParts | None = None  # what the env's robot cannot move or observe change (``env.idle_parts()``)


def _is_numeric(value: Any) -> bool:
    if isinstance(value, (numbers.Number, np.bool_)):
        return True
    return isinstance(value, np.ndarray) and value.dtype.kind in "biuf"


def _collect_extras(infos: list[dict]) -> dict[str, np.ndarray]:
    if not infos:
        return {}
    keys = set(infos[0])
    for info in infos[1:]:
        keys &= set(info)
    extras = {}
    for key in sorted(keys - {"success"}):
        values = [info[key] for info in infos]
        if all(_is_numeric(v) for v in values):
            try:
                extras[key] = np.asarray(values, dtype=np.float64)
            except ValueError:  # arrays of varying shape: not a per-step series
                continue
    return extras


class EpisodeRunner:
    """Owns one env (built from the factory) and the current actor; runs episodes."""

    def __init__(self, env_factory):
        self.env = env_factory()
        for name in ("reset", "step", "observation_space", "action_space"):
            if not hasattr(self.env, name):
                raise TypeError(f"the env factory returned {type(self.env).__name__}, which lacks {name!r} "
                                "(expected a gymnasium-style env, see herd_robosuite.learning.protocols.StepEnv)")
        self.actor: NumpyGaussianActor | None = None
        space = self.env.action_space
        self.low = np.asarray(space.low, dtype=np.float64).reshape(-1)
        self.high = np.asarray(space.high, dtype=np.float64).reshape(-1)

    def describe(self) -> EnvDescription:
        obs_shape = self.env.observation_space.shape
        if obs_shape is None or len(obs_shape) != 1:
            raise TypeError(f"observations must be flat vectors, the env's observation space has shape {obs_shape}")
        spec = getattr(self.env, "spec", None)
        return EnvDescription(
            obs_dim=int(obs_shape[0]),
            act_dim=int(self.low.shape[0]),
            action_low=self.low.copy(),
            action_high=self.high.copy(),
            observation_layout=_maybe_layout(getattr(self.env, "observation_layout", None)),
            action_layout=_maybe_layout(getattr(self.env, "action_layout", None)),
            max_episode_steps=getattr(spec, "max_episode_steps", None) if spec is not None else None,
            idle_parts=self.env.idle_parts() if callable(getattr(self.env, "idle_parts", None)) else None,
        )

    def set_actor(self, params: dict | None) -> None:
        self.actor = None if params is None else NumpyGaussianActor.from_params(params)

    def run(self, request: EpisodeRequest) -> Episode:
        env_seq, action_seq = np.random.SeedSequence(request.seed).spawn(2)
        rng = np.random.default_rng(action_seq)
        switch_start = time.perf_counter()
        if request.alpha is not None:
            if not callable(getattr(self.env, "set_alpha", None)):
                raise TypeError(f"{type(self.env).__name__} has no set_alpha(alpha); episodes on other robots need it "
                                "(see herd_robosuite.learning.protocols.MorphableEnv)")
            self.env.set_alpha(request.alpha)  # in place, before the reset that starts the episode on it
        switch_s = time.perf_counter() - switch_start
        obs, info = self.env.reset(seed=int(env_seq.generate_state(1)[0]))
        if request.start_state is not None:
            # gymnasium's wrappers (TimeLimit, ...) do not forward unknown methods: look inside them
            target = self.env if hasattr(self.env, "reset_to_state") else getattr(self.env, "unwrapped", None)
            if not hasattr(target, "reset_to_state"):
                raise TypeError(f"{type(self.env).__name__} has no reset_to_state(state); a curriculum needs it "
                                "(see herd_robosuite.learning.protocols.ResettableEnv)")
            obs, info = target.reset_to_state(request.start_state)
        if request.random_actions:
            if not (np.all(np.isfinite(self.low)) and np.all(np.isfinite(self.high))):
                raise ValueError("random actions need finite action bounds")
        elif self.actor is None:
            raise RuntimeError("no policy was sent to this worker before an episode was requested")

        observations, actions, rewards, infos = [], [], [], []
        terminated = truncated = False
        for _ in range(request.horizon):
            observations.append(np.asarray(obs, dtype=np.float64).reshape(-1))
            if request.random_actions:
                action = rng.uniform(self.low, self.high)
            else:
                action = self.actor.act(observations[-1], rng, deterministic=request.deterministic)
            obs, reward, terminated, truncated, info = self.env.step(np.clip(action, self.low, self.high))
            actions.append(action)
            rewards.append(float(reward))
            infos.append(info)
            if terminated or truncated:
                break
        truncated = bool(truncated or not terminated)  # the sampler's horizon is a time limit too
        reported = any("success" in i for i in infos)
        successes = np.array([bool(i.get("success", False)) for i in infos]) if reported else None
        return Episode(
            index=request.index,
            seed=request.seed,
            obs=np.asarray(observations),
            actions=np.asarray(actions, dtype=np.float64),
            rewards=np.asarray(rewards, dtype=np.float64),
            final_obs=np.asarray(obs, dtype=np.float64).reshape(-1),
            terminated=bool(terminated),
            truncated=truncated,
            successes=successes,
            extras=_collect_extras(infos),
            start_index=request.start_index,
            alpha=request.alpha,
            switch_s=switch_s,
        )

    def close(self) -> None:
        close = getattr(self.env, "close", None)
        if close is not None:
            close()


def _maybe_layout(layout) -> list | None:
    if layout is None:
        return None
    return [[str(name), int(size)] for name, size in layout]
