"""Figures of the evolvable robot, each measured against stock robosuite in the same run.

``run()`` returns the keys of ``herd bench models --json``; ratios are herd / stock.
"""
from __future__ import annotations

import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

import mujoco
import numpy as np
import robosuite
from tqdm import tqdm

from herd_robosuite.utils.quiet import mujoco_warnings_to_stderr
from herd_robosuite.evolution.manager import STOCK, make_env, set_alpha
from herd_robosuite.models.morph import morph_table
from herd_robosuite.models.space import TARGETS, load_space
from herd_robosuite.bench.throughput import step_ratio

PENETRATION_LIMIT = 0.005  # m


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def _stock_make(target: str):
    return robosuite.make("Lift", robots=STOCK[target][0], has_renderer=False, has_offscreen_renderer=False,
                          use_camera_obs=False, initialization_noise=None)


def _robot_geoms(model) -> np.ndarray:
    names = [model.geom(i).name for i in range(model.ngeom)]
    return np.array([n.startswith(("gripper0_", "robot0_")) for n in names])


def _hand_geoms(model) -> np.ndarray:
    return np.array([model.geom(i).name.startswith("gripper0_") for i in range(model.ngeom)])


def _fading_geoms(env, model) -> np.ndarray:
    """The hand's geoms whose contact is fading at the robot's alpha: colliding, below its full force."""
    table = morph_table(load_space(env.herd_target))
    values = table.evaluate(env.herd_alpha)
    prefix = env.robots[0].gripper["right"].naming_prefix
    fading = np.zeros(model.ngeom, dtype=bool)
    for name, active, strength in zip(table.contact["geoms"], values["contact"], values["strength"]):
        fading[model.geom(prefix + name).id] = active > 0 and strength < 1.0
    return fading


def rollout_is_stable(env, steps: int, rng) -> tuple[bool, str]:
    """Random actions for ``steps`` steps: no NaN, no MuJoCo warning, no hand contact deeper than 5 mm.

    Penetration counts contacts between the hand (the part that evolves, at
    alpha = 1 the gripper) and the world. Left out: the contacts of a geom whose
    contact is fading (``models/morph.py``: it applies a fraction of a hard
    contact's force, and sinks by design as it thins away), the stock arm's own contacts
    (robosuite's links, driven into a light cube by full random commands, sink
    up to ~3 cm — robosuite's doing, not the evolution's), objects knocked onto
    the floor, and the robot's contacts with itself, which are overlaps its shape
    defines (a 1-D slice of the parameter grid can move knuckles together while
    the fingers are still thick).
    """
    env.reset()
    data = env.sim.data._data
    model = env.sim.model._model
    robot, hand = _robot_geoms(model), _hand_geoms(model) & ~_fading_geoms(env, model)
    low, high = env.action_spec
    for _ in range(steps):
        env.step(rng.uniform(low, high))
        if not np.all(np.isfinite(data.qpos)):
            return False, "NaN in qpos"
        for w in range(int(mujoco.mjtWarning.mjNWARNING)):
            if data.warning[w].number > 0:
                return False, f"MuJoCo warning {mujoco.mjtWarning(w).name}"
        if data.ncon:
            contact = data.contact
            g1, g2 = contact.geom1[: data.ncon], contact.geom2[: data.ncon]
            ours = (hand[g1] & ~robot[g2]) | (hand[g2] & ~robot[g1])
            dist = np.where(ours, contact.dist[: data.ncon], 0.0)
            deepest = int(np.argmin(dist))
            if -dist[deepest] > PENETRATION_LIMIT:
                pair = " / ".join(model.geom(int(g)).name for g in (g1[deepest], g2[deepest]))
                return False, f"penetration {-1000 * dist[deepest]:.1f} mm ({pair})"
    return True, ""


def stability_sweep(target: str, random_alphas: int, steps: int, grid=(0.0, 0.25, 0.5, 0.75, 1.0), seed: int = 0) -> list:
    """Failures over a 5-point grid of each parameter group (others at 0) and random alphas."""
    space = load_space(target)
    rng = np.random.default_rng(seed)
    alphas = []
    for kind, idx in space.groups().items():
        for g in grid:
            a = np.zeros(space.dim)
            a[idx] = g
            alphas.append((f"{kind}={g}", a))
    alphas += [(f"random{i}", rng.uniform(0, 1, space.dim)) for i in range(random_alphas)]
    env = make_env("Lift", target, 0.0, seed=seed)  # seeded: the cube's placement too
    failures = []
    for label, a in tqdm(alphas, desc=f"stability {target}", leave=False):
        set_alpha(env, a)
        ok, why = rollout_is_stable(env, steps, rng)
        if not ok:
            failures.append({"target": target, "alpha": label, "why": why})
    env.close()
    return failures


def run(quick: bool = False) -> dict:
    repeats = 3 if quick else 7
    steps = 100 if quick else 1000
    result = {}
    # Warm up: first compile processes meshes, numba JIT-compiles the controllers.
    _stock_make("sawyer").close()
    make_env("Lift", "sawyer", 0.5).close()
    stock_make = _median_time(lambda: _stock_make("sawyer").close(), repeats)
    rng = np.random.default_rng(0)
    herd_make = _median_time(lambda: make_env("Lift", "sawyer", rng.uniform(0, 1, 40)).close(), repeats)
    result["stock_make_s"] = stock_make
    result["rebuild_s"] = herd_make
    result["rebuild_vs_stock_make"] = herd_make / stock_make
    env = make_env("Lift", "sawyer", 0.5)
    updates = [rng.uniform(0, 1, 40) for _ in range(50 if quick else 200)]
    times = []
    for a in updates:
        t = time.perf_counter()
        set_alpha(env, a)
        times.append(time.perf_counter() - t)
    result["inplace_update_ms"] = float(np.median(times) * 1000)
    for target in TARGETS:
        stock = _stock_make(target)
        herd = make_env("Lift", target, 0.5)
        rates = step_ratio(herd, stock, steps=steps, chunks=4 if quick else 10)
        result[f"steps_per_s_stock_{target}"] = rates["baseline_steps_per_s"]
        result[f"steps_per_s_herd_{target}"] = rates["steps_per_s"]
        result[f"step_ratio_{target}"] = rates["ratio"]
        stock.close()
        herd.close()
    result.update(stability(quick))
    result["quick"] = quick
    return result


def stability(quick: bool = False) -> dict:
    """The stability sweep of both targets (no timing: its figures hold on a busy machine too)."""
    from herd_robosuite.models.morph import MORPH_VERSION

    # One process per target: the sweeps are independent and each takes minutes.
    with ProcessPoolExecutor(len(TARGETS), mp_context=multiprocessing.get_context("spawn"),
                             initializer=mujoco_warnings_to_stderr) as pool:
        sweeps = pool.map(stability_sweep, TARGETS, [10 if quick else 200] * len(TARGETS), [50 if quick else 200] * len(TARGETS))
    failures = [f for sweep in sweeps for f in sweep]
    return {"stability_sweep_failures": len(failures), "stability_failures": failures, "morph_version": MORPH_VERSION}
