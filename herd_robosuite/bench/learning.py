"""Sampler throughput: the policy's cost in the loop, and the speed-up of worker processes.

Two ratios, measured in one run with batches interleaved so that a change in
the machine's load hits all of them alike:

- ``policy_vs_random``: steps/s of the worker pool acting with the policy over
  steps/s of the same pool acting uniformly at random (target >= 0.9: the
  policy, shipping it and the bookkeeping cost under 10 % of the simulation);
- ``two_workers_speedup``: steps/s of ``n_workers`` processes over steps/s of
  one process stepping the env itself (target >= 1.7 for 2 workers on 2 cores).

Each repeat measures the three batches back to back (order reversed every other
repeat) and the ratios are medians over repeats. On a machine shared with other
programs the wall-clock ratios are noisy; the result also carries steps per
CPU-second of the sampler's own processes and the share of the wall time they
got a core, which tell contention from overhead.

Resets are part of the workload (a hard robosuite reset recompiles the model;
the default factory uses soft resets, as training does).
"""
from __future__ import annotations

import os
import statistics
import time
from typing import Any, Callable

from herd_robosuite.learning.policies import GaussianMLPPolicy
from herd_robosuite.learning.sampler import Sampler


def _cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time of processes (Linux /proc; 0 where unreadable)."""
    total = 0.0
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
    for pid in pids:
        try:
            fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / tick
    return total


def _measure(sampler: Sampler, policy, random_actions: bool, n_episodes: int, horizon: int, seed: int) -> dict:
    """Steps per wall second and per CPU second of the sampler's processes (workers, or this process)."""
    pids = sampler.worker_pids if sampler.backend == "process" else [os.getpid()]
    cpu_before, start = _cpu_seconds(pids), time.perf_counter()
    episodes = sampler.sample(None if random_actions else policy, n_episodes=n_episodes, seed=seed, horizon=horizon,
                              random_actions=random_actions)
    elapsed = time.perf_counter() - start
    cpu = max(_cpu_seconds(pids) - cpu_before, 1e-9)
    steps = sum(ep.length for ep in episodes)
    return {"sps": steps / elapsed, "steps_per_cpu_s": steps / cpu, "cpu_share": cpu / (elapsed * len(pids))}


def bench_sampler(
    env_factory: Callable[[], Any],
    n_workers: int = 2,
    n_episodes: int = 8,
    horizon: int = 100,
    repeats: int = 5,
    seed: int = 0,
    env_label: str | None = None,
) -> dict:
    """Measure the two ratios; returns them with the raw steps/s behind them."""
    if n_workers < 2:
        raise ValueError(f"the speed-up needs at least 2 workers, got {n_workers}")
    if repeats < 1 or n_episodes < 1 or horizon < 1:
        raise ValueError("repeats, n_episodes and horizon must be >= 1")
    load_before = os.getloadavg()[0]
    with Sampler(env_factory, n_workers=n_workers) as pool, Sampler(env_factory, backend="serial") as single:
        desc = pool.description
        policy = GaussianMLPPolicy(desc.obs_dim, desc.act_dim, seed=seed,
                                   observation_layout=desc.observation_layout, action_layout=desc.action_layout)
        # warm-up: first episodes pay for lazy initialisation (numba JIT, caches)
        pool.sample(policy, n_episodes=n_workers, seed=seed, horizon=min(horizon, 10))
        single.sample(policy, n_episodes=1, seed=seed, horizon=min(horizon, 10))
        ratios_policy, ratios_speedup, pool_runs, single_runs = [], [], [], []
        for r in range(repeats):
            call_seed = seed + 1 + r
            order = ("policy", "random", "single") if r % 2 == 0 else ("single", "random", "policy")  # cancel drift
            runs = {}
            for name in order:
                if name == "single":
                    runs[name] = _measure(single, policy, False, max(1, n_episodes // n_workers), horizon, call_seed)
                else:
                    runs[name] = _measure(pool, policy, name == "random", n_episodes, horizon, call_seed)
            ratios_policy.append(runs["policy"]["sps"] / runs["random"]["sps"])
            ratios_speedup.append(runs["policy"]["sps"] / runs["single"]["sps"])
            pool_runs.append(runs["policy"]), pool_runs.append(runs["random"]), single_runs.append(runs["single"])

    def median(runs, key):
        return statistics.median(run[key] for run in runs)

    policy_runs = pool_runs[0::2]
    random_runs = pool_runs[1::2]
    return {
        # wall-clock figures, the ones the targets are about (median of interleaved pairs)
        "policy_vs_random": round(statistics.median(ratios_policy), 3),
        "two_workers_speedup": round(statistics.median(ratios_speedup), 3),
        "workers": n_workers,
        "env": env_label or repr(env_factory),
        "steps_per_s_policy": round(median(policy_runs, "sps"), 1),
        "steps_per_s_random": round(median(random_runs, "sps"), 1),
        "steps_per_s_single_process": round(median(single_runs, "sps"), 1),
        # Diagnostics independent of other programs' load: steps per CPU-second of the
        # sampler's own processes, and the share of the wall time they got a core
        # (below ~0.95 the machine was busy and the wall-clock speed-up understates).
        "policy_vs_random_per_cpu_s": round(median(policy_runs, "steps_per_cpu_s") / median(random_runs, "steps_per_cpu_s"), 3),
        "worker_vs_single_per_cpu_s": round(median(policy_runs, "steps_per_cpu_s") / median(single_runs, "steps_per_cpu_s"), 3),
        "workers_cpu_share": round(median(policy_runs, "cpu_share"), 3),
        "single_process_cpu_share": round(median(single_runs, "cpu_share"), 3),
        "episodes_per_batch": n_episodes,
        "horizon": horizon,
        "repeats": repeats,
        "cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "load_average_before": round(load_before, 2),
        "load_average_after": round(os.getloadavg()[0], 2),
    }
