"""The sampler's Ray backend: the same episodes, on Ray actors (one env each).

For users with a cluster. Ray is an optional dependency
(``pip install 'herd-robosuite[ray]'``), imported only when this backend is
chosen. Episodes are identical to the process backend's: the same
:class:`~herd_robosuite.learning.rollout.EpisodeRunner` runs them from the same
seeds. A dead actor is reported, replaced, and its episode re-run.
"""
from __future__ import annotations

import collections
import warnings

from herd_robosuite.learning.backends import WorkerDiedWarning, WorkerError
from herd_robosuite.learning.rollout import EpisodeRunner


def _import_ray():
    try:
        import ray
    except ImportError as err:
        raise ImportError(
            "backend='ray' needs the optional dependency ray: pip install 'herd-robosuite[ray]' "
            "(or use backend='process')"
        ) from err
    return ray


class _RayRunner:
    """Ray actor body: an EpisodeRunner behind remote methods."""

    def __init__(self, env_factory):
        import os
        import sys

        os.environ.setdefault("OMP_NUM_THREADS", "1")
        if "torch" in sys.modules:
            sys.modules["torch"].set_num_threads(1)
        self.runner = EpisodeRunner(env_factory)

    def describe(self):
        return self.runner.describe()

    def set_actor(self, params):
        self.runner.set_actor(params)

    def run(self, request):
        return self.runner.run(request)

    def pid(self):
        import os

        return os.getpid()


class RayPool:
    """``n_workers`` Ray actors (a :class:`~herd_robosuite.learning.backends.WorkerPool`); starts a local
    Ray instance if none is running."""

    def __init__(self, env_factory, n_workers: int):
        self.ray = _import_ray()
        if not self.ray.is_initialized():
            # Like multiprocessing's spawn, give the actors this process's import path, so
            # factories from the user's own modules unpickle there too.
            import os
            import sys

            path = os.pathsep.join(p for p in sys.path if p and os.path.isdir(p))
            self.ray.init(num_cpus=n_workers, include_dashboard=False, log_to_driver=False,
                          runtime_env={"env_vars": {"PYTHONPATH": path}})
            self._owns_ray = True
        else:
            self._owns_ray = False
        self.env_factory = env_factory
        self._actor_class = self.ray.remote(num_cpus=1, max_restarts=0)(_RayRunner)
        self.actors = [self._actor_class.remote(env_factory) for _ in range(n_workers)]
        self.description = self.ray.get([a.describe.remote() for a in self.actors])[0]

    def sample(self, plan, params, max_deaths_per_episode: int) -> None:
        ray = self.ray
        ray.get([a.set_actor.remote(params) for a in self.actors])
        in_flight: dict = {}  # object ref -> (actor, request)
        retry: collections.deque = collections.deque()
        deaths: collections.Counter = collections.Counter()

        def dispatch(actor) -> None:
            request = retry.popleft() if retry else plan.next_request()
            if request is not None:
                in_flight[actor.run.remote(request)] = (actor, request)

        for actor in list(self.actors):
            dispatch(actor)
        while in_flight:
            done, _ = ray.wait(list(in_flight), num_returns=1)
            ref = done[0]
            actor, request = in_flight.pop(ref)
            try:
                episode = ray.get(ref)
            except ray.exceptions.RayActorError as err:
                deaths[request.index] += 1
                if deaths[request.index] >= max_deaths_per_episode:
                    raise WorkerError(f"episode {request.index} killed {deaths[request.index]} Ray actors; giving up")
                warnings.warn(f"Ray sampler actor died during episode {request.index} ({err.__class__.__name__}); "
                              "the episode is discarded and re-run on a replacement actor", WorkerDiedWarning)
                self.actors.remove(actor)
                actor = self._actor_class.remote(self.env_factory)
                ray.get(actor.set_actor.remote(params))
                self.actors.append(actor)
                retry.append(request)
            except ray.exceptions.RayTaskError as err:
                raise WorkerError(f"the env raised in a Ray sampler actor during episode {request.index}:\n{err}") from None
            else:
                plan.done(episode)
            dispatch(actor)

    def shutdown(self) -> None:
        for actor in self.actors:
            self.ray.kill(actor)
        self.actors.clear()
        if self._owns_ray and self.ray.is_initialized():
            self.ray.shutdown()
