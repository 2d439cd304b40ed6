"""``env.step()`` throughput of one environment against a baseline, measured in the same run.

Both environments step the same number of random actions in alternating
chunks, so a change in the machine's load hits both alike; the ratio is the
median over the chunks of (baseline seconds per step) / (seconds per step), i.e.
how many of the measured env's steps fit in the baseline's time (1.0 = as
fast). Two long back-to-back runs, by contrast, let a background job slow
just one of them.
"""
from __future__ import annotations

import time

import numpy as np


def _chunk_seconds_per_step(env, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for action in actions:
        if env.done:
            env.reset()
        env.step(action)
    return (time.perf_counter() - start) / len(actions)


def step_ratio(env, baseline, steps: int = 400, chunks: int = 8, seed: int = 0) -> dict:
    """Steps/s of ``env`` and ``baseline`` over ``steps`` random actions each, interleaved in ``chunks``.

    Returns ``steps_per_s`` and ``baseline_steps_per_s`` (medians over the chunks)
    and ``ratio`` (median of the per-chunk ratios, env / baseline). One warm-up
    chunk per env is run first and not counted.
    """
    if steps < chunks or chunks < 1:
        raise ValueError(f"need steps >= chunks >= 1, got steps={steps}, chunks={chunks}")
    per_chunk = steps // chunks
    rng = np.random.default_rng(seed)
    actions = {}
    for key, e in (("env", env), ("baseline", baseline)):
        low, high = e.action_spec
        actions[key] = rng.uniform(low, high, size=(chunks + 1, per_chunk, len(low)))
        e.reset()
        _chunk_seconds_per_step(e, actions[key][0])
    times = {"env": [], "baseline": []}
    for k in range(1, chunks + 1):
        times["env"].append(_chunk_seconds_per_step(env, actions["env"][k]))
        times["baseline"].append(_chunk_seconds_per_step(baseline, actions["baseline"][k]))
    t_env, t_base = np.array(times["env"]), np.array(times["baseline"])
    return {"steps_per_s": float(1.0 / np.median(t_env)), "baseline_steps_per_s": float(1.0 / np.median(t_base)),
            "ratio": float(np.median(t_base / t_env))}
