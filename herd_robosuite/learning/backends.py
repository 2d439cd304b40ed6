"""What a sampler backend is: the pool of workers that runs a call's episodes, and how it fails.

The :class:`~herd_robosuite.learning.sampler.Sampler` decides *which* episodes a call
runs (an :class:`EpisodePlan`); a backend decides *where* they run. The process
backend lives in :mod:`~herd_robosuite.learning.sampler`, the Ray backend in
:mod:`~herd_robosuite.learning.ray_backend`; both speak these protocols and raise
these errors, so neither needs the other.
"""
from __future__ import annotations

from typing import Any, Protocol

from herd_robosuite.learning.rollout import Episode, EpisodeRequest


class WorkerError(RuntimeError):
    """The env raised inside a worker, or a worker could not start."""


class WorkerDiedWarning(RuntimeWarning):
    """A worker died; it was replaced and its episode re-run."""


class EpisodePlan(Protocol):
    """The episodes of one sampling call, handed out one request at a time.

    Requests carry their own seeds, so the episodes do not depend on which worker
    runs them or in what order they finish.
    """

    def next_request(self) -> EpisodeRequest | None:
        """The next episode to run, or None when enough have been handed out."""

    def done(self, episode: Episode) -> None:
        """Record a finished episode (in any order)."""

    def finished_dispatching(self) -> bool:
        """True once no further request will be handed out."""


class WorkerPool(Protocol):
    """Workers that each hold one env and run a plan's episodes with the given actor."""

    #: what the workers' env is (spaces, layouts), from the first worker
    description: Any

    def sample(self, plan: EpisodePlan, params: dict | None, max_deaths_per_episode: int) -> None:
        """Run ``plan`` to the end with actor ``params``; replace a worker that dies (warning
        with :class:`WorkerDiedWarning`) and re-run its episode, up to ``max_deaths_per_episode``
        deaths per episode; raise :class:`WorkerError` when the env raises."""

    def shutdown(self) -> None:
        """Stop every worker (safe to call twice)."""
