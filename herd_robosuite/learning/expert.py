"""Training and evaluating the expert on the hand: what ``herd train-expert`` and ``herd evaluate`` run.

The expert of a scene is an NPG policy trained on the α = 0 robot (the hand)
with the reverse curriculum along the scene's retargeted demonstration (HERD
supplementary C.2, Table 3). The from-scratch baseline is the same NPG with the
same budget whose episodes all start from the demonstration's initial state
(``curriculum="scratch"``): the curriculum's benefit is then the ratio of the
two runs' success from that state.

Shipped experts live in ``herd_robosuite/tasks/data/experts/<scene>/<target>/``,
one per target because the Sawyer- and Jaco-target α = 0 robots observe
different synchronised joints: ``policy.safetensors``, ``expert.json``
(command, seed, wall time, evaluation) and the run's ``progress.csv`` /
``learning_curve.png``.
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from herd_robosuite.learning.hand_env import SERVO_TARGETS_KEY
from herd_robosuite.learning.hand_task import ADAPTED_ROBOTS, HAND, HERD, HandTaskFactory
from herd_robosuite.learning.serialization import write_json
from herd_robosuite.models.space import load_space
from herd_robosuite.tasks.scenes import DEMO_ROOT, get_scene

EXPERT_ROOT = DEMO_ROOT.parent / "experts"
CURRICULA = ("reverse", "scratch")
# Reverse-curriculum settings (threshold q of HERD Table 3; the stage step and
# window are ours: the demonstrations have 75 frames at 25 fps).
CURRICULUM_THRESHOLD = 0.667
CURRICULUM_STEP = 3
CURRICULUM_WINDOW = 2
# Initial exploration per action group (standard deviations of the normalised
# action; HandTaskEnv.action_groups). Measured on the default scene with
# incremental servo targets: a 0.14 std on the elbow (where the hand is) drops a
# held object within 10-30 steps and 0.05 does not; the fingers need ~0.37 to
# find the squeeze that holds it; the wrist tolerates 0.37; at alpha = 0 the arm
# is confined and the grip command drives nothing.
EXPLORATION_STD = {"arm": 0.05, "elbow": 0.05, "wrist": 0.2, "fingers": 0.37, "grip": 0.37}
# Lower clamp of the log-std: lets the elbow's 0.05 shrink further.
MIN_LOG_STD = -4.0


def expert_dir(scene: str, target: str = "sawyer") -> Path:
    return EXPERT_ROOT / scene / target


def shipped_expert(scene: str, target: str = "sawyer") -> Path | None:
    """The shipped expert policy of ``scene`` for ``target``'s α = 0 robot, or None."""
    path = expert_dir(scene, target) / "policy.safetensors"
    return path if path.is_file() else None


def evolved_dir(scene: str, target: str) -> Path:
    """Where the shipped evolved policy of ``scene`` for ``target`` lives (beside the experts;
    ``herd evolve --ship`` installs it there)."""
    return DEMO_ROOT.parent / "evolved" / scene / target


def shipped_evolved(scene: str, target: str) -> Path | None:
    """The policy evolved from the expert to ``target``'s stock robot, if one is shipped."""
    path = evolved_dir(scene, target) / "policy.safetensors"
    return path if path.is_file() else None


def curriculum_settings(kind: str, n_frames: int) -> dict:
    """``TrainConfig.curriculum`` for ``kind``: the reverse curriculum, or every start at frame 0."""
    if kind == "reverse":
        return dict(threshold=CURRICULUM_THRESHOLD, step=CURRICULUM_STEP, window=CURRICULUM_WINDOW, initial_offset=1)
    if kind == "scratch":
        return dict(threshold=CURRICULUM_THRESHOLD, step=1, window=0, initial_offset=n_frames - 1)
    raise ValueError(f"unknown curriculum {kind!r}; expected one of {CURRICULA}")


def exploration_log_std(factory: HandTaskFactory, stds: dict | None = None) -> np.ndarray:
    """Initial log-std per action dimension from a standard deviation per action group."""
    stds = dict(EXPLORATION_STD if stds is None else stds)
    env = factory()
    try:
        groups = env.action_groups()
        if set(groups) != set(stds):
            raise ValueError(f"exploration needs a std for each action group {sorted(groups)}, got {sorted(stds)}")
        log_std = np.empty(env.action_space.shape[0])
        for name, where in groups.items():
            log_std[where] = np.log(stds[name])
    finally:
        env.close()
    return log_std


def train_expert(scene: str, run_dir: str, *, curriculum: str = "reverse", target: str = "sawyer",
                 iterations: int = 300, episodes: int = 12, seed: int = 0, step_size: float = 1e-4,
                 init_log_std: float | None = None, servo_targets: str = "incremental",
                 stop_success: float | None = None, initial_policy: str | None = None, alpha=None,
                 workers: int | None = None, backend: str = "process", resume: bool = False,
                 progress: bool = True) -> dict:
    """Train on the hand of ``target`` in ``scene``; returns the run's summary (see :func:`describe_result`).

    With ``alpha`` (a number or D values) the same training runs on the evolving robot
    at that alpha instead of the hand (e.g. alpha = 1, the stock gripper on its arm).

    ``init_log_std`` None explores with :data:`EXPLORATION_STD`; a number sets every dimension.
    ``initial_policy`` fine-tunes a saved policy (e.g. an expert after a change of the
    robot's physics) instead of starting afresh; its own log-std is kept.
    """
    from herd_robosuite.learning.train import TrainConfig, describe_result, train

    robot, alpha = (HAND, 0.0) if alpha is None else (HERD, tuple(float(a) for a in load_space(target).validate(alpha)))
    factory = HandTaskFactory(scene=scene, robot=robot, target=target, alpha=alpha, servo_targets=servo_targets)
    n_frames = get_scene(scene).load_states("retargeted").num_frames  # the states HerdDexYCB resets to
    log_std = exploration_log_std(factory) if init_log_std is None else float(init_log_std)
    config = TrainConfig(env_factory=factory, run_dir=run_dir, n_iterations=iterations,
                         episodes_per_iteration=episodes, seed=seed, step_size=step_size, init_log_std=log_std,
                         min_log_std=MIN_LOG_STD, demonstration=list(range(n_frames)),
                         curriculum=curriculum_settings(curriculum, n_frames), stop_success=stop_success,
                         initial_policy=initial_policy, n_workers=workers, backend=backend, resume=resume,
                         progress=progress)
    result = train(config)
    out = describe_result(result)
    out.update(scene=scene, target=target, curriculum=curriculum, seed=seed, servo_targets=servo_targets, robot=robot)
    if robot == HERD:
        out["alpha"] = [float(a) for a in alpha]
    return out


def evaluate(scene: str, policy: str | None = None, *, robot: str = HAND, target: str = "sawyer", alpha=0.0,
             episodes: int = 50, seed: int = 12345, deterministic: bool = True, start_frame: int = 0,
             workers: int | None = None) -> dict:
    """Success of ``policy`` over ``episodes`` episodes.

    The default policy is the scene's shipped evolved policy for the stock ``Sawyer``/``Jaco``
    where one is shipped, and otherwise the scene's shipped expert (``result["policy"]`` says which).

    Episodes start at the demonstration's frame ``start_frame`` (0: its initial state), mapped onto the
    robot (``HerdDexYCB.map_state``): herd robots at any alpha, and the stock
    ``Sawyer``/``Jaco``, which start where their target's alpha = 1 robot does. A policy
    of the evolving robot (its action is the hand's, 37 values) runs on those stock
    robots through :class:`~herd_robosuite.learning.stock_adapter.StockRobotAdapter`;
    other stock robots start from the environment's reset.
    """
    from herd_robosuite.learning.evaluation import evaluate_policy
    from herd_robosuite.learning.policies import load_policy

    get_scene(scene)  # a scene that is not one says so before any policy is looked up for it
    if policy is None and robot in ADAPTED_ROBOTS:  # the stock robot: the policy evolved to it, where shipped
        found = shipped_evolved(scene, robot.lower())
        if found is not None:
            policy, target = str(found), robot.lower()
    if policy is None:
        found = shipped_expert(scene, target)
        if found is None:
            raise FileNotFoundError(f"scene {scene!r} has no shipped expert for target {target!r} "
                                    f"({expert_dir(scene, target)}); pass --policy")
        policy = str(found)
    loaded = load_policy(policy)
    # The policy's observation says which hand action it was trained with.
    layout = [name for name, _ in loaded.observation_layout]
    servo = "incremental" if SERVO_TARGETS_KEY in layout else "absolute"
    n_frames = get_scene(scene).load_states("retargeted").num_frames
    if not 0 <= int(start_frame) < n_frames:
        raise ValueError(f"start frame {start_frame} is outside scene {scene!r}'s demonstration (frames 0 to {n_frames - 1})")
    herd_policy = SERVO_TARGETS_KEY in layout
    interface = "herd" if robot in ADAPTED_ROBOTS and herd_policy else "stock"
    if interface == "herd" and robot.lower() != target:
        raise ValueError(f"a policy of the {target!r} target's robot runs on its own stock robot "
                         f"({target.capitalize()}), not on {robot!r}; pass --target {robot.lower()}")
    factory = HandTaskFactory(scene=scene, robot=robot, target=target,
                              alpha=alpha, servo_targets=None if interface == "herd" else servo, interface=interface)
    start = int(start_frame) if robot in (HAND, HERD) + ADAPTED_ROBOTS else None
    result = evaluate_policy(loaded, factory, n_episodes=episodes, seed=seed, deterministic=deterministic,
                             start_state=start, n_workers=workers)
    result.update(policy=str(policy), scene=scene, robot=robot, target=target, start_frame=start)
    return result


def neutralise_expert(scene: str, target: str = "sawyer", *, command: str, episodes: int = 50,
                      workers: int | None = None) -> dict:
    """Zero the shipped expert's weights for the hand's idle parts, re-evaluate it, and re-ship it.

    Experts trained before training held the idle parts (``TrainConfig.hold_idle``) carry
    drifted weights for the arm's and the grip's actions and for the arm's and the
    synchronised joints' readings; on the hand they do nothing, so the expert is
    re-evaluated on the hand to show that it still succeeds. ``expert.json`` keeps the
    previous evaluation under ``revisions``. Returns the new evaluation.
    """
    from herd_robosuite.learning.policies import load_policy, save_policy

    path = shipped_expert(scene, target)
    if path is None:
        raise FileNotFoundError(f"scene {scene!r} has no shipped expert for target {target!r}")
    env = HandTaskFactory(scene=scene, robot=HAND, target=target)()
    try:
        idle = env.idle_parts()
    finally:
        env.close()
    policy = load_policy(path)
    if idle.is_neutral(policy):
        return json.loads((path.parent / "expert.json").read_text())["evaluation"]
    idle.neutralise(policy)
    candidate = path.with_name("policy.neutralised.safetensors")  # the shipped file stays until it is proven
    save_policy(policy, candidate, extra=getattr(policy, "saved_extra", {}))
    meta_path = path.parent / "expert.json"
    meta = json.loads(meta_path.read_text())
    try:
        evaluation = evaluate(scene, str(candidate), target=target, episodes=episodes, workers=workers)
        before = meta.get("evaluation", {}).get("success", 0.0)
        if evaluation["success"] < before:
            raise ValueError(f"{scene}/{target}: the neutralised expert succeeds {evaluation['success']:.2f} on the "
                             f"hand against {before:.2f}; its idle parts are not idle there, so it was not re-shipped")
        os.replace(candidate, path)
    finally:
        if candidate.exists():
            candidate.unlink()
    evaluation["policy"] = path.name  # the file beside expert.json
    meta.setdefault("revisions", []).append({
        "event": "neutralised the weights of the hand's idle parts (herd_robosuite.learning.idle)",
        "command": command, "idle": idle.to_dict(), "evaluation_before": meta.get("evaluation")})
    meta["evaluation"] = evaluation
    write_json(meta_path, meta)
    return evaluation


def ship_expert(run_dir: str, scene: str, command: str, evaluation: dict, summary: dict) -> Path:
    """Copy a finished run's policy, log and curve into the package as ``scene``'s expert for its target."""
    run = Path(run_dir)
    out = expert_dir(scene, summary["target"])
    out.mkdir(parents=True, exist_ok=True)
    for name in ("policy.safetensors", "progress.csv", "learning_curve.png"):
        if (run / name).is_file():
            shutil.copy2(run / name, out / name)
    meta = {"scene": scene, "command": command, "seed": summary.get("seed"), "iterations": summary.get("iterations"),
            "wall_time_s": summary.get("wall_time_s"), "curriculum": summary.get("curriculum"),
            "target": summary.get("target"), "evaluation": evaluation}
    write_json(out / "expert.json", meta)
    return out
