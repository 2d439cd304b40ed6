#!/usr/bin/env python
"""Physics sweep of where the object stands under the palm-down hand: which placements lift and replay.

    .venv/bin/python scripts/probe_grasp_placement.py 061_foam_brick --x=-0.01,0,0.01 --y=-0.01,-0.005
    .venv/bin/python scripts/probe_grasp_placement.py 008_pudding_box --on-edge

For each (``x_offset``, ``y_gap``) of ``herd_robosuite.demos.dexycb.synthetic.Placement`` the grasp is
simulated as the demo generator does (``GraspScene.simulate``); when it lifts the object at least
``MIN_LIFT``, its true states are replayed as servo targets (``bench_tasks.replay_demo``) twice:
as recorded, and with the elbow slides offset by N(0, 4 mm) and the hand joints by N(0, 0.03 rad)
(fixed seed), a stand-in for the retargeting's error. One JSON line per placement: the lift and the
replays' steps at the goal (success needs 30). This is how ``PLACEMENTS`` was chosen.
"""
from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import sys

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ycb_class")
    parser.add_argument("--x", default="-0.01,0,0.01,0.02,0.03", help="x_offset values (m)")
    parser.add_argument("--y", default="-0.015,-0.01,-0.005,0", help="y_gap values (m)")
    parser.add_argument("--on-edge", action="store_true", help="stand the box on a long edge (ON_EDGE)")
    args = parser.parse_args(argv)

    import herd_robosuite  # noqa: F401
    from herd_robosuite.bench.tasks import replay_demo
    from herd_robosuite.demos.dexycb.synthetic import ON_EDGE, GraspScene, Placement, scene_name
    from herd_robosuite.evolution.manager import make_env
    from herd_robosuite.demos.state_trajectory import StateTrajectory
    from herd_robosuite.tasks.scenes import DEMO_ROOT, Scene

    floats = lambda s: [float(v) for v in s.split(",")]  # noqa: E731
    quat = ON_EDGE if args.on_edge else (1.0, 0.0, 0.0, 0.0)
    name = scene_name(args.ycb_class)
    scene = Scene(name, args.ycb_class, DEMO_ROOT / name, DEMO_ROOT / name, True)
    for x, y in itertools.product(floats(args.x), floats(args.y)):
        grasp = GraspScene(args.ycb_class, Placement(quat_wxyz=quat, x_offset=x, y_gap=y))
        try:
            sim = grasp.simulate()
        except RuntimeError as err:
            print(json.dumps({"x_offset": x, "y_gap": y, "error": str(err)}), flush=True)
            continue
        F = len(sim["hand_qpos"])
        states = StateTrajectory(
            hand_qpos=sim["hand_qpos"], mount_pos=grasp.mount_pos, mount_quat_wxyz=grasp.mount_quat,
            object_pos=sim["object_pos"], object_quat_wxyz=sim["object_quat_wxyz"], keypoints=np.zeros((F, 10, 3)),
            fps=25.0, frame="table", world_to_frame=np.eye(4), ycb_class=args.ycb_class, source="probe")
        env = make_env("HerdDexYCB", "sawyer", 0.0, scene=scene, states=states)
        steps = [replay_demo(env)["success_steps"]]
        rng = np.random.default_rng(0)
        hand = sim["hand_qpos"].copy()
        hand[:, :3] += rng.normal(0.0, 0.004, 3)
        hand[:, 6:] += rng.normal(0.0, 0.03, hand.shape[1] - 6)
        env.states = dataclasses.replace(states, hand_qpos=hand)
        steps.append(replay_demo(env)["success_steps"])
        env.close()
        lift = float(sim["object_pos"][-1, 2] - sim["object_pos"][0, 2])
        print(json.dumps({"x_offset": x, "y_gap": y, "lift_m": round(lift, 4), "replay_success_steps": steps}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
