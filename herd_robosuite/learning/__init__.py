"""Learning on the hand: natural policy gradient in torch, parallel rollouts and a
reverse curriculum built from a demonstration.

The pieces are generic: they work on any gymnasium-style environment built by a
picklable *env factory* (see :mod:`herd_robosuite.learning.protocols`); the
hand task is one such factory (:class:`~herd_robosuite.learning.hand_task.HandTaskFactory`).

Names are imported lazily so that rollout workers, which only need the sampler
and the numpy actor, never pay for importing torch.
"""
from __future__ import annotations

import importlib

_EXPORTS = {
    "EnvFactory": "protocols",
    "StepEnv": "protocols",
    "ResettableEnv": "protocols",
    "GaussianMLPPolicy": "policies",
    "load_policy": "policies",
    "save_policy": "policies",
    "NumpyGaussianActor": "actor",
    "RunningMeanStd": "normalizer",
    "ValueBaseline": "baseline",
    "compute_gae": "gae",
    "conjugate_gradient": "cg",
    "NPG": "npg",
    "Episode": "sampler",
    "Sampler": "sampler",
    "ReverseCurriculum": "curriculum",
    "GymEnvFactory": "envs",
    "RobosuiteEnvFactory": "envs",
    "HandTaskFactory": "hand_task",
    "evaluate_policy": "evaluation",
    "TrainConfig": "train",
    "train": "train",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = importlib.import_module(f"{__name__}.{_EXPORTS[name]}")
    return getattr(module, name)
