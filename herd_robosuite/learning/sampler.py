"""Parallel rollouts: N environments in worker processes, deterministic per seed.

Design, and the defects of the public HERD follow-up it avoids:

- Workers are started once (``spawn`` or ``forkserver``) and reused across
  iterations; each builds its env from a picklable factory. They always shut
  down: :meth:`Sampler.close`, the context manager and a ``weakref.finalize``
  (which also runs at interpreter exit) send a close message, join, and only
  then terminate or kill. No worker is left unjoined.
- The policy travels as numpy arrays each call (never a pickled module, never a
  CUDA tensor) and is evaluated in numpy (:mod:`actor`).
- Episode ``i`` of a call with seed ``s`` is seeded by ``SeedSequence(s)``'s
  ``i``-th child, whichever worker runs it, so the same seed gives the same
  episodes at any number of workers and any scheduling.
- A worker that dies (crash, OOM-kill, ``kill -9``) is reported with a warning
  naming its exit code or signal, replaced by a fresh one, and its unfinished
  episode re-run from the same seed; finished episodes are kept. An exception
  raised by the env inside a worker is not a death: it is raised here as
  :class:`WorkerError` with the worker's traceback (never swallowed).
"""
from __future__ import annotations

import collections
import contextlib
import multiprocessing as mp
import os
import signal
import sys
import time
import traceback
import warnings
import weakref
from multiprocessing.connection import wait
from typing import Any, Callable, Iterator

import numpy as np

from herd_robosuite.learning.backends import WorkerDiedWarning, WorkerError, WorkerPool
from herd_robosuite.learning.rollout import EnvDescription, Episode, EpisodeRequest, EpisodeRunner

__all__ = ["Sampler", "Episode", "default_workers", "episode_seeds"]

BACKENDS = ("process", "serial", "ray")
_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def default_workers() -> int:
    """The machine's cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def episode_seeds(seed: int, count: int) -> list[int]:
    """Seeds of episodes 0..count-1 of a sampling call with ``seed``."""
    children = np.random.SeedSequence(int(seed)).spawn(count)
    return [int(child.generate_state(1, dtype=np.uint64)[0]) for child in children]


def _worker_main(conn, env_factory, worker_id: int) -> None:
    """Body of a worker process: build the env, then serve messages until told to close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle; it closes us
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)
    try:
        runner = EpisodeRunner(env_factory)
        conn.send(("ready", runner.describe()))
    except Exception:  # reported to the parent, which raises it
        conn.send(("failed", traceback.format_exc()))
        return
    try:
        while True:
            try:
                message = conn.recv()
            except EOFError:  # the parent is gone
                break
            kind = message[0]
            if kind == "actor":
                runner.set_actor(message[1])
            elif kind == "run":
                request = message[1]
                try:
                    conn.send(("episode", runner.run(request)))
                except Exception:  # the env failed: the parent raises it with this traceback
                    conn.send(("error", request.index, traceback.format_exc()))
            elif kind == "close":
                break
    finally:
        runner.close()


@contextlib.contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Children inherit os.environ at start: one BLAS/OpenMP thread each (cores are for envs)."""
    saved = {name: os.environ.get(name) for name in _THREAD_VARS}
    for name in _THREAD_VARS:
        os.environ.setdefault(name, "1")
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _describe_exit(exitcode: int | None) -> str:
    if exitcode is None:
        return "an unknown cause"
    if exitcode < 0:
        try:
            return f"signal {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"signal {-exitcode}"
    return f"exit code {exitcode}"


class _Worker:
    def __init__(self, ctx, env_factory, worker_id: int):
        self.id = worker_id
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        self.conn = parent_conn
        with _single_threaded_children():
            self.process = ctx.Process(target=_worker_main, args=(child_conn, env_factory, worker_id),
                                       name=f"herd-sampler-{worker_id}", daemon=True)
            self.process.start()
        child_conn.close()
        self.pid: int = self.process.pid  # kept: the process object is closed once it is joined
        self.request: EpisodeRequest | None = None


def _shutdown(workers: list[_Worker], timeout: float = 5.0) -> None:
    """Close every worker: polite message, join, then terminate, then kill. Idempotent."""
    for worker in workers:
        with contextlib.suppress(OSError, BrokenPipeError, ValueError):
            worker.conn.send(("close",))
    deadline = time.monotonic() + timeout
    for worker in workers:
        worker.process.join(max(0.0, deadline - time.monotonic()))
    for worker in workers:
        if worker.process.is_alive():
            worker.process.terminate()
            worker.process.join(1.0)
        if worker.process.is_alive():
            worker.process.kill()
            worker.process.join()
        with contextlib.suppress(OSError):
            worker.conn.close()
        with contextlib.suppress(ValueError):
            worker.process.close()
    workers.clear()


class Sampler:
    """Collects episodes from ``n_workers`` copies of an env, in parallel.

    :param env_factory: picklable zero-argument callable returning a gymnasium-style
        env (:class:`~herd_robosuite.learning.protocols.StepEnv`).
    :param n_workers: worker count (default: the machine's cores). Ignored by
        ``backend="serial"``.
    :param backend: ``"process"`` (multiprocessing), ``"serial"`` (in this process,
        no workers: the single-process reference) or ``"ray"`` (Ray actors; needs
        the optional dependency ``ray``).
    :param start_method: ``"forkserver"`` (default where available: one server
        process imports this package once, then every worker, replacements
        included, forks from it in a fraction of a second) or ``"spawn"`` (a fresh
        interpreter per worker, seconds each). Both are safe with threads and torch,
        unlike plain ``fork``.
    :param start_timeout: seconds allowed for a worker to build its env.
    :param max_deaths_per_episode: an episode whose worker dies this many times is
        given up with :class:`WorkerError` (it, not chance, is killing them).
    """

    def __init__(
        self,
        env_factory: Callable[[], Any],
        n_workers: int | None = None,
        backend: str = "process",
        start_method: str | None = None,
        start_timeout: float = 300.0,
        max_deaths_per_episode: int = 3,
    ):
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; expected one of {BACKENDS}")
        if start_method is None:
            start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        if start_method not in ("spawn", "forkserver"):
            raise ValueError(f"start_method must be 'spawn' or 'forkserver', got {start_method!r}")
        self.env_factory = env_factory
        self.backend = backend
        self.n_workers = 1 if backend == "serial" else int(n_workers or default_workers())
        if self.n_workers < 1:
            raise ValueError(f"n_workers must be >= 1, got {n_workers}")
        self.start_timeout = float(start_timeout)
        self.max_deaths_per_episode = int(max_deaths_per_episode)
        self.deaths = 0
        self._closed = False
        self._runner: EpisodeRunner | None = None
        self._workers: list[_Worker] = []
        self._ray: WorkerPool | None = None
        if backend == "serial":
            self._runner = EpisodeRunner(env_factory)
            self.description = self._runner.describe()
            self._finalizer = weakref.finalize(self, self._runner.close)
        elif backend == "process":
            self._ctx = mp.get_context(start_method)
            if start_method == "forkserver":  # the server imports the worker code (and robosuite) once
                self._ctx.set_forkserver_preload(["herd_robosuite.learning.sampler"])
            self._finalizer = weakref.finalize(self, _shutdown, self._workers)
            self._next_id = 0
            started = [self._launch_worker() for _ in range(self.n_workers)]  # build envs in parallel
            self.description = [self._await_ready(w) for w in started][0]
        else:
            from herd_robosuite.learning.ray_backend import RayPool

            self._ray = RayPool(env_factory, self.n_workers)
            self._finalizer = weakref.finalize(self, self._ray.shutdown)
            self.description = self._ray.description

    # ----------------------------------------------------------- life cycle
    def __enter__(self) -> "Sampler":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Shut every worker down and join it (safe to call twice)."""
        self._closed = True
        self._finalizer()

    @property
    def worker_pids(self) -> list[int]:
        return [w.pid for w in self._workers]

    def _launch_worker(self) -> _Worker:
        worker = _Worker(self._ctx, self.env_factory, self._next_id)
        self._next_id += 1
        self._workers.append(worker)
        return worker

    def _start_worker(self) -> EnvDescription:
        return self._await_ready(self._launch_worker())

    def _await_ready(self, worker: _Worker) -> EnvDescription:
        if not worker.conn.poll(self.start_timeout):
            raise WorkerError(f"sampler worker {worker.id} did not build its env within {self.start_timeout:.0f} s")
        try:
            kind, payload = worker.conn.recv()
        except EOFError:
            worker.process.join(5.0)
            raise WorkerError(f"sampler worker {worker.id} died while building its env "
                              f"({_describe_exit(worker.process.exitcode)}; its stderr says why; a script that "
                              "starts a Sampler needs the `if __name__ == '__main__':` guard)") from None
        if kind == "failed":
            raise WorkerError(f"sampler worker {worker.id} could not build its env:\n{payload}")
        return payload

    # ------------------------------------------------------------- sampling
    def sample(
        self,
        policy=None,
        n_episodes: int = 12,
        seed: int = 0,
        horizon: int = 200,
        min_steps: int | None = None,
        deterministic: bool = False,
        random_actions: bool = False,
        episode_start: Callable[[int], tuple[int, Any]] | None = None,
        episode_alpha: Callable[[int], Any] | None = None,
    ) -> list[Episode]:
        """Run episodes 0, 1, ... and return them in index order.

        :param policy: a :class:`~herd_robosuite.learning.policies.GaussianMLPPolicy`
            (or the dict of its ``actor_params()``); None only with ``random_actions``.
        :param n_episodes: number of episodes (the minimum, when ``min_steps`` is set).
        :param seed: seed of this call; episode ``i`` gets ``episode_seeds(seed, .)[i]``.
        :param horizon: at most this many steps per episode (a truncation).
        :param min_steps: also run episodes until they hold this many steps; the
            count is decided on the prefix of episodes in index order, so it is
            deterministic too.
        :param deterministic: act with the mean action (evaluation).
        :param random_actions: act uniformly at random within the action bounds.
        :param episode_start: index -> ``(start_index, state)`` for episodes that
            start from a given state (``env.reset_to_state``), e.g. from
            :meth:`~herd_robosuite.learning.curriculum.ReverseCurriculum.episode_start`.
        :param episode_alpha: index -> the robot (alpha) episode ``index`` runs on; the worker
            moves its env there in place (``env.set_alpha``) before the reset. None: the
            envs' robots as they are.
        """
        if self._closed:
            raise RuntimeError("this sampler is closed (closed by the user, or after an error during sampling)")
        if n_episodes < 1 or horizon < 1:
            raise ValueError(f"n_episodes and horizon must be >= 1, got {n_episodes} and {horizon}")
        if policy is None and not random_actions:
            raise ValueError("pass a policy, or random_actions=True")
        params = None
        if not random_actions:
            params = policy if isinstance(policy, dict) else policy.actor_params()
        plan = _Plan(n_episodes, min_steps, seed, horizon, deterministic, random_actions, episode_start,
                     episode_alpha)
        if self.backend == "serial":
            self._runner.set_actor(params)
            while (request := plan.next_request()) is not None:
                plan.done(self._runner.run(request))
        else:
            try:
                if self.backend == "process":
                    self._sample_processes(plan, params)
                else:
                    self._ray.sample(plan, params, self.max_deaths_per_episode)
            except BaseException:
                # Workers may still be running episodes of this call; their late
                # results must never leak into the next call. Close everything.
                self.close()
                raise
        return plan.episodes()

    def _sample_processes(self, plan: "_Plan", params: dict | None) -> None:
        for worker in self._workers:
            self._send(worker, ("actor", params))
        deaths: collections.Counter = collections.Counter()
        retry: collections.deque = collections.deque()

        def dispatch(worker: _Worker) -> None:
            request = retry.popleft() if retry else plan.next_request()
            if request is not None:
                worker.request = request
                self._send(worker, ("run", request))  # a dead worker is noticed by the wait below

        for worker in list(self._workers):
            dispatch(worker)
        while any(w.request is not None for w in self._workers):
            busy = [w for w in self._workers if w.request is not None]
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
            for worker in busy:
                if worker.conn not in ready and worker.process.sentinel not in ready:
                    continue
                message = self._receive(worker)
                if message is None:  # died
                    self._replace(worker, deaths, retry, params)
                    continue
                kind = message[0]
                if kind == "episode":
                    worker.request = None
                    plan.done(message[1])
                    dispatch(worker)
                elif kind == "error":
                    worker.request = None
                    raise WorkerError(f"the env raised in sampler worker {worker.id} during episode {message[1]}:\n"
                                      f"{message[2]}")
            for worker in self._workers:  # replacements (and workers freed by a death) take work too
                if worker.request is None and (retry or not plan.finished_dispatching()):
                    dispatch(worker)

    @staticmethod
    def _send(worker: _Worker, message) -> bool:
        try:
            worker.conn.send(message)
            return True
        except (BrokenPipeError, ConnectionResetError, OSError):
            return False

    @staticmethod
    def _receive(worker: _Worker):
        """The worker's next message, None if it died without sending one, or
        ``("pending",)`` if it is alive and has nothing to say yet."""
        try:
            if worker.conn.poll():
                return worker.conn.recv()
        except (EOFError, ConnectionResetError, OSError):
            return None
        if not worker.process.is_alive():
            return None
        return ("pending",)

    def _replace(self, worker: _Worker, deaths, retry, params) -> None:
        worker.process.join(5.0)
        cause = _describe_exit(worker.process.exitcode)
        request = worker.request
        self.deaths += 1
        self._workers.remove(worker)
        with contextlib.suppress(OSError):
            worker.conn.close()
        with contextlib.suppress(ValueError):
            worker.process.close()
        if request is not None:
            deaths[request.index] += 1
            if deaths[request.index] >= self.max_deaths_per_episode:
                raise WorkerError(f"episode {request.index} killed {deaths[request.index]} sampler workers "
                                  f"(last: {cause}); giving up")
            retry.append(request)
        warnings.warn(
            f"sampler worker {worker.id} (pid {worker.pid}) died with {cause}"
            + (f" during episode {request.index}; that episode is discarded and re-run" if request else "")
            + " on a replacement worker",
            WorkerDiedWarning,
            stacklevel=3,
        )
        self._start_worker()
        self._send(self._workers[-1], ("actor", params))


class _Plan:
    """Which episodes to run, and when enough have finished (a :class:`~herd_robosuite.learning.backends.EpisodePlan`)."""

    def __init__(self, n_episodes, min_steps, seed, horizon, deterministic, random_actions, episode_start,
                 episode_alpha=None):
        self.n_episodes, self.min_steps = int(n_episodes), (None if min_steps is None else int(min_steps))
        self.seed, self.horizon = int(seed), int(horizon)
        self.deterministic, self.random_actions = bool(deterministic), bool(random_actions)
        self.episode_start = episode_start
        self.episode_alpha = episode_alpha
        self._seeds: list[int] = []
        self._next = 0
        self._results: dict[int, Episode] = {}
        self._needed: int | None = None if self.min_steps else self.n_episodes

    def _seed(self, index: int) -> int:
        while len(self._seeds) <= index:  # extend in blocks; seeds of a prefix never change
            self._seeds = episode_seeds(self.seed, max(2 * len(self._seeds), 64, index + 1))
        return self._seeds[index]

    def finished_dispatching(self) -> bool:
        return self._needed is not None and self._next >= self._needed

    def next_request(self) -> EpisodeRequest | None:
        if self.finished_dispatching():
            return None
        index = self._next
        self._next += 1
        start_index, state = (None, None)
        if self.episode_start is not None:
            start_index, state = self.episode_start(index)
        alpha = None
        if self.episode_alpha is not None:
            alpha = tuple(float(a) for a in np.asarray(self.episode_alpha(index), dtype=float).reshape(-1))
        return EpisodeRequest(index=index, seed=self._seed(index), horizon=self.horizon,
                              deterministic=self.deterministic, random_actions=self.random_actions,
                              start_state=state, start_index=start_index, alpha=alpha)

    def done(self, episode: Episode) -> None:
        self._results[episode.index] = episode
        if self._needed is None:  # min_steps: the smallest prefix that is long enough decides
            steps = 0
            for i in range(self._next):
                if i not in self._results:
                    break
                steps += self._results[i].length
                if i + 1 >= self.n_episodes and steps >= self.min_steps:
                    self._needed = i + 1
                    break

    def episodes(self) -> list[Episode]:
        return [self._results[i] for i in range(self._needed)]
