"""Where the evolving robot's fingers start against the object: the hand (alpha = 0) and the gripper (alpha = 1).

    python benchmarks/bench_start_geometry.py [--scene 008_pudding_box_synthetic]

A demonstration state is mapped onto every robot from the palm where the hand
had it, turned by the grasp correspondence (``tasks/demo_states.py``); without
it the alpha = 1 gripper, and the stock robot that starts where it does, pointed
where the hand's *fingers* pointed, its jaws one above the other. This prints,
for each target at alpha = 0 and alpha = 1, at the demonstration's first frame
(where episodes start) and its last (the hand holding the object at the goal),
``HerdDexYCB.reset_to_state(frame)``, world frame:

- ``approach``: the unit vector from the palm to the mean of the tips of the
  fingers the robot keeps (the thumb and those its space does not make vanish);
- ``jaw_axis``: the unit vector from the thumb's tip to the mean of the other
  kept tips, the axis a closing grip squeezes along, and its angle to vertical;
- ``object_extent_along_jaws``: the object's collision geoms' width along that
  axis (m, ``HerdDexYCB.object_reach``), what the grip would have to close across;
- ``tips_z`` and ``object_top_z``: the kept tips' heights against the object's top;
- ``goal_angle_deg``: the goal's orientation from the object's start orientation,
  against the task's tolerance (``goal_angle_tol``).

Kinematics and one reset only: no policy, no timing. Writes
``benchmarks/results/start_geometry.json``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from herd_robosuite.evolution.manager import make_env
from herd_robosuite.models.space import TARGETS
from herd_robosuite.tasks import demo_states
from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE, quat_angle

RESULTS = Path(__file__).resolve().parent / "results"
PREFIX = "gripper0_right_"


def start_geometry(target: str, alpha: float, scene: str, frame: int = 0) -> dict:
    env = make_env("HerdDexYCB", target, alpha, scene=scene)
    try:
        frame = frame % env.num_demo_frames
        env.reset_to_state(frame)
        model, data = env.sim.model._model, env.sim.data._data
        tip = {f: data.site_xpos[model.site(f"{PREFIX}S_{f}tip").id].copy() for f in demo_states.kept_fingers(target)}
        palm = data.xpos[model.body(f"{PREFIX}palm").id]
        others = np.mean([p for f, p in tip.items() if f != "th"], axis=0)
        approach = np.mean(list(tip.values()), axis=0) - palm
        jaws = others - tip["th"]
        approach, jaws = approach / np.linalg.norm(approach), jaws / np.linalg.norm(jaws)
        object_pos, object_quat = data.qpos[env._object_qpos][:3], data.qpos[env._object_qpos][3:]

        def extent(axis):  # the object's width along ``axis``, as it lies
            return env.object_reach(axis, object_quat) + env.object_reach(-axis, object_quat)

        return {
            "target": target, "alpha": alpha, "frame": frame,
            "approach": np.round(approach, 3).tolist(),
            "jaw_axis": np.round(jaws, 3).tolist(),
            "jaw_axis_from_vertical_deg": round(float(np.degrees(np.arccos(abs(jaws[2])))), 1),
            "object_extent_along_jaws": round(extent(jaws), 4),
            "object_extents_xyz": [round(extent(axis), 4) for axis in np.eye(3)],
            "tips_z": {f: round(float(p[2]), 4) for f, p in tip.items()},
            "object_top_z": round(float(object_pos[2] + env.object_reach(np.array([0.0, 0.0, 1.0]), object_quat)), 4),
            "goal_angle_deg": round(float(np.degrees(quat_angle(object_quat, env.goal_quat))), 1),
            "goal_angle_tol_deg": round(float(np.degrees(env.goal_angle_tol)), 1),
        }
    finally:
        env.close()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default=DEFAULT_SCENE)
    args = parser.parse_args(argv)
    rows = [start_geometry(target, alpha, args.scene, frame) for target in TARGETS for alpha in (0.0, 1.0)
            for frame in (0, -1)]
    for row in rows:
        print(json.dumps(row))
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "start_geometry.json").write_text(json.dumps({"scene": args.scene, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
