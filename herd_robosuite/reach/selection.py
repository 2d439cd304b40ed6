"""Picking a training run's policy on validation goals.

A PPO policy wanders from one checkpoint to the next, even late in a run with a
decaying learning rate: over the last 600 k of their 2 M steps, the checkpoints
(200 k steps apart) of three Kinova runs scored between 4.0 and 5.7 cm on the
Table I goals. So the policy a run
ships is its best checkpoint on *validation* goals, whose seeds never overlap
the Table I goals, the way SB3's ``EvalCallback`` keeps a best model on a
separate evaluation environment. ``select_best`` scores every checkpoint and
the final policy, writes the scores to ``selection.json`` and copies the winner
to ``best_policy.safetensors`` (atomically), with the selection and the run's
training summary added to its metadata.
"""
from __future__ import annotations

import json
from pathlib import Path

from tqdm.auto import tqdm

from herd_robosuite.reach.evaluation import EVAL_SEED, evaluate, evaluate_tracking
from herd_robosuite.reach.policy_io import ReachPolicy, copy_policy_file, read_policy_file
from herd_robosuite.reach.shield import ShieldConfig
from herd_robosuite.tasks.reach.env import MOVING_TASKS

VALIDATION_SEED = 10_000_000  # validation episode i uses seed VALIDATION_SEED + i
TABLE_I_GOALS = 100  # episodes of the Table I evaluation, whose seeds validation must avoid


def candidates(run_dir: Path) -> list[Path]:
    """The run's checkpoints in step order, then its final policy (if written).

    A folder trained into twice keeps the first run's later checkpoints; only
    files of the latest run (the final policy's ``run_id``, or the newest
    checkpoint's if the run stopped early) are candidates.
    """
    found = sorted((run_dir / "checkpoints").glob("step_*.safetensors"))
    final = run_dir / "policy.safetensors"
    files = found + ([final] if final.is_file() else [])
    if not files:
        return []
    latest = final if final.is_file() else max(found, key=lambda f: f.stat().st_mtime)
    run_id = read_policy_file(latest)[0].get("run_id")
    return [f for f in files if read_policy_file(f)[0].get("run_id") == run_id]


def select_best(run_dir: str | Path, n_goals: int = 300, seed: int = VALIDATION_SEED,
                shield: ShieldConfig | None = ShieldConfig(), progress: bool = False) -> dict:
    """Score each candidate of ``run_dir`` on ``n_goals`` validation goals; keep the best.

    The score (lower is better) is the mean final target error for goals that
    stay put, and for sub-task-2 (``arc``) runs the mean tracking error of
    ``evaluate_tracking`` over ``n_goals // 10`` arcs (each a whole follow
    episode), following through ``shield`` as ``herd reach follow`` does by
    default; the mean minimum clearance is recorded beside it.
    """
    run_dir = Path(run_dir)
    if n_goals < 1:
        raise ValueError(f"n_goals must be >= 1, got {n_goals}")
    if seed < EVAL_SEED + TABLE_I_GOALS and EVAL_SEED < seed + n_goals:
        raise ValueError(
            f"validation seeds {seed}..{seed + n_goals - 1} overlap the Table I goals "
            f"({EVAL_SEED}..{EVAL_SEED + TABLE_I_GOALS - 1}); choose another --seed"
        )
    files = candidates(run_dir)
    if not files:
        raise FileNotFoundError(f"{run_dir} has no checkpoints/step_*.safetensors and no policy.safetensors")
    scores = []
    for path in tqdm(files, desc="validating", disable=not progress):
        policy = ReachPolicy(path)
        if policy.meta["env"]["task"] in MOVING_TASKS:
            result = evaluate_tracking(policy, n_paths=max(1, n_goals // 10), seed=seed, shield=shield)
            metric = "mean_tracking_error_cm"
        else:
            result = evaluate(policy, n_goals=n_goals, seed=seed, task=policy.meta["env"]["task"])
            metric = "mean_target_error_cm"
        scores.append(dict({"policy": str(path), "steps": policy.meta.get("steps"), "metric": metric,
                            "score": result[metric]},
                           **{k: v for k, v in result.items() if k.startswith(("mean_", "paths_"))}))
    best = min(scores, key=lambda s: s["score"])
    target = run_dir / "best_policy.safetensors"
    chosen = {"validation_goals": n_goals, "validation_seed": seed, "best": best,
              "shield": None if shield is None else shield.as_dict()}
    provenance = {"selection": chosen}
    summary = run_dir / "summary.json"
    if summary.is_file():  # the run's own figures travel with the checkpoint picked from it
        provenance["training"] = json.loads(summary.read_text())
    copy_policy_file(best["policy"], target, provenance)
    selection = dict(chosen, best_policy=str(target), candidates=scores)
    (run_dir / "selection.json").write_text(json.dumps(selection, indent=2))
    return selection
