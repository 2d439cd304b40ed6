"""The reach paper's comparisons, run at a stated budget (``herd reach compare``).

The paper (§III, Fig. 3, 4 and 7) claims:

- **algorithms** (Fig. 3a): on stationary goals TD3 and PPO do best, SAC and
  DDPG next; off-policy methods converge fast, on-policy ones slower but nearly
  monotonically;
- **copy** (Fig. 3b): continuing the sub-task-1 policy on arcs (experience copy)
  gives PPO 26 % more reward than training on arcs directly; for TD3 the gain
  vanishes;
- **observation** (Fig. 7): (cos, sin) of the angles and the distances d_T, d_O
  in the observation improve performance;
- **sweep** (Fig. 7, judged as the paper does on the target error and the
  obstacle distance): the optimal reward constants of Table II are the best of
  their sweeps, and keep the arm farther from the obstacle than the estimated
  ones at about the same target error. Each swept constant is tried at half and
  at twice its optimal value, the others held at theirs (c4 and d_ref the paper
  chose by hand, unswept); the estimated constants are one more setting.

Each comparison is a list of runs (:func:`plan`), one per (algorithm or variant,
seed). :func:`run_comparison` trains the runs that have no row yet, one at a time,
and appends each run's row to ``<results>/<comparison>.json`` as soon as it is
measured, with its learning curve beside it (``curves/<name>.csv``). A stopped
comparison resumes where it stopped: finished rows are kept, a run cut short
starts again. The policies of experience copy's sub-task-1 stages are kept with
the results too, so that the arc run continuing one can start on another
machine. The budget is written into the results, and a comparison refuses to
mix rows of two budgets.

A row holds Table I's measure (the final fingertip-to-target error over 100 fixed
goals, mean action), the deterministic policy's episode reward on 10 fixed
episodes (the paper's reward with Table II's constants, whatever the run trained
on, so that the sweep's rows compare; never the training reward's floored one), the
steps, and the wall time. On arcs the tracking error (the distance averaged over
every step) is the measure that matters, and is recorded beside it.
"""
from __future__ import annotations

import contextlib
import csv
import fcntl
import json
import os
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from herd_robosuite.learning.serialization import write_json
from herd_robosuite.reach.algorithms import ALGORITHMS, ON_POLICY

COMPARISONS = ("algorithms", "copy", "observation", "sweep")
ALGORITHM_ORDER = ("ppo", "td3", "sac", "ddpg", "a2c", "trpo")  # the paper's ranking first
COPY_ALGORITHMS = ("ppo", "td3")
#: the observation variants of Fig. 7: label -> ObservationConfig switches
OBSERVATION_VARIANTS = {
    "paper: cos/sin, d_T, d_O": {},
    "without d_T, d_O": {"distances": False},
    "raw angles": {"cos_sin": False},
}
#: Fig. 7's sweep: the Table II constants tried, each at these multiples of the paper's value
SWEPT_CONSTANTS = ("c1", "c2", "c3", "delta", "p")
SWEEP_FACTORS = (0.5, 2.0)
TABLE_I_GOALS = 100
REWARD_EPISODES = 10
TRACE_GOALS = 4  # Fig. 4: the fingertip's distance to the same goals, step by step
CURVE_POINTS = 100


@dataclass(frozen=True)
class Budget:
    """What one comparison spends, recorded with its results.

    :param steps: environment steps of each run (on arcs, in ``copy``: of the arc
        stage; the two sub-task-1 stages before it get ``steps // 2`` each).
    :param seeds: seeds of the on-policy methods (PPO, A2C, TRPO).
    :param off_policy_seeds: seeds of TD3, SAC and DDPG, which run several times slower.
    :param learning_starts: random-action steps before an off-policy method learns (Table IV: 25,000).
    """

    steps: int = 1_000_000
    seeds: tuple[int, ...] = (0, 1, 2)
    off_policy_seeds: tuple[int, ...] = (0,)
    learning_starts: int = 25_000

    def __post_init__(self):
        if self.steps < 1000:
            raise ValueError(f"a comparison run needs at least 1000 steps, got {self.steps}")
        if not self.seeds or not self.off_policy_seeds:
            raise ValueError("give at least one seed for the on-policy and one for the off-policy methods")

    def seeds_of(self, algo: str) -> tuple[int, ...]:
        return self.seeds if algo in ON_POLICY else self.off_policy_seeds

    def as_dict(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class RunSpec:
    """One training run of a comparison.

    :param name: the run's folder and its row's key.
    :param label: the curve or bar it belongs to.
    :param continues: the run whose policy this one starts from (experience copy), or None.
    :param stage: True for a sub-task-1 stage of ``copy``: trained for the run that continues it,
        measured but not itself a curve of the comparison.
    :param traces: also record the fingertip's distance at every step on Fig. 4's goals.
    """

    name: str
    label: str
    algo: str
    seed: int
    task: str
    steps: int
    observation: dict = field(default_factory=dict)
    reward: dict = field(default_factory=dict)
    continues: str | None = None
    stage: bool = False
    traces: bool = False

    def train_config(self, robot: str, budget: Budget, run_dir: Path, init_policy: str | None):
        from herd_robosuite.reach.training import TrainConfig
        from herd_robosuite.tasks.reach.env import ObservationConfig
        from herd_robosuite.tasks.reach.reward import RewardConfig

        overrides = {} if self.algo in ON_POLICY else {"learning_starts": min(budget.learning_starts, self.steps // 10)}
        return TrainConfig(robot=robot, algo=self.algo, seed=self.seed, total_steps=self.steps, task=self.task,
                           observation=ObservationConfig(**self.observation), reward=RewardConfig(**self.reward),
                           overrides=overrides,
                           out_dir=str(run_dir), init_policy=init_policy, random_steps=0, progress=False,
                           checkpoint_every=self.steps + 1)  # the comparison keeps the final policy only


def plan(comparison: str, budget: Budget) -> list[RunSpec]:
    """The runs of ``comparison``, seed 0 of every curve first, so that a partial comparison already compares."""
    if comparison not in COMPARISONS:
        raise ValueError(f"unknown comparison {comparison!r}; expected one of {COMPARISONS}")
    runs: list[RunSpec] = []
    if comparison == "algorithms":
        for rank in range(max(len(budget.seeds), len(budget.off_policy_seeds))):
            for algo in ALGORITHM_ORDER:
                seeds = budget.seeds_of(algo)
                if rank < len(seeds):
                    runs.append(RunSpec(f"{algo}_seed{seeds[rank]}", algo, algo, seeds[rank], "stationary",
                                        budget.steps, traces=rank == 0))
    elif comparison == "copy":
        half = budget.steps // 2
        for rank in range(max(len(budget.seeds), len(budget.off_policy_seeds))):
            for algo in COPY_ALGORITHMS:
                seeds = budget.seeds_of(algo)
                if rank >= len(seeds):
                    continue
                seed = seeds[rank]
                plane = RunSpec(f"{algo}_seed{seed}_plane", f"{algo} sub-task 1 (plane)", algo, seed, "plane", half,
                                stage=True)
                stationary = RunSpec(f"{algo}_seed{seed}_stationary", f"{algo} sub-task 1 (3-D goals)", algo, seed,
                                     "stationary", half, continues=plane.name, stage=True)
                runs += [plane, stationary,
                         RunSpec(f"{algo}_seed{seed}_arc_copy", f"{algo} experience copy", algo, seed, "arc",
                                 budget.steps, continues=stationary.name),
                         RunSpec(f"{algo}_seed{seed}_arc_direct", f"{algo} direct", algo, seed, "arc", budget.steps)]
    elif comparison == "observation":
        for seed in budget.seeds:
            for i, (label, switches) in enumerate(OBSERVATION_VARIANTS.items()):
                runs.append(RunSpec(f"ppo_seed{seed}_obs{i}", label, "ppo", seed, "stationary", budget.steps,
                                    observation=dict(switches)))
    else:
        for seed in budget.seeds:
            for key, (label, constants) in sweep_variants().items():
                runs.append(RunSpec(f"ppo_seed{seed}_{key}", label, "ppo", seed, "stationary", budget.steps,
                                    reward=constants))
    return runs


def sweep_variants() -> dict[str, tuple[str, dict]]:
    """Fig. 7's one-at-a-time sweep: run key -> (label, the RewardConfig constants it changes).

    The paper's optimal constants first, then its estimated ones (Table II's two
    columns), then each of ``SWEPT_CONSTANTS`` at ``SWEEP_FACTORS`` times its
    optimal value, the others left at theirs.
    """
    from herd_robosuite.tasks.reach.reward import ESTIMATED_CONSTANTS, RewardConfig

    paper = RewardConfig()
    variants = {"paper": ("paper: Table II optimal", {}),
                "estimated": ("paper: Table II estimated", dict(ESTIMATED_CONSTANTS))}
    for name in SWEPT_CONSTANTS:
        for factor in SWEEP_FACTORS:
            value = getattr(paper, name) * factor
            variants[f"{name}x{factor:g}"] = (f"{name} = {value:g}", {name: value})
    return variants


# ----------------------------------------------------------------- results file
def results_path(results_dir: Path, comparison: str) -> Path:
    return Path(results_dir) / f"{comparison}.json"


def read_results(results_dir: Path, comparison: str) -> dict | None:
    """The comparison's results so far, or None; a damaged file is an error, never half-read."""
    path = results_path(results_dir, comparison)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not a comparison results file ({err}); move it away to start again") from None
    if not isinstance(data, dict) or not isinstance(data.get("rows"), list) or "budget" not in data:
        raise ValueError(f"{path} is not a comparison results file (no rows and budget); move it away to start again")
    return data


@contextlib.contextmanager
def _locked(results_dir: Path, comparison: str):
    """Hold the comparison's lock while its results are read and rewritten, so that two
    processes sharing a comparison (``only=``) never drop each other's rows."""
    lock = Path(results_dir) / f"{comparison}.json.lock"
    lock.parent.mkdir(parents=True, exist_ok=True)
    with lock.open("w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _start_results(results_dir: Path, comparison: str, robot: str, budget: Budget) -> dict:
    data = read_results(results_dir, comparison)
    if data is None:
        data = {"comparison": comparison, "robot": robot, "budget": budget.as_dict(), "machine": _machine(),
                "rows": []}
        write_json(results_path(results_dir, comparison), data, indent=1)
    elif data["budget"] != budget.as_dict() or data.get("robot") != robot:
        raise ValueError(f"{results_path(results_dir, comparison)} holds rows of robot {data.get('robot')!r} at "
                         f"budget {data['budget']}; this run asks for {robot!r} at {budget.as_dict()}. Results of "
                         "two budgets do not compare: give another --results folder")
    return data


def _machine() -> dict:
    import platform

    return {"cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
            "processor": platform.processor() or platform.machine(), "python": platform.python_version()}


# ----------------------------------------------------------------- running
def run_comparison(comparison: str, robot: str = "arm5", budget: Budget | None = None, *,
                   runs_dir: str | Path = "runs/reach/compare", results_dir: str | Path = "benchmarks/results/reach_compare",
                   only: str | tuple[str, ...] | None = None, progress: bool = True) -> dict:
    """Train and measure every run of ``comparison`` that has no row yet; return the results.

    :param only: run just the runs whose name contains this, or one of these (e.g. ``("td3", "sac")``),
        so that two processes can share a comparison's runs; each row is added under a lock.
    """
    from tqdm.auto import tqdm

    budget = budget or Budget()
    runs_dir, results_dir = Path(runs_dir) / comparison, Path(results_dir)
    with _locked(results_dir, comparison):
        data = _start_results(results_dir, comparison, robot, budget)
    only = (only,) if isinstance(only, str) else only
    todo = [spec for spec in plan(comparison, budget) if only is None or any(part in spec.name for part in only)]
    done = {row["name"] for row in data["rows"]}
    bar = tqdm(total=len(todo), initial=sum(s.name in done for s in todo), unit="run", desc=comparison,
               disable=not progress, dynamic_ncols=True)
    for spec in todo:
        if spec.name in done:
            continue
        bar.set_postfix_str(spec.name)
        row = _train_and_measure(spec, robot, budget, runs_dir, results_dir / "curves" / comparison)
        with _locked(results_dir, comparison):  # another process may have added rows meanwhile
            data = read_results(results_dir, comparison)
            data["rows"] = [r for r in data["rows"] if r["name"] != spec.name] + [row]
            write_json(results_path(results_dir, comparison), data, indent=1)
        done.add(spec.name)
        bar.update(1)
    bar.close()
    return data


def _train_and_measure(spec: RunSpec, robot: str, budget: Budget, runs_dir: Path, curves_dir: Path) -> dict:
    from herd_robosuite.reach.training import train

    run_dir = runs_dir / spec.name
    init_policy = None
    if spec.continues is not None:
        init_policy = _stage_policy(runs_dir, curves_dir, spec.continues)
        if init_policy is None:
            raise FileNotFoundError(f"{spec.name} continues {spec.continues}, whose policy is neither in "
                                    f"{runs_dir / spec.continues} nor kept in {curves_dir}; move its row out of the "
                                    "results to train it again")
    summary = train(spec.train_config(robot, budget, run_dir, None if init_policy is None else str(init_policy)))
    curves_dir.mkdir(parents=True, exist_ok=True)
    if spec.stage:  # kept with the results, so that the run continuing it can start on another machine
        shutil.copy2(run_dir / "policy.safetensors", curves_dir / f"{spec.name}.safetensors")
    row = measure(spec, run_dir / "policy.safetensors")
    row.update(steps=summary["steps"], wall_s=summary["wall_time_s"],
               training_steps_per_s=summary["training_steps_per_s"], stopped_early=summary["stopped_by_time_budget"])
    curve = learning_curve(run_dir)
    write_curve(curves_dir / f"{spec.name}.csv", curve)
    row["final_training_return"] = round(float(curve[-1][2]), 2) if len(curve) else None
    if spec.traces:
        write_traces(curves_dir / f"{spec.name}_traces.csv", run_dir / "policy.safetensors")
    return row


def _stage_policy(runs_dir: Path, curves_dir: Path, name: str) -> Path | None:
    """The policy of stage ``name``: from its run folder, or the copy kept with the results."""
    for path in (runs_dir / name / "policy.safetensors", curves_dir / f"{name}.safetensors"):
        if path.is_file():
            return path
    return None


def measure(spec: RunSpec, policy_path: Path) -> dict:
    """Table I's error over 100 fixed goals, and the deterministic policy's reward on fixed episodes.

    The reward is the paper's (Table II's constants) for every run, so that a run
    trained on swept constants is scored on the same scale as the others.
    """
    from herd_robosuite.reach.evaluation import evaluate, mean_return
    from herd_robosuite.reach.policy_io import ReachPolicy
    from herd_robosuite.tasks.reach.reward import RewardConfig

    policy = ReachPolicy(policy_path)
    table = evaluate(policy, n_goals=TABLE_I_GOALS, task=spec.task)
    reward = mean_return(policy, n_episodes=REWARD_EPISODES, task=spec.task, reward=RewardConfig())
    return {"name": spec.name, "label": spec.label, "algo": spec.algo, "seed": spec.seed, "task": spec.task,
            "stage": spec.stage, "continues": spec.continues, "observation": spec.observation,
            "reward_constants": spec.reward,
            "mean_target_error_cm": table["mean_target_error_cm"],
            "mean_tracking_error_cm": table["mean_tracking_error_cm"],
            "mean_min_clearance_cm": table["mean_min_clearance_cm"],
            "episodes_penetrating_obstacle": table["episodes_penetrating_obstacle"],
            "reward": round(float(reward), 2), "finished_at": time.strftime("%Y-%m-%d %H:%M:%S")}


# ----------------------------------------------------------------- curves and traces
def learning_curve(run_dir: Path, points: int = CURVE_POINTS) -> list[tuple[float, float, float]]:
    """(environment steps, wall seconds, mean training episode return), binned over the run's episodes.

    Read from the run's monitor files (one per environment), episodes in the order they ended.
    """
    episodes = []
    for monitor in sorted((Path(run_dir) / "monitor").glob("*.monitor.csv")):
        with monitor.open() as handle:
            next(handle)  # the monitor's JSON header
            episodes += [(float(r["t"]), float(r["r"]), int(r["l"])) for r in csv.DictReader(handle)]
    if not episodes:
        return []
    episodes.sort()
    wall = np.array([e[0] for e in episodes])
    reward = np.array([e[1] for e in episodes])
    steps = np.cumsum([e[2] for e in episodes])
    edges = np.linspace(0, len(episodes), min(points, len(episodes)) + 1).astype(int)
    return [(float(steps[b - 1]), float(wall[b - 1]), float(reward[a:b].mean())) for a, b in zip(edges[:-1], edges[1:])]


def write_curve(path: Path, curve) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["steps", "wall_s", "mean_return"])
        writer.writerows([[int(s), round(w, 1), round(r, 3)] for s, w, r in curve])
    os.replace(tmp, path)


def read_curve(path: Path) -> np.ndarray:
    with Path(path).open() as handle:
        rows = list(csv.DictReader(handle))
    return np.array([[float(r["steps"]), float(r["wall_s"]), float(r["mean_return"])] for r in rows]).reshape(-1, 3)


def write_traces(path: Path, policy_path: Path, goals: int = TRACE_GOALS) -> None:
    """Fig. 4: the fingertip's distance to the target at every step, on the first ``goals`` Table I goals."""
    from herd_robosuite.reach.evaluation import EVAL_SEED
    from herd_robosuite.reach.policy_io import ReachPolicy

    policy = ReachPolicy(policy_path)
    env = policy.make_env(task="stationary")
    rows = []
    for goal in range(goals):
        obs, _ = env.reset(seed=EVAL_SEED + goal)
        done, step = False, 0
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.act(obs))
            rows.append([goal, step, round(100 * float(info["target_distance"]), 3)])
            step, done = step + 1, terminated or truncated
    env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["goal", "step", "target_distance_cm"])
        writer.writerows(rows)


# ----------------------------------------------------------------- speed
SPEED_STEPS = 20_000
OFF_POLICY_SPEED_START = 1000  # the off-policy methods' learning_starts while their speed is measured


def measure_speed(robot: str = "arm5", steps: int = SPEED_STEPS, algorithms=tuple(ALGORITHMS), *,
                  runs_dir: str | Path = "runs/reach/compare/speed", progress: bool = True) -> dict:
    """Training steps/s of each algorithm on this machine, one process, the comparison's settings.

    The off-policy methods learn from their 1000th step here (the comparison waits
    ``learning_starts``), so the figure is their learning rate, not their warm-up's.
    """
    from tqdm.auto import tqdm

    from herd_robosuite.reach.training import TrainConfig, train

    if steps <= OFF_POLICY_SPEED_START:
        raise ValueError(f"measuring speed needs more than {OFF_POLICY_SPEED_START} steps (the off-policy methods "
                         f"only learn after those), got {steps}")
    rows = {}
    for algo in tqdm(list(algorithms), desc="steps/s", unit="algorithm", disable=not progress):
        overrides = {} if algo in ON_POLICY else {"learning_starts": OFF_POLICY_SPEED_START}
        summary = train(TrainConfig(robot=robot, algo=algo, total_steps=steps, overrides=overrides, progress=False,
                                    out_dir=str(Path(runs_dir) / algo), checkpoint_every=steps + 1))
        rows[algo] = {"training_steps_per_s": summary["training_steps_per_s"],
                      "random_action_steps_per_s": summary["random_action_steps_per_s"],
                      "n_envs": summary["n_envs"]}
    return {"robot": robot, "steps": steps, "machine": _machine(), "algorithms": rows}
