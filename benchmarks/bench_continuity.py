"""Continuity figures: the palm of a demonstration state along alpha, and the stock robot against alpha = 1.

    python benchmarks/bench_continuity.py [--scene 008_pudding_box_synthetic] [--steps 100]

- **palm**: ``HerdDexYCB.reset_to_state(frame)`` on the robot at alpha = 0, 0.05,
  ..., 1 (every parameter equal): the largest distance (mm) and angle (deg) of
  the palm from where the mapping puts it (the alpha = 0 robot's palm moved by
  the fraction alpha of the grasp correspondence, ``tasks/demo_states.py``), for
  frames 0 and the middle one;
- **stock**: the stock ``Sawyer``/``Jaco`` (through ``StockRobotAdapter``) and
  the alpha = 1 robot from the same start (frame 0), then ``--steps`` steps of
  the same random actions (arm and grip, uniform in +-0.3): the largest
  end-effector (grip site) distance (mm) between the two, and the largest
  difference of the synchronised finger joints.

Writes ``benchmarks/results/continuity.json``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from herd_robosuite.evolution.manager import make_env, set_alpha
from herd_robosuite.learning.hand_task import HandTaskFactory
from herd_robosuite.models.space import TARGETS
from herd_robosuite.demos.handscene import pose_matrix
from herd_robosuite.tasks import demo_states
from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE, _quat_wxyz, quat_angle

RESULTS = Path(__file__).resolve().parent / "results"
ALPHAS = np.round(np.linspace(0.0, 1.0, 21), 3)


def palm_continuity(target: str, scene: str) -> dict:
    env = make_env("HerdDexYCB", target, 0.0, scene=scene)
    out = {}
    try:
        for frame in (0, env.num_demo_frames // 2):
            set_alpha(env, 0.0)
            env.reset_to_state(frame)
            hand_palm = pose_matrix(*env._palm_pose())
            dist, angle = [], []
            for alpha in ALPHAS:
                set_alpha(env, float(alpha))
                env.reset_to_state(frame)
                pos, quat = env._palm_pose()
                want = hand_palm @ demo_states.correspondence_at(env.grasp_correspondence_at(frame), float(alpha))
                dist.append(1000.0 * float(np.linalg.norm(pos - want[:3, 3])))
                angle.append(float(np.rad2deg(quat_angle(quat, _quat_wxyz(want[:3, :3])))))
            out[f"frame_{frame}"] = {"max_mm": max(dist), "max_deg": max(angle), "alphas": ALPHAS.tolist()}
    finally:
        env.close()
    return out


def stock_against_alpha1(target: str, scene: str, steps: int, seed: int = 0) -> dict:
    herd = HandTaskFactory(scene=scene, robot="herd", target=target, alpha=1.0, end_on_success=False)()
    stock = HandTaskFactory(scene=scene, robot=target.capitalize(), target=target, interface="herd",
                            end_on_success=False)()
    try:
        herd.reset_to_state(0)
        stock.reset_to_state(0)
        slices = herd.observable_slices()
        sync = [k for k, j in enumerate(herd.env.robots[0].gripper["right"].joints) if "sync" in j]
        q = slices["robot0_gripper_qpos"]
        rng = np.random.default_rng(seed)
        eef, fingers = [], []
        for _ in range(steps):
            action = 0.3 * rng.uniform(-1.0, 1.0, herd.action_space.shape)
            obs_h, *_ = herd.step(action)
            obs_s, *_ = stock.step(action)
            eef.append(1000.0 * float(np.linalg.norm(obs_h[slices["robot0_eef_pos"]] - obs_s[slices["robot0_eef_pos"]])))
            fingers.append(float(np.max(np.abs(obs_h[q][sync] - obs_s[q][sync]))))
        return {"steps": steps, "eef_max_mm": max(eef), "eef_final_mm": eef[-1], "sync_joint_max_diff": max(fingers)}
    finally:
        herd.close()
        stock.close()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default=DEFAULT_SCENE)
    parser.add_argument("--steps", type=int, default=100)
    args = parser.parse_args(argv)
    result = {"scene": args.scene, "command": "python benchmarks/bench_continuity.py", "targets": {}}
    for target in TARGETS:
        result["targets"][target] = {"palm": palm_continuity(target, args.scene),
                                     "stock_vs_alpha1": stock_against_alpha1(target, args.scene, args.steps)}
        print(json.dumps({target: result["targets"][target]}), flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "continuity.json").write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
