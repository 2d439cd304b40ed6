"""Where an ``env.step()`` of the evolving robot spends its time, against stock robosuite.

    python benchmarks/profile_step.py [--target sawyer|jaco] [--steps 270] [--repeats 3]

``herd bench models`` gives the step ratio; this script splits each env's step
into MuJoCo's physics (the time inside ``mj_step1``/``mj_step2``, which
robosuite calls once each per substep) and everything else (robosuite's
controllers, observables, Python), for ``Lift`` with the evolving robot at
alpha = 0.5 and with the stock robot, under the same random actions. It also
prints the ratio the evolving robot would reach if everything outside physics
cost exactly what it costs the stock robot (``ratio_if_rest_equal``), and the
physics split of MuJoCo's own stage timers per substep.

``--ablate`` adds a bound on what the hand's own physics costs: ``mj_step`` in a
tight loop (no robosuite around it) from the states each env visited, for the
stock model, the evolving one, and the evolving one with parts of the hand's
physics switched off — its collision geoms (the explicit finger pairs stay),
the air's drag (``opt.density``/``viscosity``, on every body), its gravity
compensation, and all three. These variants are not the robot the issue asks
for; they show how far from the 0.8 budget even a model without them would be.

Each figure is the median over ``--repeats`` interleaved runs (the ablation
takes the fastest, the least disturbed, run of each variant).
"""
from __future__ import annotations

import argparse
import copy
import json
import time

import herd_robosuite  # noqa: F401  (registers the herd robots; before mujoco for the GL backend)
import mujoco
import numpy as np
import robosuite

from herd_robosuite.evolution.manager import STOCK, make_env
from herd_robosuite.models.space import TARGETS

STAGES = ("POSITION", "POS_COLLISION", "POS_MAKE", "VELOCITY", "CONSTRAINT", "ADVANCE")


class PhysicsClock:
    """Accumulates the time spent in ``mj_step1``/``mj_step2`` while installed."""

    def __init__(self):
        self.seconds = 0.0
        self._originals = (mujoco.mj_step1, mujoco.mj_step2)

    def _timed(self, fn):
        def call(model, data):
            start = time.perf_counter()
            fn(model, data)
            self.seconds += time.perf_counter() - start
        return call

    def __enter__(self):
        mujoco.mj_step1, mujoco.mj_step2 = (self._timed(fn) for fn in self._originals)
        return self

    def __exit__(self, *exc):
        mujoco.mj_step1, mujoco.mj_step2 = self._originals


def _run(env, clock: PhysicsClock, steps: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    low, high = env.action_spec
    actions = rng.uniform(low, high, size=(steps + 30, len(low)))
    env.reset()
    for action in actions[:30]:  # warm-up
        env.step(action)
    data = env.sim.data._data
    for timer in data.timer:
        timer.duration, timer.number = 0.0, 0
    clock.seconds = 0.0
    start = time.perf_counter()
    for action in actions[30:]:
        if env.done:
            env.reset()
            data = env.sim.data._data
        env.step(action)
    total = (time.perf_counter() - start) / steps
    substeps = max(1, data.timer[mujoco.mjtTimer.mjTIMER_STEP].number)
    stages = {name.lower(): 1e6 * data.timer[getattr(mujoco.mjtTimer, f"mjTIMER_{name}")].duration / substeps
              for name in STAGES}
    return {"step_ms": 1e3 * total, "physics_ms": 1e3 * clock.seconds / steps,
            "rest_ms": 1e3 * (total - clock.seconds / steps), "substep_us": stages}


def profile(target: str, steps: int, repeats: int) -> dict:
    envs = {"herd": make_env("Lift", target, 0.5),
            "stock": robosuite.make("Lift", robots=STOCK[target][0], has_renderer=False,
                                    has_offscreen_renderer=False, use_camera_obs=False)}
    mujoco.set_mjcb_time(time.perf_counter)
    runs = {name: [] for name in envs}
    try:
        with PhysicsClock() as clock:
            for repeat in range(repeats):
                for name, env in envs.items():
                    runs[name].append(_run(env, clock, steps, seed=repeat))
    finally:
        mujoco.set_mjcb_time(None)
    out = {"target": target, "alpha": 0.5, "steps": steps, "repeats": repeats}
    for name, rows in runs.items():
        model = envs[name].sim.model._model
        out[name] = {key: float(np.median([r[key] for r in rows])) for key in ("step_ms", "physics_ms", "rest_ms")}
        out[name]["substep_us"] = {k: round(float(np.median([r["substep_us"][k] for r in rows])), 1)
                                   for k in rows[0]["substep_us"]}
        out[name].update(nv=int(model.nv), nbody=int(model.nbody), neq=int(model.neq), npair=int(model.npair))
    herd, stock = out["herd"], out["stock"]
    out["step_ratio"] = stock["step_ms"] / herd["step_ms"]
    out["ratio_if_rest_equal"] = stock["step_ms"] / (stock["rest_ms"] + herd["physics_ms"])
    out["physics_budget_for_0.8_ms"] = stock["step_ms"] / 0.8 - stock["rest_ms"]
    return out


def _record_states(env, n: int = 60, seed: int = 0) -> list:
    """(qpos, qvel, ctrl) after each of ``n`` random env steps: the states the ablation replays."""
    rng = np.random.default_rng(seed)
    low, high = env.action_spec
    env.reset()
    states = []
    for _ in range(n):
        env.step(rng.uniform(low, high))
        data = env.sim.data._data
        states.append((data.qpos.copy(), data.qvel.copy(), data.ctrl.copy()))
    return states


def _tight_step_us(model, states, substeps: int) -> float:
    """Mean ``mj_step`` time (us) over ``substeps`` steps from each recorded state."""
    data = mujoco.MjData(model)
    total = 0.0
    for qpos, qvel, ctrl in states:
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, qvel, ctrl
        mujoco.mj_forward(model, data)
        start = time.perf_counter()
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        total += time.perf_counter() - start
    return 1e6 * total / (len(states) * substeps)


def ablate(target: str, repeats: int) -> dict:
    """``mj_step`` of stock, herd, and herd without parts of the hand's physics (see module doc)."""
    herd = make_env("Lift", target, 0.5)
    stock = robosuite.make("Lift", robots=STOCK[target][0], has_renderer=False,
                           has_offscreen_renderer=False, use_camera_obs=False)
    states = {"herd": _record_states(herd), "stock": _record_states(stock)}
    base = herd.sim.model._model
    hand_geoms = [g for g in range(base.ngeom)
                  if (mujoco.mj_id2name(base, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("gripper0_")]

    def no_hand_collision(m):
        m.geom_contype[hand_geoms] = 0
        m.geom_conaffinity[hand_geoms] = 0

    def no_air(m):
        m.opt.density, m.opt.viscosity = 0.0, 0.0

    def no_gravcomp(m):
        m.body_gravcomp[:] = 0.0

    edits = {"herd_without_hand_collision": [no_hand_collision], "herd_without_air_drag": [no_air],
             "herd_without_gravcomp": [no_gravcomp],
             "herd_without_all_three": [no_hand_collision, no_air, no_gravcomp]}
    variants = {"stock": (stock.sim.model._model, "stock"), "herd": (base, "herd")}
    for name, changes in edits.items():
        model = copy.deepcopy(base)
        for change in changes:
            change(model)
        variants[name] = (model, "herd")
    substeps = int(round(herd.control_timestep / base.opt.timestep))
    times = {name: [] for name in variants}
    for _ in range(repeats):
        for name, (model, source) in variants.items():
            times[name].append(_tight_step_us(model, states[source], substeps))
    best = {name: round(float(min(rows)), 1) for name, rows in times.items()}
    return {"mj_step_us": best,
            "herd_vs_stock": {name: round(us / best["stock"], 2) for name, us in best.items()}}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="sawyer", choices=TARGETS)
    parser.add_argument("--steps", type=int, default=270)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ablate", action="store_true",
                        help="also time mj_step without parts of the hand's physics (module doc)")
    args = parser.parse_args()
    result = profile(args.target, args.steps, args.repeats)
    if args.ablate:
        result["ablation"] = ablate(args.target, max(args.repeats, 5))
    print(json.dumps(result, indent=2))
