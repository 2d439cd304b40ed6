"""Picklable env factories for the sampler: gymnasium envs and robosuite envs.

A factory is what a worker process receives; it must pickle under ``spawn``, so
factories are small dataclasses naming the env, not closures. The DexYCB hand
task's factory, which also offers
:class:`~herd_robosuite.learning.protocols.ResettableEnv` for the curriculum, is
:class:`~herd_robosuite.learning.hand_task.HandTaskFactory`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class GymEnvFactory:
    """``gymnasium.make(env_id, **kwargs)``; e.g. ``GymEnvFactory("InvertedPendulum-v5")``."""

    env_id: str
    kwargs: dict = field(default_factory=dict)

    def __call__(self):
        import gymnasium

        return gymnasium.make(self.env_id, **self.kwargs)


@dataclass(frozen=True)
class RobosuiteEnvFactory:
    """``robosuite.make(env_name, robots=robots, **kwargs)`` behind :class:`~herd_robosuite.learning.gym_adapter.RobosuiteGymEnv`.

    Defaults suit rollouts: no rendering, no cameras, soft resets (a hard reset
    recompiles the model, ~0.3 s).
    """

    env_name: str = "Lift"
    robots: Any = "Panda"
    horizon: int = 200
    keys: tuple[str, ...] | None = None
    kwargs: dict = field(default_factory=dict)

    def __call__(self):
        from herd_robosuite.learning.gym_adapter import make_gym_env

        options = dict(has_offscreen_renderer=False, hard_reset=False, horizon=self.horizon, ignore_done=False)
        options.update(self.kwargs)
        keys = list(self.keys) if self.keys is not None else None
        return make_gym_env(self.env_name, robots=self.robots, gym_kwargs=dict(keys=keys, obs_dtype=np.float64),
                            **options)
