"""The interfaces an environment must offer to be trained by this package.

Everything in :mod:`herd_robosuite.learning` talks to environments through these
protocols only, so a new task (the DexYCB hand task, a robosuite env behind an
adapter, any gymnasium env) plugs in by writing one picklable factory.
"""
from __future__ import annotations

from typing import Any, Callable, Protocol, Sequence, runtime_checkable

import numpy as np


@runtime_checkable
class StepEnv(Protocol):
    """The gymnasium (>= 0.26) single-environment API, which is all the sampler uses.

    ``observation_space`` and ``action_space`` must be ``gymnasium.spaces.Box``.
    ``step`` returns ``(obs, reward, terminated, truncated, info)``; the time limit
    must be reported as ``truncated`` (it is bootstrapped, not treated as a
    terminal state). ``info["success"]``, when present, is recorded per step; the
    episode's success is the flag of its last step, so an env whose success is
    "in the goal for k steps" reports the cumulative flag.

    Optional attributes read when present: ``observation_layout`` and
    ``action_layout``, each a sequence of ``(name, size)`` pairs describing the
    flat vectors; they are stored beside saved policies.
    """

    observation_space: Any
    action_space: Any

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]: ...

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]: ...

    def close(self) -> None: ...


@runtime_checkable
class ResettableEnv(StepEnv, Protocol):
    """An env that can start an episode from a given simulator state.

    The reverse curriculum needs it: episodes start from states of the
    demonstration. The sampler first calls ``reset(seed=...)`` (so the env's own
    random generator and counters are reset) and then ``reset_to_state(state)``,
    whose returned observation is the episode's first. ``state`` is whatever the
    demonstration holds for one time step (e.g. a numpy vector of qpos and qvel);
    it must be picklable because it travels to worker processes.
    """

    def reset_to_state(self, state: Any) -> tuple[np.ndarray, dict]: ...


@runtime_checkable
class MorphableEnv(StepEnv, Protocol):
    """An env whose robot can be moved to another point of its evolution, in place.

    The evolution needs it: one batch holds episodes on many robots near the
    current one. The sampler calls ``set_alpha(alpha)`` (a tuple of D floats)
    before the ``reset`` that starts an episode on that robot; it must be cheap
    (no recompile) and leave the env exactly as one built at ``alpha``.
    """

    def set_alpha(self, alpha: tuple) -> None: ...


#: A picklable zero-argument callable returning a fresh env. Module-level
#: functions, ``functools.partial`` of them, and small dataclasses with
#: ``__call__`` (see :class:`herd_robosuite.learning.envs.GymEnvFactory`) all work;
#: lambdas and closures do not survive the ``spawn`` start method.
EnvFactory = Callable[[], StepEnv]

Layout = Sequence[tuple[str, int]]
