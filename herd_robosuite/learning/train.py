"""The NPG training loop: sampler + NPG (+ reverse curriculum), logged, checkpointed, resumable.

Each iteration samples a batch of episodes (12 of 200 steps by default, HERD
Table 3), takes one NPG step, refits the baseline, updates the observation
normalisation, then writes one CSV row, TensorBoard scalars and an atomic
checkpoint. A killed run resumed with ``resume=True`` loses at most the
iteration in progress, and continues exactly as the uninterrupted run would
have: episode seeds derive from (seed, iteration), and the checkpoint holds the
policy, the baseline, its optimiser moments and the curriculum.

Plugging in a task::

    config = TrainConfig(env_factory=MyTaskFactory(scene="..."), run_dir="runs/expert",
                         n_iterations=500, demonstration=states,   # states for env.reset_to_state
                         curriculum=dict(threshold=0.667, step=1, window=2))
    result = train(config)
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import torch

from herd_robosuite.learning.baseline import ValueBaseline
from herd_robosuite.learning.curriculum import ReverseCurriculum
from herd_robosuite.learning.logging_utils import CsvLog, ScalarLog, plot_learning_curve
from herd_robosuite.learning.npg import NPG
from herd_robosuite.learning.policies import GaussianMLPPolicy, load_policy, save_policy
from herd_robosuite.learning.sampler import Sampler
from herd_robosuite.learning.serialization import read_tensors, write_tensors

CHECKPOINT = "checkpoint.safetensors"
POLICY = "policy.safetensors"
LOG = "progress.csv"
CURVE = "learning_curve.png"

# Settings that must match between a checkpoint and the run resuming it.
_RESUME_KEYS = ("seed", "episodes_per_iteration", "min_steps_per_iteration", "horizon", "step_size", "gamma",
                "gae_lambda", "policy_hidden", "baseline_hidden", "normalize_obs", "time_features")


@dataclass
class TrainConfig:
    """Everything a training run needs; the defaults are HERD's (Table 3) where it gives one.

    :param env_factory: picklable zero-argument callable returning the env.
    :param run_dir: folder of the checkpoint, policy, CSV log, TensorBoard events and plot.
    :param n_iterations: total NPG iterations (a resumed run counts the ones already done).
    :param episodes_per_iteration: episodes per batch (12, Table 3).
    :param min_steps_per_iteration: also sample until the batch holds this many steps
        (useful where episodes terminate early).
    :param horizon: steps per episode at most (200, Table 3); a truncation.
    :param seed: seed of everything (weights, episodes, curriculum draws).
    :param step_size: NPG's normalised step delta (1e-4, Table 3).
    :param demonstration: states for ``env.reset_to_state``; with ``curriculum`` set,
        episodes start along it, near its end first.
    :param curriculum: keyword arguments of :class:`ReverseCurriculum` (besides
        ``n_states`` and ``seed``), or None for episodes from ``env.reset``.
    :param stop_success: stop once an iteration from the demonstration's initial
        state (or from plain resets without curriculum) reaches this success rate;
        resumed with the same target, a run that stopped so trains nothing more.
    :param initial_policy: a saved policy to start from (fine-tuning) instead of a fresh one.
    :param hold_idle: where the env reports idle parts (``env.idle_parts()``: actions that
        move nothing, observations that never change), neutralise the policy's weights for
        them and hold those weights fixed (:mod:`herd_robosuite.learning.idle`).
    :param resume: continue from ``run_dir``'s checkpoint; without it an existing
        checkpoint there is an error (never silently overwritten).
    """

    env_factory: Callable[[], Any]
    run_dir: str
    n_iterations: int = 100
    episodes_per_iteration: int = 12
    min_steps_per_iteration: int | None = None
    horizon: int = 200
    seed: int = 0
    step_size: float = 1e-4
    gamma: float = 0.995
    gae_lambda: float = 0.97
    cg_iterations: int = 10
    cg_damping: float = 1e-4
    policy_hidden: tuple[int, ...] = (32, 32)
    init_log_std: float | Sequence[float] = 0.0
    min_log_std: float = -3.0
    normalize_obs: bool = True
    baseline_hidden: tuple[int, ...] = (32, 32)
    baseline_epochs: int = 5
    baseline_learning_rate: float = 1e-3
    baseline_batch_size: int = 64
    time_features: int = 3
    n_workers: int | None = None
    backend: str = "process"
    demonstration: Sequence[Any] | None = None
    curriculum: dict | None = None
    stop_success: float | None = None
    initial_policy: str | None = None
    hold_idle: bool = True
    resume: bool = False
    tensorboard: bool = True
    progress: bool = True
    plot_every: int = 10

    def summary(self) -> dict:
        """The JSON-serialisable settings (written into checkpoints and policies)."""
        out = {}
        for spec in fields(self):
            if spec.name in ("env_factory", "demonstration"):
                continue
            value = getattr(self, spec.name)
            out[spec.name] = list(value) if isinstance(value, (tuple, np.ndarray)) else value
        out["env_factory"] = repr(self.env_factory)
        out["demonstration_states"] = None if self.demonstration is None else len(self.demonstration)
        return out


@dataclass
class TrainResult:
    iterations: int
    run_dir: Path
    policy_path: Path
    checkpoint_path: Path
    log_path: Path
    curve_path: Path | None
    last: dict = field(default_factory=dict)
    wall_time_s: float = 0.0


def _call_seed(seed: int, iteration: int) -> int:
    return int(np.random.SeedSequence([int(seed), int(iteration)]).generate_state(1, dtype=np.uint64)[0]) >> 1


def batch_summary(episodes) -> dict:
    """One batch's log row: its size, steps, returns, lengths and success rate (nan when unreported)."""
    returns = np.array([ep.total_reward for ep in episodes])
    flags = [ep.success for ep in episodes]
    return {
        "episodes": len(episodes),
        "steps": int(sum(ep.length for ep in episodes)),
        "return_mean": float(returns.mean()),
        "return_std": float(returns.std()),
        "return_min": float(returns.min()),
        "return_max": float(returns.max()),
        "length_mean": float(np.mean([ep.length for ep in episodes])),
        "success_rate": math.nan if any(f is None for f in flags) else float(np.mean(flags)),
    }


def npg_step(npg: NPG, episodes, seed: int) -> dict:
    """One NPG update of ``npg.policy`` on ``episodes``, with its observation normalisation kept up to date.

    Readings the policy has only seen constant and that now vary (an expert of the hand on a
    robot whose arm moves) are adopted first (:meth:`GaussianMLPPolicy.adopt_new_inputs`).
    """
    observations = np.concatenate([ep.obs for ep in episodes])
    npg.policy.adopt_new_inputs(observations)
    stats = npg.update(episodes, fvp_rng=np.random.default_rng(seed))
    npg.policy.update_normalizer(observations)
    return stats


def learner_state(policy: GaussianMLPPolicy, baseline: ValueBaseline) -> tuple[dict, dict]:
    """The policy's, the value baseline's and its optimiser's tensors and metadata, for a checkpoint."""
    tensors = {f"policy.{k}": v for k, v in policy.state_dict().items()}
    tensors.update({f"baseline.{k}": v for k, v in baseline.state_dict().items()})
    adam_tensors, adam_meta = baseline.optimizer_tensors()
    tensors.update({f"baseline_adam.{k}": v for k, v in adam_tensors.items()})
    return tensors, {"policy_config": policy.config(), "baseline_adam": adam_meta}


def restore_policy(tensors: dict, policy_config: dict, policy: GaussianMLPPolicy | None = None,
                   prefix: str = "policy.") -> GaussianMLPPolicy:
    """The policy whose tensors a checkpoint holds under ``prefix``: loaded into ``policy``, or into a new
    one where there is none or the checkpoint's architecture (``policy_config``) differs."""
    if policy is None or policy_config != policy.config():
        policy = GaussianMLPPolicy.from_config(policy_config)
    policy.load_state_dict({k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)})
    return policy


def restore_learner(tensors: dict, meta: dict, policy: GaussianMLPPolicy, baseline: ValueBaseline) -> GaussianMLPPolicy:
    """Load :func:`learner_state`'s output into ``baseline`` and a policy; returns the policy
    (``policy`` itself, or a new one where the checkpoint's architecture differs)."""
    policy = restore_policy(tensors, meta["policy_config"], policy)
    baseline.load_state_dict({k[9:]: v for k, v in tensors.items() if k.startswith("baseline.")})
    baseline.load_optimizer_tensors(
        {k[14:]: v for k, v in tensors.items() if k.startswith("baseline_adam.")}, meta["baseline_adam"])
    return policy


class Trainer:
    """Runs :class:`TrainConfig`; use :func:`train` unless you need the pieces."""

    def __init__(self, config: TrainConfig):
        if config.n_iterations < 1:
            raise ValueError(f"n_iterations must be >= 1, got {config.n_iterations}")
        if config.curriculum is not None and not config.demonstration:
            raise ValueError("a curriculum needs the demonstration's states (TrainConfig.demonstration)")
        self.config = config
        self.run_dir = Path(config.run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.checkpoint_path = self.run_dir / CHECKPOINT
        if self.checkpoint_path.exists() and not config.resume:
            raise FileExistsError(f"{self.checkpoint_path} exists: pass resume=True to continue that run, "
                                  "or choose another run_dir")
        self.sampler: Sampler | None = None
        self.policy: GaussianMLPPolicy | None = None
        self.baseline: ValueBaseline | None = None
        self.curriculum: ReverseCurriculum | None = None
        self.iteration = 0
        self.total_steps = 0
        self.elapsed_s = 0.0
        # The last iteration's success and curriculum stage: a run resumed after it
        # stopped on ``stop_success`` stops again instead of training on.
        self.last_outcome: dict | None = None

    # ------------------------------------------------------------ building
    def _build(self) -> None:
        cfg = self.config
        torch.manual_seed(cfg.seed)
        self.sampler = Sampler(cfg.env_factory, n_workers=cfg.n_workers, backend=cfg.backend)
        desc = self.sampler.description
        if cfg.initial_policy:
            self.policy = load_policy(cfg.initial_policy)
            if (self.policy.obs_dim, self.policy.act_dim) != (desc.obs_dim, desc.act_dim):
                raise ValueError(f"{cfg.initial_policy} maps {self.policy.obs_dim} observations to "
                                 f"{self.policy.act_dim} actions; the env has {desc.obs_dim} and {desc.act_dim}")
        else:
            self.policy = GaussianMLPPolicy(
                desc.obs_dim, desc.act_dim, hidden_sizes=cfg.policy_hidden, init_log_std=cfg.init_log_std,
                min_log_std=cfg.min_log_std, normalize_obs=cfg.normalize_obs,
                observation_layout=desc.observation_layout, action_layout=desc.action_layout, seed=cfg.seed)
        self.baseline = ValueBaseline(
            desc.obs_dim, hidden_sizes=cfg.baseline_hidden, time_features=cfg.time_features,
            time_scale=float(cfg.horizon), learning_rate=cfg.baseline_learning_rate, epochs=cfg.baseline_epochs,
            batch_size=cfg.baseline_batch_size, seed=cfg.seed + 1)
        self.idle = desc.idle_parts if cfg.hold_idle and desc.idle_parts else None
        mask = None
        if self.idle is not None:
            self.idle.neutralise(self.policy)
            mask = self.idle.parameter_mask(self.policy)
        self.npg = NPG(self.policy, self.baseline, step_size=cfg.step_size, gamma=cfg.gamma,
                       gae_lambda=cfg.gae_lambda, cg_iterations=cfg.cg_iterations, cg_damping=cfg.cg_damping,
                       parameter_mask=mask)
        if cfg.curriculum is not None:
            self.curriculum = ReverseCurriculum(n_states=len(cfg.demonstration), seed=cfg.seed, **cfg.curriculum)

    # ---------------------------------------------------------- checkpoint
    def save_checkpoint(self) -> None:
        tensors, meta = learner_state(self.policy, self.baseline)
        meta.update({
            "kind": "checkpoint",
            "iteration": self.iteration,
            "total_steps": self.total_steps,
            "elapsed_s": self.elapsed_s,
            "config": self.config.summary(),
            "curriculum": None if self.curriculum is None else self.curriculum.state_dict(),
            "last_outcome": self.last_outcome,
        })
        write_tensors(self.checkpoint_path, tensors, meta)
        save_policy(self.policy, self.run_dir / POLICY,
                    extra={"iteration": self.iteration, "total_steps": self.total_steps, "config": self.config.summary()})

    def load_checkpoint(self) -> None:
        tensors, meta = read_tensors(self.checkpoint_path, kind="checkpoint")
        saved = meta["config"]
        now = self.config.summary()
        changed = [k for k in _RESUME_KEYS if saved.get(k) != now.get(k)]
        if changed:
            raise ValueError(f"cannot resume {self.checkpoint_path}: settings changed since it was written: "
                             + ", ".join(f"{k} {saved.get(k)!r} -> {now.get(k)!r}" for k in changed))
        self.policy = restore_learner(tensors, meta, self.policy, self.baseline)
        self.npg.policy = self.policy
        if self.idle is not None:  # a no-op for runs that held them; neutral from now on for older ones
            self.idle.neutralise(self.policy)
        if (meta["curriculum"] is None) != (self.curriculum is None):
            raise ValueError(f"cannot resume {self.checkpoint_path}: it was written "
                             f"{'without' if meta['curriculum'] is None else 'with'} a curriculum")
        if self.curriculum is not None:
            self.curriculum.load_state_dict(meta["curriculum"])
        self.iteration = int(meta["iteration"])
        self.total_steps = int(meta["total_steps"])
        self.elapsed_s = float(meta["elapsed_s"])
        self.last_outcome = meta.get("last_outcome")

    # ---------------------------------------------------------------- loop
    def _iterate(self) -> dict:
        cfg = self.config
        t0 = time.perf_counter()
        call_seed = _call_seed(cfg.seed, self.iteration)
        episode_start = None
        if self.curriculum is not None:
            episode_start = self.curriculum.episode_start(cfg.demonstration, call_seed)
        episodes = self.sampler.sample(self.policy, n_episodes=cfg.episodes_per_iteration, seed=call_seed,
                                       horizon=cfg.horizon, min_steps=cfg.min_steps_per_iteration,
                                       episode_start=episode_start)
        t1 = time.perf_counter()
        stats = npg_step(self.npg, episodes, call_seed)
        t2 = time.perf_counter()

        row = {"iteration": self.iteration, **batch_summary(episodes)}
        success_rate = row["success_rate"]
        self.total_steps += row["steps"]
        row["total_steps"] = self.total_steps
        if self.curriculum is not None:
            if math.isnan(success_rate):
                raise ValueError("the reverse curriculum needs the env to report info['success'] every step")
            row["curriculum_index"] = self.curriculum.start_index
            row["curriculum_moved"] = int(self.curriculum.update(success_rate, self.iteration))
            row["curriculum_progress"] = self.curriculum.progress
        row.update(stats)
        row["sample_s"], row["update_s"] = t1 - t0, t2 - t1
        return row

    def _should_stop(self, row: dict | None) -> bool:
        target = self.config.stop_success
        if target is None or row is None or math.isnan(row["success_rate"]):
            return False
        if self.curriculum is not None and row["curriculum_index"] != 0:
            return False
        return row["success_rate"] >= target

    def run(self) -> TrainResult:
        from tqdm.auto import tqdm

        cfg = self.config
        self._build()
        try:
            if cfg.resume and self.checkpoint_path.exists():
                self.load_checkpoint()
            log = CsvLog(self.run_dir / LOG, keep_iterations_below=self.iteration)
            scalars = ScalarLog(self.run_dir / "tensorboard", "npg", purge_step=self.iteration) if cfg.tensorboard else None
            bar = tqdm(total=cfg.n_iterations, initial=self.iteration, disable=not cfg.progress, unit="it",
                       desc="NPG", dynamic_ncols=True)
            row: dict = {}
            curve = None
            try:
                while self.iteration < cfg.n_iterations and not self._should_stop(self.last_outcome):
                    start = time.perf_counter()
                    row = self._iterate()
                    self.iteration += 1
                    self.last_outcome = {key: row[key] for key in ("success_rate", "curriculum_index") if key in row}
                    self.elapsed_s += time.perf_counter() - start
                    row["wall_s"] = self.elapsed_s
                    log.write(row)
                    if scalars is not None:
                        scalars.write(row, row["iteration"])
                    self.save_checkpoint()
                    postfix = {"return": f"{row['return_mean']:.1f}"}
                    if not math.isnan(row["success_rate"]):
                        postfix["success"] = f"{row['success_rate']:.2f}"
                    if self.curriculum is not None:
                        postfix["start"] = self.curriculum.start_index
                    bar.set_postfix(postfix)
                    bar.update(1)
                    if row.get("curriculum_moved") and cfg.progress:
                        bar.write(f"curriculum: success {row['success_rate']:.2f} >= {self.curriculum.threshold} at "
                                  f"iteration {row['iteration']}: start index {row['curriculum_index']} -> "
                                  f"{self.curriculum.start_index} of {self.curriculum.n_states}")
                    if cfg.plot_every and self.iteration % cfg.plot_every == 0:
                        curve = plot_learning_curve(log.path, self.run_dir / CURVE)
            finally:
                bar.close()
                if scalars is not None:
                    scalars.close()
            if log.path.exists() and cfg.plot_every:
                curve = plot_learning_curve(log.path, self.run_dir / CURVE)
        finally:
            self.sampler.close()
        if self.iteration and not (self.run_dir / POLICY).exists():
            self.save_checkpoint()
        return TrainResult(iterations=self.iteration, run_dir=self.run_dir, policy_path=self.run_dir / POLICY,
                           checkpoint_path=self.checkpoint_path, log_path=self.run_dir / LOG, curve_path=curve,
                           last=row, wall_time_s=self.elapsed_s)


def train(config: TrainConfig) -> TrainResult:
    """Train a policy with NPG as ``config`` says; see :class:`TrainConfig`."""
    return Trainer(config).run()


def describe_result(result: TrainResult) -> dict:
    """A JSON-friendly summary of a finished run."""
    return json.loads(json.dumps({
        "iterations": result.iterations, "policy": str(result.policy_path), "checkpoint": str(result.checkpoint_path),
        "log": str(result.log_path), "curve": None if result.curve_path is None else str(result.curve_path),
        "wall_time_s": round(result.wall_time_s, 2),
        "return_mean": result.last.get("return_mean"), "success_rate": result.last.get("success_rate"),
    }, default=str))
