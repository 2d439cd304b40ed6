"""Hand-to-robot evolution: the expert carried along a path of robots to the target (``herd evolve``).

The algorithm (HERD Algorithm 1 with supplementary D; Table 3's values are the
``paper`` preset). State: the robot ``alpha`` in [0, 1]^D (0: the hand, 1: the
target robot), the policy, the sample range ``r``. One round at ``alpha``:

1. **Optimise near alpha.** ``episodes`` (12) episodes on the robot ``alpha``
   itself, all from the demonstration's initial state, measure the policy's success
   there (``gate_robots="alpha"``, the default). If it reaches ``q`` (0.667, Table
   3's two thirds: 8 of 12 episodes; rates are compared to three decimals) the
   round's policy optimisation is over and ``r`` shrinks by ``range_shrink``
   (0.995). Otherwise ``episodes`` more episodes run on robots drawn ahead of
   ``alpha`` toward the goal within ``r`` (:func:`herd_robosuite.evolution.deps.neighbours`;
   ``r`` starts at 0.03 per parameter, one ``linf`` step of Table 3's xi, so the
   drawn robots lie between ``alpha`` and the next robot), and one NPG step is
   taken on both sets (the robot itself is the neighbourhood's
   nearest point, so its episodes are training data too, paid once); then the
   robot is measured again. The first measurement of a round is the probe of the
   new robot; a policy that passes it is not updated. With
   ``gate_robots="neighbourhood"`` (every run before the option) one batch on the
   drawn robots both decides and trains: the gate then asks for success up to
   ``r`` ahead, three linf steps at the start, where the policy has not yet trained.
2. **Jacobian** (``deps``). ``jacobian_samples`` (72) episodes on robots drawn the
   same way (the passing measurement's episodes are the first of them, at offset
   zero, so no episode is paid twice), and the least-squares slope of episode *success* (0/1) against
   their offsets from ``alpha`` (:func:`herd_robosuite.evolution.deps.fit_jacobian`).
   Success, not return: the task's reward is the at-goal flag and episodes end on
   success, so a return measures the same thing with more noise.
   With ``jacobian="on-failure"`` (cheaper, its own rows in the results) it is
   only estimated in rounds whose probe failed; other rounds keep the last
   direction. ``jacobian_design="coordinate"`` (an option; a resumed run may switch
   it, ``state.jacobian_designs`` records from which round) replaces the draws by one
   robot per parameter, that parameter alone advanced by the draw range: with the
   episodes on alpha, the least squares is then each parameter's finite difference,
   D + 1 mean-action episodes in place of 72. Why: on the Sawyer's fade (alpha mean
   0.755) the kept policy's mean action failed when ``mf_shape`` or ``lf_shape``
   alone advanced by 0.003 and ``rf_shape`` by 0.01, where all but one other
   parameter held at 0.003 and 34 of 40 at 0.01
   (``benchmarks/exploration_probe.py --advance``), while 72 random draws within r
   saw 1-3 successes and fitted noise. What it did there, under the step control:
   36-39 of 41 episodes succeeded in each of 15 Jacobians, the path held those three
   back, and the distance to the goal fell by 0.061 in 172,963 steps, where random
   draws had moved it 0.004 in 175,883 (README, Evolution). ``jacobian_actions`` says whether its episodes sample actions, as
   the gate does by default, or take the policy's mean (below).
3. **Direction**: ``J/|J| + lam * (goal - alpha)/|goal - alpha|`` (lam = 1), every
   coordinate toward its goal value only (:func:`herd_robosuite.evolution.deps.direction`).
   ``linear`` (REvolveR) uses the straight line: one scalar progress for all.
4. **Step** ``alpha += xi * d/|d|`` with xi = 0.03, ``|.|`` the step metric:
   ``l2`` (default: a step of length xi in [0, 1]^D, 211 rounds along the line
   for D = 40) or ``linf`` (every parameter of the line advances by xi, 34 rounds).
   Within one step of the goal the step lands on it.
   **Step control** (``min_step``; off by default, Table 3's fixed xi), the step-length
   rule of numerical continuation. A step whose new robot fails its measurement is
   taken back: the robot goes to half that step from the last robot passed (along the
   same direction), with the policy as it stood there, no NPG step taken (a ``reject``
   batch). Only a robot a ``min_step`` step away is trained on, as Table 3 trains on
   every one. After a round whose probe passed, the next step is twice the last, back
   up to xi; after one that trained, half of it (never below ``min_step``). Robots
   ahead, for NPG and the Jacobian, are drawn within r or that last step per
   parameter, the smaller. Each round's step is in the path (``step``); a resumed run
   may switch the control, and ``state.min_steps`` records from which round (a run
   resumed in a round it was training in takes that round's step back, with the
   round's best-measured policy).
   Why: on the Sawyer's shapes' contact fade (version 2 of the robots, alpha mean
   0.74) the kept policy's mean action succeeded on 92 % of the robots drawn within
   0.001 per parameter ahead and on none within 0.0047, where a step of 0.03 lands;
   rounds there cost 30,000-90,000 steps, and in round 168 the policy scored 0 on the
   new robot for 33 batches. What it did there: with ``min_step`` 0.00375 it
   advanced one fixed step's length of path for 175,883 steps, 2-6x a fixed round
   (README, Evolution): robots an eighth of a step away still needed relearning.
5. **At the goal**, batches on the target robot itself, an NPG step whenever the
   batch falls short of ``goal_success`` (0.8); once one reaches it, the
   deterministic policy is evaluated there (``eval_episodes``), and the run ends
   only when that evaluation reaches 0.8 too. It is never taken from an earlier probe.

**A policy that collapses is restored** (``collapse_patience``, 3). One NPG step on a
12-episode batch can undo a policy: on the way to the Sawyer at alpha 0.88 the probe
scored 0.25, and after the first step every episode on alpha and ahead of it scored
0 with return 0, for 30 batches, where a 0/1 reward leaves NPG nothing to follow.
Within a round, and at the goal, the best-measured policy (its value baseline and
optimiser with it) is kept; after ``collapse_patience`` batches in a row with no
success on alpha and none ahead, while that policy had succeeded there, it is put
back instead of taking another step (a ``restore`` batch). Not for ``scratch`` at
the goal, whose curriculum moves the episodes' start, so batches do not compare. The next steps draw other episodes, so they do
not repeat the step that failed. Nothing changes until it acts, so a resumed run may
switch it; a checkpoint without a kept policy, or one continued on other robots
(``--accept-morph-change``), keeps the next one it measures.

**What passes a threshold** (``gate``). ``sampled`` (the default): the success
of sampled episodes, actions drawn from the policy's Gaussian. Those are
episodes NPG can learn from, so nothing is paid twice. ``mean`` (an option
with its own rows in the results): the policy's mean action on the same 12
robots decides, the policy as it is deployed, and the Jacobian's signal is
deterministic too (72 episodes whose success varies with the robot alone, not
with the action noise). A measurement that fails is followed by sampled episodes
on the drawn robots for NPG, and the deterministic episodes are never training data. At the goal, the deterministic evaluation is
the test, then a sampled batch when it fails.

**The Jacobian's actions** (``jacobian_actions``, the gate's by default). At the
straight line's cliff on the Sawyer (version 2 of the robots, alpha 0.754, the
little finger's contacts fading), three mean-action Jacobians of 72 episodes put
``lf_shape`` first or second among the steepest falls and held it back; of three
sampled ones, one did (``benchmarks/exploration_probe.py --jacobian``; README,
Evolution). The mean gate itself starves NPG: it trains only once the mean
fails, and in a ``deps`` run under it (Sawyer, on-failure) the sampled success on
the robots ahead had fallen to 0-17 % by round 50, where the sampled gate's
probes scored 0.6-0.8 at the same rounds. ``jacobian_actions="mean"`` under the
sampled gate keeps the sampled gate's training and takes the mean action's
Jacobian: 1 episode on alpha and ``jacobian_samples - 1`` ahead, none of them the
measurement's.

**Exploration of a carried policy** (``exploration_scale``, 1 by default: the
expert's own std). The expert's noise was set to learn the grasp from nothing;
carried to where the hand's contacts thin, the same noise breaks grasps the
policy's mean holds, and the sampled gate then measures the noise. At alpha
0.754 of the Sawyer line (version 2 of the robots), the policy that passed it
succeeded in 9 of 24 sampled episodes at its own std, 21 at half of it and 23 at
a quarter, and its mean action succeeded (``benchmarks/exploration_probe.py``);
a policy at 0.4 passes 8 of 12 about once in 17 measurements, so rounds passed
on luck and the policy's success along the path fell to what luck carried. The
factor shifts the carried policy's log-std once, at the start; NPG trains it
from there. A resumed run may change it: the policy's log-std (and the kept
policy's) shifts by the log of the new factor over the last, and
``state.exploration_scales`` records from which round. On the Sawyer's fade (alpha
mean 0.765, after the coordinate Jacobian's 17 rounds) the kept policy at std
0.125 (the expert's halved) succeeded in 10 of 24 sampled episodes, at half of it
in 19 and at a quarter in 23, its mean action on every one.

**Inputs the hand never moved** (``hold_new_inputs``, on by default): the arm's
and the synchronised joints' readings are constant on the hand, so the carried
policy learned without them. While it trains along the path their first-layer
weights stay at zero, as on the hand; trained, they fit chance correlations with
a batch's few successes and, as the arm moves, swing the elbow and wrist (one
NPG step undid the expert at alpha = 0.15).

Baselines run in the same loop, with the same thresholds and the same NPG:
``finetune`` starts at the goal with the expert; ``scratch`` starts at the goal
with a fresh policy and the expert's reverse curriculum along the
demonstration (step 5's batches start where the curriculum says; the goal test
applies once it starts them at the initial state). Every episode counts in
``steps``: probes, Jacobian rollouts, training and evaluations. A run stops at
``max_steps`` with its success on the target robot evaluated there; resumed
with a larger ``max_steps``, a capped run goes on from where it stopped.

Every episode runs on a sampler worker whose one environment is moved between
robots in place (``HandTaskEnv.set_alpha``, about a millisecond); nothing is
recompiled. After every batch, an atomic checkpoint holds alpha, the sample
range, the counters, the policy, the value baseline and its optimiser, and the
curriculum. Every random draw derives from (seed, batch number), so a resumed
run follows the same path as an uninterrupted one.
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import torch

from herd_robosuite.evolution import deps
from herd_robosuite.evolution.path_file import write_path
from herd_robosuite.learning.baseline import ValueBaseline
from herd_robosuite.learning.curriculum import ReverseCurriculum
from herd_robosuite.learning.hand_task import HERD, HandTaskFactory
from herd_robosuite.learning.idle import IdleParts
from herd_robosuite.learning.logging_utils import CsvLog, ScalarLog
from herd_robosuite.learning.npg import NPG
from herd_robosuite.learning.policies import GaussianMLPPolicy, load_policy, save_policy
from herd_robosuite.learning.sampler import Sampler
from herd_robosuite.learning.serialization import read_tensors, write_json, write_tensors
from herd_robosuite.learning.train import _call_seed, batch_summary, learner_state, npg_step, restore_learner
from herd_robosuite.models.morph import MORPH_VERSION

METHODS = ("deps", "linear", "finetune", "scratch")
STARTS_AT_GOAL = ("finetune", "scratch")  # the baselines: no path, only step 5 on the target robot
JACOBIAN_MODES = ("every-round", "on-failure")
JACOBIAN_DESIGNS = ("random", "coordinate")
GATES = ("sampled", "mean")
GATE_ROBOTS = ("alpha", "neighbourhood")
PHASES = ("path", "goal", "done", "capped")
CHECKPOINT = "evolution.safetensors"
POLICY = "policy.safetensors"
PROGRESS = "progress.csv"
PATH = "path.csv"
SUMMARY = "evolution.json"
# The columns of progress.csv, one row per batch; a value a batch does not have is left empty.
PROGRESS_FIELDS = ("iteration", "kind", "phase", "round", "episodes", "steps", "steps_total", "return_mean",
                   "return_std", "return_min", "return_max", "length_mean", "success_rate", "distance",
                   "sample_range", "train_success", "jacobian_success", "jacobian_norm", "evaluation",
                   "curriculum_index", "kl", "grad_norm", "mean_std", "wall_s")


@dataclass
class EvolveConfig:
    """One evolution run. Defaults are the ``default`` preset (:data:`PRESETS`).

    :param scene: embedded scene or DexYCB folder (None: the default scene).
    :param target: ``"sawyer"`` or ``"jaco"``.
    :param method: ``deps``, ``linear``, ``finetune`` or ``scratch`` (module docstring).
    :param step: xi, the evolution step (Table 3: 0.03), in ``step_metric``.
    :param step_metric: ``"l2"`` or ``"linf"`` (:mod:`herd_robosuite.evolution.deps`).
    :param min_step: the smallest step of the step control (module docstring, step 4), in
        ``step_metric``; None: every step is ``step`` (Table 3).
    :param jacobian_samples: n, robots per Jacobian (Table 3: 72).
    :param jacobian: ``"every-round"`` or ``"on-failure"`` (only after a failed probe).
    :param jacobian_design: the Jacobian's robots: ``"random"`` (``jacobian_samples`` drawn within the
        draw range, Table 3) or ``"coordinate"`` (one per parameter not at its goal, it alone advanced by the
        draw range; ``jacobian_samples`` unused; module docstring, step 2). A resume may switch it.
    :param direction_weight: lam, the weight of the straight line (Table 3: 1.0).
    :param sample_range: r at the start: how far ahead (per coordinate) robots are drawn. HERD
        gives no value; 0.03 (xi, one ``linf`` step) is the default. At 0.1, the value of every run
        before the change, robots drawn three linf steps ahead mostly failed, so NPG learned mostly
        from failures (README, Evolution).
    :param range_shrink: lam_1 (Table 3: 0.995), r's factor per batch that reaches ``success_threshold``.
    :param success_threshold: q (Table 3: 0.667).
    :param goal_success: success required on the target robot (0.8).
    :param gate: what passes ``success_threshold`` and ``goal_success``: ``"sampled"`` (sampled
        episodes' success) or ``"mean"`` (the policy's mean action on the same robots; module docstring).
    :param jacobian_actions: the actions of the Jacobian's episodes, ``"sampled"`` or ``"mean"``
        (None: the gate's; module docstring). With the ``sampled`` gate and ``mean`` Jacobian the
        passing measurement's sampled episodes are not reused: all ``jacobian_samples`` are new.
    :param gate_robots: where step 1 measures the policy: ``"alpha"`` (the robot itself, HERD's
        "success rate on alpha") or ``"neighbourhood"`` (the training batch's robots drawn ahead of it,
        as every run before this option did; module docstring).
    :param collapse_patience: batches in a row without a success on alpha and ahead of it, in a
        round whose best-measured policy succeeded there, after which that policy is put back
        (module docstring; 0: never).
    :param exploration_scale: factor on a carried policy's exploration std when the run starts
        (1: the expert's own; every method but ``scratch``, whose fresh policy has its own; module
        docstring). A resume may change it: the std is then multiplied by the new factor over the last.
    :param episodes: episodes per NPG batch (Table 3: 12).
    :param horizon: steps per episode (Table 3: 200).
    :param step_size: NPG's normalised step (Table 3: 1e-4; the experts trained with 0.1).
    :param eval_episodes: deterministic episodes of the evaluation on the target robot (the
        task and the policy's mean are deterministic: every episode from the initial state is the same).
    :param stock_episodes: episodes of the evaluation on robosuite's stock robot (0: none).
    :param max_steps: the cap on simulation steps, everything counted.
    :param initial_policy: the policy to carry (None: the scene's shipped expert; unused by ``scratch``).
    :param hold_new_inputs: keep at zero weight, on every robot, the inputs that never change on the
        hand (the arm's and the synchronised joints' readings) while a carried policy trains (every
        method but ``scratch``). Normalised on the first batches that see them move, they carry
        chance correlations with the few successes of a 12-episode batch: one NPG step of 0.1 or
        0.01 then took the expert at alpha = 0.15 from 0.25 to 0.0 success for good, and held, the
        same steps took it to 0.42-0.67 (README, Evolution).
    """

    scene: str | None = None
    target: str = "sawyer"
    method: str = "deps"
    run_dir: str = "runs/evolve"
    preset: str = "default"
    seed: int = 0
    step: float = 0.03
    step_metric: str = "l2"
    min_step: float | None = None
    jacobian_samples: int = 72
    jacobian: str = "every-round"
    jacobian_design: str = "random"
    direction_weight: float = 1.0
    sample_range: float = 0.03
    range_shrink: float = 0.995
    success_threshold: float = 0.667
    goal_success: float = 0.8
    gate: str = "sampled"
    jacobian_actions: str | None = None
    gate_robots: str = "alpha"
    collapse_patience: int = 3
    exploration_scale: float = 1.0
    episodes: int = 12
    horizon: int = 200
    step_size: float = 0.1
    gamma: float = 0.995
    gae_lambda: float = 0.97
    eval_episodes: int = 1
    stock_episodes: int = 50
    max_steps: int = 3_000_000
    initial_policy: str | None = None
    hold_new_inputs: bool = True
    workers: int | None = None
    backend: str = "process"
    resume: bool = False
    accept_morph_change: bool = False  # resume a checkpoint written with other robots (an older MORPH_VERSION)
    progress: bool = True

    def __post_init__(self):
        checks = [
            (self.method in METHODS, f"method must be one of {METHODS}, got {self.method!r}"),
            (self.step_metric in deps.STEP_METRICS, f"step_metric must be one of {deps.STEP_METRICS}, got {self.step_metric!r}"),
            (self.jacobian in JACOBIAN_MODES, f"jacobian must be one of {JACOBIAN_MODES}, got {self.jacobian!r}"),
            (self.jacobian_design in JACOBIAN_DESIGNS,
             f"jacobian_design must be one of {JACOBIAN_DESIGNS}, got {self.jacobian_design!r}"),
            (self.gate in GATES, f"gate must be one of {GATES}, got {self.gate!r}"),
            (self.jacobian_actions in GATES + (None,),
             f"jacobian_actions must be one of {GATES}, got {self.jacobian_actions!r}"),
            (self.gate_robots in GATE_ROBOTS, f"gate_robots must be one of {GATE_ROBOTS}, got {self.gate_robots!r}"),
            (self.step > 0, f"the step must be > 0, got {self.step}"),
            (self.min_step is None or 0 < self.min_step <= self.step,
             f"min_step must lie in (0, step = {self.step}], got {self.min_step}"),
            (self.sample_range >= 0, f"the sample range must be >= 0, got {self.sample_range}"),
            (self.collapse_patience >= 0, f"collapse_patience must be >= 0, got {self.collapse_patience}"),
            (np.isfinite(self.exploration_scale) and self.exploration_scale > 0,
             f"exploration_scale must be a positive number, got {self.exploration_scale}"),
            (0 < self.range_shrink <= 1, f"range_shrink must lie in (0, 1], got {self.range_shrink}"),
            (0 < self.success_threshold <= 1 and 0 < self.goal_success <= 1, "success thresholds must lie in (0, 1]"),
            (self.jacobian_samples >= self.episodes >= 1,
             f"need jacobian_samples >= episodes >= 1, got {self.jacobian_samples} and {self.episodes}"),
            (self.eval_episodes >= 1 and self.stock_episodes >= 0 and self.max_steps >= 1,
             "need eval_episodes >= 1, stock_episodes >= 0 and max_steps >= 1"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(message)
        if self.method == "scratch" and self.exploration_scale != 1.0:
            raise ValueError("exploration_scale narrows a carried policy's noise; scratch trains a fresh policy "
                             "with its own")
        if self.jacobian_actions is None:
            self.jacobian_actions = self.gate
        if self.method == "scratch":
            self.hold_new_inputs = False  # a fresh policy has no inputs it learned without

    # Settings a resumed run must share with its checkpoint (the others may change, e.g. workers).
    PATH_KEYS = ("scene", "target", "method", "seed", "step", "step_metric", "jacobian_samples", "jacobian",
                 "direction_weight", "sample_range", "range_shrink", "success_threshold", "goal_success",
                 "gate", "jacobian_actions", "gate_robots", "episodes", "horizon", "step_size", "gamma", "gae_lambda", "eval_episodes", "initial_policy",
                 "hold_new_inputs")
    # What a checkpoint that predates a setting ran with, where that is not the setting's default.
    # (``collapse_patience`` is not a path key: it changes nothing until it acts, so a resume may set it.
    # Nor are ``min_step``, ``jacobian_design`` and ``exploration_scale``: a resume may switch them, and the
    # state records from which round.)
    PREDATES = {"hold_new_inputs": False, "gate_robots": "neighbourhood", "collapse_patience": 0}
    # Settings of step 1 only, which the methods that start at the goal never run.
    PATH_ONLY = ("gate_robots", "sample_range")

    def summary(self) -> dict:
        return {spec.name: getattr(self, spec.name) for spec in fields(self)}


#: Named settings. ``paper``: HERD Table 3 verbatim. ``default``: Table 3 with the
#: experts' NPG step (0.1; 1e-4 barely moves a policy that must relearn a grasp).
#: ``fast``: ``default`` with per-parameter steps (``linf``: 34 rounds along the
#: line instead of 211), the reading of xi that fits a two-core session.
#: ``quick``: a few minutes on two cores, to see the machinery work (n = 12,
#: xi = 0.2 and a step cap), not a result.
_TABLE_3 = dict(step=0.03, step_metric="l2", jacobian_samples=72, direction_weight=1.0, range_shrink=0.995,
                success_threshold=0.667, episodes=12, horizon=200, step_size=1e-4)
PRESETS = {
    "paper": _TABLE_3,
    "default": dict(_TABLE_3, step_size=0.1),
    "fast": dict(_TABLE_3, step_size=0.1, step_metric="linf"),
    "quick": dict(_TABLE_3, step_size=0.1, step=0.2, jacobian_samples=12, stock_episodes=1, max_steps=30_000),
}


def config_from_preset(preset: str = "default", **overrides) -> EvolveConfig:
    """An :class:`EvolveConfig` of ``preset``'s values, then ``overrides`` (None values ignored)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; expected one of {sorted(PRESETS)}")
    values = dict(PRESETS[preset], preset=preset)
    values.update({k: v for k, v in overrides.items() if v is not None})
    return EvolveConfig(**values)


@dataclass
class EvolveState:
    """What a checkpoint records besides the tensors (plain JSON)."""

    phase: str
    alpha: list
    sample_range: float
    round: int = 0
    batch: int = 0            # batches drawn so far: the seed of each draw
    steps: int = 0            # simulation steps spent, everything counted
    updates: int = 0          # NPG steps taken
    wall_s: float = 0.0
    probing: bool = True      # the next batch is the first of its round (the new robot's probe)
    round_failed: bool = False
    min_steps: list | None = None  # [min_step (None: fixed steps), first round] each (``EvolveConfig.min_step``)
    jacobian_designs: list | None = None  # [design, first round] each (``EvolveConfig.jacobian_design``)
    exploration_scales: list | None = None  # [scale, first round] each (``EvolveConfig.exploration_scale``)
    jacobian: list | None = None  # the last estimate (``deps``); the direction is recomputed from it each round
    best_success: float | None = None  # the round's best measurement on alpha, whose policy is kept (None: none yet)
    barren: int = 0           # batches in a row with no success on alpha nor ahead of it
    restores: int = 0         # kept policies put back (``collapse_patience``)
    success_target: float | None = None
    path: list = field(default_factory=list)
    morph_versions: list = field(default_factory=lambda: [[MORPH_VERSION, 0]])  # [version, first round] each
    timings: dict = field(default_factory=lambda: {"sample_s": 0.0, "update_s": 0.0, "switch_s": 0.0})


def timing_fractions(timings: dict, wall_s: float, n_workers: int) -> tuple[float | None, float | None]:
    """The evolution's overhead: main-process time outside sampling and NPG, and the workers'
    time moving their envs between robots, as fractions of the wall time (None before any)."""
    if wall_s <= 0:
        return None, None
    return (1.0 - (timings["sample_s"] + timings["update_s"]) / wall_s,
            timings["switch_s"] / (n_workers * wall_s))


class Evolution:
    """Runs :class:`EvolveConfig`; use :func:`evolve` unless you need the pieces."""

    def __init__(self, config: EvolveConfig):
        self.config = config
        self.run_dir = Path(config.run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.checkpoint_path = self.run_dir / CHECKPOINT
        if self.checkpoint_path.exists() and not config.resume:
            raise FileExistsError(f"{self.checkpoint_path} exists: pass --resume to continue that run, "
                                  "or choose another run folder")
        from herd_robosuite.models.space import load_space
        from herd_robosuite.tasks.scenes import get_scene

        self.space = load_space(config.target)
        self.goal = np.ones(self.space.dim)
        self.scene = config.scene or _default_scene()
        self.n_frames = get_scene(self.scene).load_states("retargeted").num_frames
        self.factory = HandTaskFactory(scene=self.scene, robot=HERD, target=config.target,
                                       alpha=tuple(0.0 for _ in range(self.space.dim)))

    # ------------------------------------------------------------ building
    def _initial_policy(self, description) -> GaussianMLPPolicy:
        cfg = self.config
        if cfg.method == "scratch":
            from herd_robosuite.learning.expert import MIN_LOG_STD, exploration_log_std

            log_std = exploration_log_std(replace(self.factory, alpha=tuple(self.goal)))
            return GaussianMLPPolicy(description.obs_dim, description.act_dim, hidden_sizes=(32, 32),
                                     init_log_std=log_std, min_log_std=MIN_LOG_STD,
                                     observation_layout=description.observation_layout,
                                     action_layout=description.action_layout, seed=cfg.seed)
        path = cfg.initial_policy
        if path is None:
            from herd_robosuite.learning.expert import shipped_expert

            found = shipped_expert(self.scene, cfg.target)
            if found is None:
                raise FileNotFoundError(f"scene {self.scene!r} has no shipped expert for target {cfg.target!r}; "
                                        "pass an initial policy (herd train-expert makes one)")
            path = str(found)
        policy = load_policy(path)
        if (policy.obs_dim, policy.act_dim) != (description.obs_dim, description.act_dim):
            raise ValueError(f"{path} maps {policy.obs_dim} observations to {policy.act_dim} actions; the "
                             f"{cfg.target} robot has {description.obs_dim} and {description.act_dim}")
        if cfg.exploration_scale != 1.0:
            _scale_exploration(policy, cfg.exploration_scale)
        return policy

    def _build(self) -> None:
        cfg = self.config
        torch.manual_seed(cfg.seed)
        self.sampler = Sampler(self.factory, n_workers=cfg.workers, backend=cfg.backend)
        description = self.sampler.description
        self.layout_env = self.factory()  # answers which parts idle on a robot (layout only, never stepped)
        self.policy = self._initial_policy(description)
        self.baseline = ValueBaseline(description.obs_dim, hidden_sizes=(32, 32), time_features=3,
                                      time_scale=float(cfg.horizon), seed=cfg.seed + 1)
        self.npg = NPG(self.policy, self.baseline, step_size=cfg.step_size, gamma=cfg.gamma, gae_lambda=cfg.gae_lambda)
        self.curriculum = None
        if cfg.method == "scratch":
            from herd_robosuite.learning.expert import curriculum_settings

            self.curriculum = ReverseCurriculum(n_states=self.n_frames, seed=cfg.seed,
                                                **curriculum_settings("reverse", self.n_frames))
        start_at_goal = cfg.method in STARTS_AT_GOAL
        self.state = EvolveState(phase="goal" if start_at_goal else "path",
                                 alpha=list(self.goal if start_at_goal else np.zeros(self.space.dim)),
                                 sample_range=cfg.sample_range, min_steps=[[cfg.min_step, 0]],
                                 jacobian_designs=[[cfg.jacobian_design, 0]],
                                 exploration_scales=[[cfg.exploration_scale, 0]])
        self._idle_for = None
        self._kept = None  # the round's best-measured learner (``learner_state``), for ``collapse_patience``

    # ---------------------------------------------------------- checkpoint
    def save_checkpoint(self) -> None:
        tensors, meta = learner_state(self.policy, self.baseline)
        if self._kept is not None:
            tensors.update({f"kept.{k}": v for k, v in self._kept[0].items()})
            meta["kept"] = self._kept[1]
        meta.update(kind="evolution-checkpoint", config=self.config.summary(), state=asdict(self.state),
                    curriculum=None if self.curriculum is None else self.curriculum.state_dict())
        write_tensors(self.checkpoint_path, tensors, meta)
        save_policy(self.policy, self.run_dir / POLICY,
                    extra={"evolution": {"method": self.config.method, "target": self.config.target,
                                         "alpha": self.state.alpha, "round": self.state.round,
                                         "steps": self.state.steps}})

    def load_checkpoint(self) -> None:
        tensors, meta = read_tensors(self.checkpoint_path, kind="evolution-checkpoint")
        saved, now = meta["config"], self.config.summary()
        # A setting a checkpoint predates ran as ``PREDATES`` says, or else at its default (``gate``).
        saved = {k: saved.get(k, EvolveConfig.PREDATES.get(k, getattr(EvolveConfig, k, None)))
                 for k in EvolveConfig.PATH_KEYS}
        if saved["jacobian_actions"] is None:  # a checkpoint that predates it: the Jacobian took the gate's actions
            saved["jacobian_actions"] = saved["gate"]
        starts_at_goal = now["method"] in STARTS_AT_GOAL  # they never run step 1: its settings do not matter
        changed = [k for k in EvolveConfig.PATH_KEYS
                   if saved[k] != now.get(k) and not (starts_at_goal and k in EvolveConfig.PATH_ONLY)]
        if changed:
            raise ValueError(f"cannot resume {self.checkpoint_path}: settings changed since it was written: "
                             + ", ".join(f"{k} {saved.get(k)!r} -> {now.get(k)!r}" for k in changed))
        self.policy = restore_learner({k: v for k, v in tensors.items() if not k.startswith("kept.")}, meta,
                                      self.policy, self.baseline)
        self.npg.policy = self.policy
        state = dict(meta["state"])
        state.pop("last_step", None)  # kept by the step control's first checkpoints: their path's last row says it
        self.state = EvolveState(**{"morph_versions": [[1, 0]], **state})  # 1: before versions were kept
        written = self.state.morph_versions[-1][0]
        if written != MORPH_VERSION:
            if not self.config.accept_morph_change:
                raise ValueError(f"cannot resume {self.checkpoint_path}: it was written on version {written} of the "
                                 f"evolving robots, this code builds version {MORPH_VERSION} (models/morph.py "
                                 "MORPH_VERSION); pass --accept-morph-change to continue it on today's robots")
            self.state.morph_versions.append([MORPH_VERSION, self.state.round])
            # The kept policy's success was measured on the other robots: a restore would put back a
            # policy that may fail on these (the Sawyer's at the fade failed every batch). Keep the next.
            self.state.best_success = None
        if "kept" in meta:
            self._kept = ({k[5:]: v for k, v in tensors.items() if k.startswith("kept.")}, meta["kept"])
        else:
            self.state.best_success = None  # nothing kept (an older checkpoint): keep the next measured
        # A checkpoint that predates a switchable setting ran with fixed steps and random draws.
        self.state.min_steps = switched(self.state.min_steps, self.config.min_step, self.state.round, None)
        self.state.jacobian_designs = switched(self.state.jacobian_designs, self.config.jacobian_design,
                                               self.state.round, "random")
        # The scale was a path setting before a resume could change it: a checkpoint's config says its own.
        scales = self.state.exploration_scales or [[meta["config"].get("exploration_scale", 1.0), 0]]
        if scales[-1][0] != self.config.exploration_scale:
            self._rescale_exploration(self.config.exploration_scale / scales[-1][0])
        self.state.exploration_scales = switched(scales, self.config.exploration_scale, self.state.round, None)
        if self.curriculum is not None:
            self.curriculum.load_state_dict(meta["curriculum"])
        st = self.state
        if st.phase == "capped" and st.steps < self.config.max_steps:
            # A larger cap continues a capped run where it stopped: the cap only ever falls between
            # batches, so the phase it interrupted is the one its alpha is in. The evaluation taken at
            # the old cap stays counted in ``steps``; the run is evaluated again when it ends.
            st.phase = "goal" if np.array_equal(np.asarray(st.alpha), self.goal) else "path"
            st.success_target = None

    # ------------------------------------------------------------- batches
    def _rescale_exploration(self, factor: float) -> None:
        """Multiply the policy's exploration std by ``factor``, and the kept policy's, which a restore
        or a step taken back would otherwise bring back at the old width."""
        _scale_exploration(self.policy, factor)
        if self._kept is not None:
            tensors = dict(self._kept[0])
            tensors["policy.log_std"] = (tensors["policy.log_std"] + float(np.log(factor))).clamp(
                min=self.policy.min_log_std)
            self._kept = (tensors, self._kept[1])

    def _hold_idle(self, alpha_far: np.ndarray) -> None:
        """Hold the weights of what idles on every robot of the batch (the one farthest ahead decides)."""
        idle = self.space.idle(alpha_far)
        key = (idle["arm"], idle["grip"])
        if key == self._idle_for:
            return
        parts = self.layout_env.idle_parts(alpha_far)
        if parts and self.state.batch == 0:
            parts.neutralise(self.policy)  # a no-op for the shipped experts, which are neutral
        if self.config.hold_new_inputs:  # never for scratch (EvolveConfig)
            on_hand = self.layout_env.idle_parts(np.zeros_like(self.goal)).observations
            parts = IdleParts(parts.actions if parts else (), tuple(set(on_hand) | set(parts.observations if parts else ())))
        self.npg.parameter_mask = parts.parameter_mask(self.policy) if parts else None
        self._idle_for = key

    def _sample(self, robots: np.ndarray, seed: int, deterministic: bool = False, curriculum: bool = False):
        """One episode per row of ``robots`` (from the demonstration's initial state, or the curriculum's)."""
        start = time.perf_counter()
        if curriculum:
            episode_start = self.curriculum.episode_start(list(range(self.n_frames)), seed)
        else:
            episode_start = lambda index: (0, 0)  # noqa: E731  (the demonstration's initial state)
        episodes = self.sampler.sample(self.policy, n_episodes=len(robots), seed=seed, horizon=self.config.horizon,
                                       deterministic=deterministic, episode_start=episode_start,
                                       episode_alpha=lambda index: robots[index])
        self.state.timings["sample_s"] += time.perf_counter() - start
        self.state.timings["switch_s"] += sum(ep.switch_s for ep in episodes)
        self.state.steps += sum(ep.length for ep in episodes)
        return episodes

    def _update(self, episodes, seed: int) -> dict:
        start = time.perf_counter()
        stats = npg_step(self.npg, episodes, seed)
        self.state.timings["update_s"] += time.perf_counter() - start
        self.state.updates += 1
        return stats

    def _neighbours(self, count: int, seed: int, stream: int) -> np.ndarray:
        rng = np.random.default_rng([self.config.seed, seed % (2**63), stream])
        return deps.neighbours(self.state.alpha, self.goal, self._drawn_within(), count, rng)

    def _jacobian_robots(self, count: int, seed: int) -> np.ndarray:
        """The Jacobian's robots besides those on alpha: ``count`` drawn ahead, or one per parameter (step 2)."""
        if self.config.jacobian_design == "coordinate":
            return deps.coordinate_neighbours(self.state.alpha, self.goal, self._drawn_within())
        return self._neighbours(count, seed, stream=2)

    def _drawn_within(self) -> float:
        """How far ahead, per parameter, robots are drawn: r, and under the step control never beyond the
        step that led to alpha (module docstring, step 4)."""
        st = self.state
        return st.sample_range if self.config.min_step is None else min(st.sample_range, self._last_step())

    def _last_step(self) -> float:
        """The step that led to alpha, as the last robot passed records it (xi before the first, and for
        the rows of a checkpoint that predates the column)."""
        st = self.state
        return (st.path[-1].get("step") if st.path else None) or self.config.step

    def _stepped(self, alpha: np.ndarray, size: float) -> np.ndarray:
        """The robot ``size`` from ``alpha`` along the direction of the last Jacobian (steps 3-4)."""
        jacobian = None if self.state.jacobian is None else np.asarray(self.state.jacobian)
        heading = deps.direction(alpha, self.goal, jacobian, self.config.direction_weight)
        return deps.step(alpha, self.goal, heading, size, self.config.step_metric)

    def _path_batch(self, seed: int) -> dict:
        """One batch of step 1; on success, steps 2-4 (see the module docstring)."""
        cfg, st = self.config, self.state
        alpha = np.asarray(st.alpha)
        drawn = self._neighbours(cfg.episodes, seed, stream=1)
        on_alpha = cfg.gate_robots == "alpha"
        mean_gate = cfg.gate == "mean"
        # Where the policy is judged. The task is deterministic, so on alpha itself the mean action's
        # episodes would all be the same: eval_episodes of them say it.
        robots = np.tile(alpha, (cfg.eval_episodes if mean_gate else cfg.episodes, 1)) if on_alpha else drawn
        self._hold_idle(_farthest(alpha, self.goal, self._drawn_within()))
        episodes = self._sample(robots, seed, deterministic=mean_gate)
        row = {"kind": "probe" if st.probing else "train", **batch_summary(episodes)}
        success = row["success_rate"]
        if not passes(success, cfg.success_threshold):
            if self._takes_back_step():
                self._take_back_step()
                row["kind"] = "reject"
                return row
            training = [] if mean_gate else list(episodes)  # deterministic episodes are never training data
            if mean_gate or on_alpha:  # NPG learns from sampled episodes on the drawn robots
                ahead = self._sample(drawn, seed + 3)
                training += list(ahead)
                row["train_success"] = batch_summary(ahead)["success_rate"]
            collapsed = self._collapsed(success, row.get("train_success", 0.0))
            st.round_failed = st.round_failed or st.probing
            st.probing = False
            if collapsed:
                row["kind"] = "restore"
                return row
            row.update(self._update(training, seed))
            return row
        st.sample_range *= cfg.range_shrink
        jacobian = None if st.jacobian is None else np.asarray(st.jacobian)
        if cfg.method == "deps" and (cfg.jacobian == "every-round" or st.round_failed or jacobian is None):
            # The passing measurement's episodes are the first, where they took the Jacobian's actions
            # (so none is paid twice); else its own on alpha: the mean action's one, or a batch sampled.
            if cfg.jacobian_actions == cfg.gate:
                on_alpha, reused = robots, list(episodes)
            else:
                on_alpha, reused = np.tile(alpha, (1 if cfg.jacobian_actions == "mean" else cfg.episodes, 1)), []
            extra = self._jacobian_robots(cfg.jacobian_samples - len(on_alpha), seed)
            fresh = extra if reused else np.vstack([on_alpha, extra])
            more = self._sample(fresh, seed + 1, deterministic=cfg.jacobian_actions == "mean") if len(fresh) else []
            offsets = np.vstack([on_alpha, extra]) - alpha
            signal = np.array([float(ep.success) for ep in reused + list(more)])
            jacobian, _ = deps.fit_jacobian(offsets, signal)
            row["kind"] = "probe+jacobian" if st.probing else "train+jacobian"
            row["jacobian_success"] = float(signal.mean())
            row["jacobian_norm"] = float(np.linalg.norm(jacobian))
        st.jacobian = None if jacobian is None else [float(j) for j in jacobian]
        size = cfg.step
        if cfg.min_step is not None:
            size = next_step(self._last_step(), st.round_failed, cfg.step, cfg.min_step)
        nxt = self._stepped(alpha, size)
        self._record_round(success, failed_probe=st.round_failed, step=size)
        st.alpha = [float(a) for a in nxt]
        st.round += 1
        st.probing, st.round_failed, st.barren = True, False, 0
        if np.array_equal(nxt, self.goal):
            st.phase = "goal"
        return row

    def _takes_back_step(self) -> bool:
        """Whether the step control takes back the step to a robot that failed (module docstring, step 4)."""
        cfg, st = self.config, self.state
        return cfg.min_step is not None and bool(st.path) and self._last_step() > cfg.min_step

    def _take_back_step(self) -> None:
        """Half the step from the last robot passed, along the same direction, with the policy as it stood there
        (a round that had trained on the robot given up puts back its best-measured policy)."""
        cfg, st = self.config, self.state
        if not st.probing and self._kept is not None:
            self._reinstate_kept()
        size = max(cfg.min_step, self._last_step() / 2)
        st.alpha = [float(a) for a in self._stepped(np.asarray(st.path[-1]["alpha"]), size)]
        st.path[-1]["step"] = size  # the step the last robot passed took, now
        st.probing, st.round_failed, st.barren, st.best_success = True, False, 0, None
        if np.array_equal(np.asarray(st.alpha), self.goal):
            st.phase = "goal"

    def _collapsed(self, success: float, ahead: float) -> bool:
        """Before a step on a batch that fell short: keep the learner if it measured best in its round (the
        round's first measurement always), and put the kept one back, True, once ``collapse_patience``
        batches in a row had no success on alpha and none ahead while the kept one had succeeded there."""
        st = self.state
        if st.probing or st.best_success is None or success > st.best_success:
            self._keep(success)
        st.barren = st.barren + 1 if success == 0 and ahead == 0 else 0
        if self.config.collapse_patience and st.barren >= self.config.collapse_patience and st.best_success:
            self._restore_kept()
            return True
        return False

    def _keep(self, success: float) -> None:
        """Keep the learner as it stands (before this batch's step): the round's best-measured policy."""
        tensors, meta = learner_state(self.policy, self.baseline)
        self._kept = ({k: v.detach().clone() for k, v in tensors.items()}, meta)
        self.state.best_success = float(success)

    def _restore_kept(self) -> None:
        """Put the round's best-measured learner back in place of a policy that stopped succeeding."""
        self._reinstate_kept()
        self.state.barren = 0
        self.state.restores += 1

    def _reinstate_kept(self) -> None:
        self.policy = restore_learner(self._kept[0], self._kept[1], self.policy, self.baseline)
        self.npg.policy = self.policy

    def _goal_batch(self, seed: int) -> dict:
        """One batch of step 5 on the target robot; the run ends once the evaluation there reaches ``goal_success``."""
        cfg, st = self.config, self.state
        self._hold_idle(self.goal)
        curriculum = self.curriculum is not None
        at_start = not curriculum or self.curriculum.at_initial_state
        evaluation = None
        if cfg.gate == "mean" and at_start:  # the evaluation is the test; a sampled batch only when it fails
            evaluation = st.success_target = self._evaluate_goal(seed)
            if passes(evaluation, cfg.goal_success):
                self._record_round(evaluation, failed_probe=False)
                st.phase = "done"
                return {"kind": "goal", "evaluation": evaluation, "success_rate": evaluation}
        robots = np.tile(self.goal, (cfg.episodes, 1))
        episodes = self._sample(robots, seed, curriculum=curriculum)
        row = {"kind": "goal", **batch_summary(episodes)}
        success = row["success_rate"]
        if evaluation is not None:
            row.update(evaluation=evaluation, train_success=success)
        if curriculum:
            row["curriculum_index"] = self.curriculum.start_index
            self.curriculum.update(success, st.batch)
        if evaluation is None and at_start and passes(success, cfg.goal_success):
            row["evaluation"] = st.success_target = self._evaluate_goal(seed)
            if passes(st.success_target, cfg.goal_success):
                self._record_round(st.success_target, failed_probe=False)
                st.phase = "done"
                return row
        if not curriculum and self._collapsed(success, 0.0):  # the curriculum's start moves: not comparable
            row["kind"] = "restore"
            return row
        row.update(self._update(episodes, seed))
        st.probing = False
        return row

    def _record_round(self, success: float, failed_probe: bool, step: float | None = None) -> None:
        """A row of the alpha path: the robot the round ran on, the success that passed it, the cost so far,
        and the size of the step it took from there (None at the goal)."""
        st = self.state
        st.path.append({"round": st.round, "success": success, "steps": st.steps, "wall_s": st.wall_s,
                        "failed_probe": bool(failed_probe), "step": step, "alpha": [float(a) for a in st.alpha]})

    def _evaluate_goal(self, seed: int) -> float:
        """Deterministic success on the target robot itself, from the demonstration's initial state."""
        robots = np.tile(self.goal, (self.config.eval_episodes, 1))
        episodes = self._sample(robots, seed + 2, deterministic=True)
        return float(np.mean([ep.success for ep in episodes]))

    # ---------------------------------------------------------------- loop
    def run(self) -> dict:
        from tqdm.auto import tqdm

        cfg = self.config
        self._build()
        try:
            if cfg.resume and self.checkpoint_path.exists():
                self.load_checkpoint()
            log = CsvLog(self.run_dir / PROGRESS, keep_iterations_below=self.state.batch)
            scalars = ScalarLog(self.run_dir / "tensorboard", "evolve", purge_step=self.state.batch)
            bar = tqdm(total=None, disable=not cfg.progress, unit="batch", desc=f"evolve {cfg.method}",
                       dynamic_ncols=True, initial=self.state.batch)
            try:
                while self.state.phase in ("path", "goal"):
                    if self.state.steps >= cfg.max_steps:
                        self.state.phase = "capped"
                        break
                    start = time.perf_counter()
                    st = self.state
                    seed = _call_seed(cfg.seed, st.batch)
                    at_round, at_phase, at_alpha = st.round, st.phase, np.asarray(st.alpha)  # before any step it earns
                    row = self._path_batch(seed) if st.phase == "path" else self._goal_batch(seed)
                    row.update(iteration=st.batch, round=at_round, phase=at_phase, steps_total=st.steps,
                               distance=float(np.linalg.norm(self.goal - at_alpha)),
                               sample_range=self._drawn_within())
                    st.batch += 1
                    st.wall_s += time.perf_counter() - start
                    row["wall_s"] = st.wall_s
                    log.write({name: row.get(name, "") for name in PROGRESS_FIELDS})
                    scalars.write(row, st.batch - 1)
                    self.save_checkpoint()
                    write_path(self.run_dir / PATH, st.path, self.space.names, cfg.step)
                    bar.set_postfix({"round": st.round, "|goal-a|": f"{row['distance']:.3f}",
                                     "success": f"{row['success_rate']:.2f}", "steps": st.steps})
                    bar.update(1)
            finally:
                bar.close()
                scalars.close()
            if self.state.phase == "capped" and self.state.success_target is None:
                start = time.perf_counter()
                self.state.success_target = self._evaluate_goal(_call_seed(cfg.seed, self.state.batch))
                self.state.wall_s += time.perf_counter() - start
                self.save_checkpoint()
            result = self._summary()
        finally:
            self.sampler.close()
            self.layout_env.close()
        draw_figures(self.run_dir)
        return result

    def _summary(self) -> dict:
        cfg, st = self.config, self.state
        overhead, switch = timing_fractions(st.timings, st.wall_s, self.sampler.n_workers)
        out = {
            "method": cfg.method, "target": cfg.target, "scene": self.scene, "seed": cfg.seed, "preset": cfg.preset,
            "step_metric": cfg.step_metric, "min_steps": st.min_steps, "jacobian": cfg.jacobian if cfg.method == "deps" else None,
            "jacobian_designs": st.jacobian_designs if cfg.method == "deps" else None,
            "jacobian_actions": cfg.jacobian_actions if cfg.method == "deps" else None, "gate": cfg.gate, "gate_robots": cfg.gate_robots, "sample_range": cfg.sample_range,
            "hold_new_inputs": cfg.hold_new_inputs, "status": st.phase, "steps": st.steps, "wall_s": round(st.wall_s, 1), "rounds": st.round,
            "npg_updates": st.updates, "restores": st.restores, "collapse_patience": cfg.collapse_patience,
            "exploration_scale": cfg.exploration_scale, "exploration_scales": st.exploration_scales,
            "morph_versions": st.morph_versions,
            "success_target": st.success_target,
            "alpha_final": [round(a, 6) for a in st.alpha], "run_dir": str(self.run_dir),
            "policy": str(self.run_dir / POLICY),
            # Main-process time outside sampling and NPG (checkpoints, the Jacobian's fit, bookkeeping),
            # and the workers' time moving their envs between robots, as fractions of the wall time.
            "overhead_fraction": None if overhead is None else round(overhead, 4),
            "switch_fraction": None if switch is None else round(switch, 5),
            "success_stock": None,
        }
        if cfg.stock_episodes and st.phase in ("done", "capped"):
            from herd_robosuite.learning.expert import evaluate

            stock = evaluate(self.scene, str(self.run_dir / POLICY), robot=cfg.target.capitalize(),
                             target=cfg.target, episodes=cfg.stock_episodes, workers=cfg.workers)
            out["success_stock"] = stock["success"]
        write_json(self.run_dir / SUMMARY, out)
        return out


def _scale_exploration(policy: GaussianMLPPolicy, factor: float) -> None:
    """Multiply a policy's exploration std by ``factor`` (its log-std shifted, within its floor)."""
    with torch.no_grad():
        policy.log_std.add_(float(np.log(factor)))
        policy.clamp_log_std_()


def switched(history: list | None, value, round_: int, before) -> list:
    """A setting a resume may switch: its history ``[[value, first round], ...]`` with ``value`` from
    ``round_`` on (``before``: what a checkpoint that predates the setting ran with)."""
    history = [list(entry) for entry in (history or [[before, 0]])]
    if history[-1][0] != value:
        history.append([value, round_])
    return history


def next_step(size: float, probe_failed: bool, step: float, min_step: float) -> float:
    """The step control (module docstring, step 4): the step of a round whose probe failed is half the last
    step ``size``, never below ``min_step``; of one whose probe passed, twice it, never above ``step``."""
    return max(min_step, size / 2) if probe_failed else min(step, size * 2)


def passes(success: float, threshold: float) -> bool:
    """Whether a success rate reaches a threshold given to three decimals (q = 0.667 is two thirds: 8 of 12 pass)."""
    return round(float(success), 3) >= threshold


def _default_scene() -> str:
    from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE

    return DEFAULT_SCENE


def _farthest(alpha: np.ndarray, goal: np.ndarray, sample_range: float) -> np.ndarray:
    """The corner of the sampling box farthest ahead: which parts idle on every robot of a batch."""
    return np.clip(alpha + sample_range * np.sign(goal - alpha), np.minimum(alpha, goal), np.maximum(alpha, goal))


def ship_evolved(run_dir, command: str) -> Path:
    """Install a finished run's policy, summary and figures as its scene's evolved policy for its target.

    Only a run that reached the target robot and succeeded there is shipped.
    """
    import shutil

    run_dir = Path(run_dir)
    summary = json.loads((run_dir / SUMMARY).read_text())
    if summary["status"] != "done":
        raise ValueError(f"{run_dir} did not finish on the target robot (status {summary['status']!r}); "
                         "only a finished evolution is shipped")
    from herd_robosuite.learning.expert import evolved_dir

    out = evolved_dir(summary["scene"], summary["target"])
    out.mkdir(parents=True, exist_ok=True)
    for name in (POLICY, PATH, PROGRESS, "learning_curve.png", "path.png", "visited.png"):
        if (run_dir / name).is_file():
            shutil.copy2(run_dir / name, out / name)
    write_json(out / SUMMARY, dict(summary, command=command, run_dir=None, policy=POLICY))
    return out


def draw_figures(run_dir) -> None:
    """``learning_curve.png`` and ``path.png`` of a run as its checkpoint stands, finished or not.

    ``evolve`` draws them when it returns; a run that was killed keeps the last ones drawn, and
    this brings them up to date (``benchmarks/bench_evolution.py --report`` calls it).
    """
    from herd_robosuite.evolution.figures import plot_path, plot_progress
    from herd_robosuite.models.space import load_space

    run_dir = Path(run_dir)
    _, meta = read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")
    config, rows = meta["config"], meta["state"]["path"]
    if (run_dir / PROGRESS).exists():
        plot_progress(run_dir / PROGRESS, run_dir / "learning_curve.png", title=f"{config['method']} → {config['target']}")
    if rows:
        plot_path(rows, load_space(config["target"]), run_dir / "path.png",
                  title=f"{config['method']} path → {config['target']}")


def render_run(run_dir) -> str | None:
    """The strip of robots a finished run visited (``visited.png``); None, with a warning, where rendering fails.

    Rendering needs an OpenGL context (``MUJOCO_GL=egl`` on machines without a display);
    a run's results never depend on it.
    """
    import warnings

    from herd_robosuite.evolution.figures import render_path

    run_dir = Path(run_dir)
    _, meta = read_tensors(run_dir / CHECKPOINT, kind="evolution-checkpoint")
    rows, config = meta["state"]["path"], meta["config"]
    if not rows:
        return None
    try:
        return str(render_path(rows, config["target"], run_dir / "visited.png",
                               title=f"{config['method']}: robots visited on the way to {config['target']}"))
    except Exception as err:  # an OpenGL context is the usual culprit; the run's results are already saved
        warnings.warn(f"could not render the visited robots ({type(err).__name__}: {err}); "
                      "set MUJOCO_GL=egl on a machine without a display")
        return None


def evolve(config: EvolveConfig) -> dict:
    """Run an evolution as ``config`` says; returns :meth:`Evolution._summary`'s dict."""
    return Evolution(config).run()
