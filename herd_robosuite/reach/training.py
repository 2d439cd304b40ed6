"""Training reach policies with Stable-Baselines3.

``train(TrainConfig(...))`` builds the vectorised environments (8 for the
on-policy methods, as in the paper), normalises observations and rewards with
``VecNormalize`` (after flooring each step's reward at ``reward_floor``, see
``RewardFloor``), logs to CSV and TensorBoard, shows a progress bar, writes
safetensors checkpoints, and returns a summary with the two throughput figures
of the same run: env steps/s under random actions, and env steps/s while
training. ``init_policy`` continues from an earlier policy file: the paper's
experience copy from sub-task 1 to sub-task 2.
"""
from __future__ import annotations

import functools
import inspect
import json
import os
import time
import uuid
from dataclasses import asdict, dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize
from tqdm.auto import tqdm

from herd_robosuite.reach.algorithms import ALGORITHMS, check_algo, default_n_envs, hyperparameters
from herd_robosuite.reach.policy_io import OBS_CLIP, read_policy_file, save_policy
from herd_robosuite.tasks.reach.env import ObservationConfig, ReachEnv
from herd_robosuite.tasks.reach.reward import RewardConfig

EPISODE_INFO = ("target_distance", "obstacle_distance")


@dataclass
class TrainConfig:
    """Everything one training run depends on (stored in the policy's metadata)."""

    robot: str = "arm5"
    algo: str = "ppo"
    seed: int = 0
    total_steps: int = 1_000_000
    task: str = "stationary"
    n_envs: int | None = None  # default: 8 on-policy, 1 off-policy
    n_steps: int = 256  # rollout length per env (on-policy)
    minibatches: int = 1  # PPO minibatches per epoch (Table III: 1)
    learning_rate: float | None = None  # default: the algorithm's table value
    lr_schedule: str = "constant"  # "constant", or "linear": decays to 0 at total_steps (settles the policy)
    ent_coef: float | None = None  # default: Table III's 0.01 (on-policy)
    log_std_init: float | None = None  # initial log std of Gaussian policies (SB3 default 0)
    gamma: float | None = None  # discount (default: the table's 0.99)
    gae_lambda: float | None = None  # GAE lambda of the on-policy methods (default: Table III's 0.95)
    target_kl: float | None = None  # PPO/TRPO: stop an update's epochs once the KL passes this (default: none)
    overrides: dict = field(default_factory=dict)  # any other SB3 constructor arguments
    vec: str = "dummy"  # "dummy" (in-process) or "subproc" (one process per env)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    episode_steps: int | None = None
    arc_profile: str = "constant"  # arcs at one speed (the paper's) or "minimum_jerk" bursts (see goals.py)
    obstacle_max_offset: float = 0.3  # m: the obstacle centre lies within this of a goal (or arc) point
    action_mode: str = "velocity"  # joint velocities (default) or joint targets
    collisions: bool = False  # arm-obstacle contacts during training (the paper: off)
    reward_floor: float | None = -20.0  # clip each step's training reward from below (None: no clip)
    out_dir: str = "runs/reach"
    init_policy: str | None = None  # experience copy: start from this policy file
    checkpoint_every: int = 200_000
    random_steps: int = 4000  # env steps of random actions timed before training
    max_minutes: float | None = None  # stop learning after this much wall time (budgeted runs)
    progress: bool = True

    def env_kwargs(self) -> dict:
        return {
            "robot": self.robot, "task": self.task, "episode_steps": self.episode_steps,
            "arc_profile": self.arc_profile, "obstacle_max_offset": self.obstacle_max_offset,
            "action_mode": self.action_mode, "collisions": self.collisions,
            "observation": self.observation.as_dict(), "reward": self.reward.as_dict(),
        }


class RewardFloor(gym.RewardWrapper):
    """Clip each step's reward from below at ``floor`` (training only).

    With collisions off, an arm link through the obstacle centre costs
    c3·R_O = −200 per step under Table II's constants, against a few units for
    the target term; a handful of such steps then set the scale of the reward
    normaliser and of the batch's advantages, and the reaching signal of every
    other episode is lost under it. The other terms total at most about −8 per
    step (target 1 m away at full speed), so a floor of −20 acts only where
    c3·R_O < −12, i.e. d_O < 1.8 cm with d_ref = 3 cm, p = 6: a link already
    inside the 3 cm obstacle. Everywhere else the reward is the paper's, and
    the evaluation figures (target error, clearance) do not use it.
    """

    def __init__(self, env, floor: float):
        super().__init__(env)
        self.floor = float(floor)

    def reward(self, reward):
        return max(float(reward), self.floor)


def _make_env(env_kwargs: dict, seed: int, log_file: str | None, reward_floor: float | None = None):
    kwargs = dict(env_kwargs)
    kwargs["observation"] = ObservationConfig(**kwargs["observation"])
    kwargs["reward"] = RewardConfig(**kwargs["reward"])
    env = ReachEnv(**kwargs)
    if reward_floor is not None:
        env = RewardFloor(env, reward_floor)
    env = Monitor(env, filename=log_file, info_keywords=EPISODE_INFO)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    return env


def make_vec_env(cfg: TrainConfig, n_envs: int, monitor_dir: Path | None):
    factories = [
        functools.partial(
            _make_env, cfg.env_kwargs(), cfg.seed * 1000 + rank,
            str(monitor_dir / f"env{rank}") if monitor_dir else None, cfg.reward_floor,
        )
        for rank in range(n_envs)
    ]
    if cfg.vec == "subproc":
        return SubprocVecEnv(factories, start_method="fork")
    if cfg.vec != "dummy":
        raise ValueError(f"vec must be 'dummy' or 'subproc', got {cfg.vec!r}")
    return DummyVecEnv(factories)


def measure_random_steps(venv, n_steps: int, seed: int) -> float:
    """Env steps/s of ``venv`` under uniformly random actions (no policy, no learning)."""
    rng = np.random.default_rng(seed)
    n_envs = venv.num_envs
    low, high = venv.action_space.low, venv.action_space.high
    venv.reset()
    rounds = max(1, n_steps // n_envs)
    start = time.perf_counter()
    for _ in range(rounds):
        venv.step(rng.uniform(low, high, size=(n_envs, len(low))).astype(np.float32))
    return rounds * n_envs / (time.perf_counter() - start)


class _ProgressAndCheckpoints(BaseCallback):
    """tqdm progress bar, episode-end reach statistics in the logs, periodic checkpoints."""

    def __init__(self, total: int, every: int, save, show_bar: bool, max_seconds: float | None = None):
        super().__init__()
        self.total, self.every, self.save, self.show_bar = total, every, save, show_bar
        self.next_checkpoint = every
        self.bar = None
        self.deadline = None if max_seconds is None else time.perf_counter() + max_seconds
        self.stopped_by_time = False

    def _on_training_start(self) -> None:
        if self.show_bar:
            self.bar = tqdm(total=self.total, unit="step", desc="training", dynamic_ncols=True)

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            episode = info.get("episode")
            if episode is not None:
                self.logger.record_mean("reach/final_target_distance_cm", 100 * episode["target_distance"])
                self.logger.record_mean("reach/final_obstacle_distance_cm", 100 * episode["obstacle_distance"])
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        if self.num_timesteps >= self.next_checkpoint:
            self.save(checkpoint_path(self.num_timesteps))
            self.next_checkpoint += self.every
        if self.deadline is not None and time.perf_counter() > self.deadline:
            self.stopped_by_time = True
            return False
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()


def checkpoint_path(steps: int) -> Path:
    """A run's checkpoint after ``steps`` environment steps, relative to its folder (``herd reach select`` reads them)."""
    return Path("checkpoints") / f"step_{steps:09d}.safetensors"


def start_at_the_reference(model) -> None:
    """Make a residual policy's mean action zero everywhere, so that it starts as the physical reference.

    Stable-Baselines3 initialises the last layer of the mean small but random (PPO's orthogonal
    gain 0.01), which adds noise to a reference that already tracks well: on human motion the
    best checkpoint of such runs came early, and still trailed the reference. Starting at zero,
    as residual reinforcement learning does, makes every departure from the reference one that
    training chose. The run also keeps this starting point as its step-0 checkpoint, so that
    selection can find that training did not help.
    """
    policy = model.policy
    if hasattr(policy, "action_net"):  # PPO, A2C, TRPO: the Gaussian's mean
        last = policy.action_net
    else:  # SAC (mu is the mean's layer), TD3 and DDPG (mu ends in a tanh)
        last = [m for m in policy.actor.mu.modules() if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.zero_()
    if hasattr(policy, "actor_target"):
        policy.actor_target.load_state_dict(policy.actor.state_dict())


def train(cfg: TrainConfig) -> dict:
    """Train one policy; writes ``policy.safetensors`` and ``summary.json`` under ``cfg.out_dir``."""
    algo = check_algo(cfg.algo)
    torch.set_num_threads(int(os.environ.get("HERD_TORCH_THREADS", "1")))
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n_envs = cfg.n_envs or default_n_envs(algo)
    wall_start = time.perf_counter()

    venv = make_vec_env(cfg, n_envs, out / "monitor")
    params = hyperparameters(algo, n_envs, venv.action_space.shape[0], cfg.n_steps, cfg.minibatches)
    for name in ("learning_rate", "ent_coef", "gamma", "gae_lambda", "target_kl"):
        value = getattr(cfg, name)
        if value is None:
            continue
        if name not in inspect.signature(ALGORITHMS[algo]).parameters:
            raise ValueError(f"{algo} has no {name} setting")
        params[name] = value
    if cfg.log_std_init is not None:
        params["policy_kwargs"]["log_std_init"] = cfg.log_std_init
    params.update(cfg.overrides)
    initial_lr = params["learning_rate"]
    if cfg.lr_schedule == "linear":
        if not isinstance(initial_lr, (int, float)):
            raise ValueError("lr_schedule='linear' needs a number as the learning rate, not a schedule")
        params["learning_rate"] = functools.partial(_linear_schedule, initial_lr)
    elif cfg.lr_schedule != "constant":
        raise ValueError(f"lr_schedule must be 'constant' or 'linear', got {cfg.lr_schedule!r}")
    # The reward normaliser divides by the spread of the return discounted as the algorithm does.
    venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=OBS_CLIP, gamma=params["gamma"])
    random_rate = measure_random_steps(venv, cfg.random_steps, cfg.seed) if cfg.random_steps else None

    numeric_params = {k: v for k, v in params.items() if isinstance(v, (int, float, str))}
    if isinstance(initial_lr, (int, float)):
        numeric_params["learning_rate"] = initial_lr
    model = ALGORITHMS[algo]("MlpPolicy", venv, seed=cfg.seed, verbose=0, device="cpu", **params)
    from_reference = cfg.action_mode == "residual" and not cfg.init_policy
    if cfg.init_policy:
        _copy_experience(model, venv, cfg.init_policy, algo, cfg)
    elif from_reference:
        start_at_the_reference(model)
    model.set_logger(configure(str(out / "logs"), ["csv", "tensorboard"]))

    meta = {
        "algo": algo, "env": cfg.env_kwargs(), "seed": cfg.seed, "n_envs": n_envs,
        "hyperparameters": dict(numeric_params, lr_schedule=cfg.lr_schedule),  # linear: the initial rate
        "init_policy": cfg.init_policy, "reward_floor": cfg.reward_floor,
        "run_id": uuid.uuid4().hex,  # tells this run's checkpoints from a rerun's in the same folder
    }
    if cfg.init_policy:
        meta["lineage"] = lineage_of(cfg.init_policy)

    def save(rel_path: Path, extra: dict | None = None) -> Path:
        return save_policy(out / rel_path, model.policy, dict(meta, **(extra or {}), steps=model.num_timesteps),
                           venv.obs_rms.mean, venv.obs_rms.var)

    if from_reference:
        save(checkpoint_path(0))  # the reference itself: a candidate for selection
    max_seconds = None if cfg.max_minutes is None else 60.0 * cfg.max_minutes
    callback = _ProgressAndCheckpoints(cfg.total_steps, cfg.checkpoint_every, save, cfg.progress, max_seconds)
    learn_start = time.perf_counter()
    model.learn(total_timesteps=cfg.total_steps, callback=CallbackList([callback]), progress_bar=False)
    learn_seconds = time.perf_counter() - learn_start
    wall_seconds = time.perf_counter() - wall_start

    summary = {
        "robot": cfg.robot, "algo": algo, "seed": cfg.seed, "task": cfg.task, "steps": int(model.num_timesteps),
        "n_envs": n_envs, "vec": cfg.vec,
        "random_action_steps_per_s": round(random_rate, 1) if random_rate else None,
        "training_steps_per_s": round(model.num_timesteps / learn_seconds, 1),
        "wall_time_s": round(wall_seconds, 1),
        "final_target_distance_cm": _recent_episode_mean(model, "target_distance"),
        "init_policy": cfg.init_policy,
        "stopped_by_time_budget": callback.stopped_by_time,
    }
    save(Path("policy.safetensors"), {"training": summary})
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    (out / "config.json").write_text(json.dumps(_jsonable(asdict(cfg)), indent=2))
    venv.close()
    return summary


def lineage_of(path: str | Path) -> list[dict]:
    """The training stages behind a policy file, oldest first, the file's own stage last.

    Each stage records its task, the steps of the policy it handed on and the
    wall time of its whole run, so a continued policy's full budget stays known
    after the files it came from are replaced.
    """
    meta, _ = read_policy_file(path)
    training = meta.get("training", {})
    stage = {"policy": Path(path).name, "task": meta["env"].get("task"), "steps": meta.get("steps"),
             "run_wall_time_s": training.get("wall_time_s")}
    return list(meta.get("lineage", [])) + [stage]


def _linear_schedule(initial: float, progress_remaining: float) -> float:
    """SB3 schedule: ``initial`` at the start, 0 at the last step (progress_remaining 1 -> 0)."""
    return initial * progress_remaining


def _copy_experience(model, venv: VecNormalize, path: str, algo: str, cfg: TrainConfig) -> None:
    """Start from an earlier policy: same weights, same observation statistics.

    The new run may observe more than the old one (e.g. ``target_velocity`` on
    top of a sub-task-1 policy): the old blocks keep their weights and
    statistics, the new inputs start with zero weights (unit statistics), so the
    copied policy acts exactly as before until it learns to use them.
    """
    meta, tensors = read_policy_file(path)
    if check_algo(meta["algo"]) != algo:
        raise ValueError(f"{path} holds a {meta['algo']} policy; cannot continue it with {algo}")
    if meta["env"]["robot"] != cfg.robot:
        raise ValueError(f"{path} was trained on {meta['env']['robot']}; cannot continue it on {cfg.robot}")
    columns = _copied_columns(meta["env"], cfg)
    state = {k[len("policy."):]: v for k, v in tensors.items() if k.startswith("policy.")}
    current = model.policy.state_dict()
    n_old, n_new = len(columns), venv.observation_space.shape[0]
    for key, value in state.items():
        target = current.get(key)
        if n_new != n_old and target is not None and value.ndim == 2 and value.shape[1] == n_old \
                and tuple(target.shape) == (value.shape[0], n_new):  # a first layer: one column per input
            widened = torch.zeros_like(target)
            widened[:, columns] = value.to(target.dtype)
            state[key] = widened
    try:
        model.policy.load_state_dict(state)
    except RuntimeError as err:
        raise ValueError(f"{path} does not fit this environment's observation/action sizes ({err})") from None
    if "obs_rms.mean" in tensors:
        mean, var = np.zeros_like(venv.obs_rms.mean), np.ones_like(venv.obs_rms.var)
        mean[columns], var[columns] = tensors["obs_rms.mean"].numpy(), tensors["obs_rms.var"].numpy()
        venv.obs_rms.mean, venv.obs_rms.var = mean, var
        venv.obs_rms.count = 1e4  # trust the copied statistics; keep updating them


def _copied_columns(old_env: dict, cfg: TrainConfig) -> np.ndarray:
    """Where each observation entry of the old policy sits in this run's observation."""
    def layout(robot: str, observation: ObservationConfig) -> list[tuple[str, int]]:
        probe = ReachEnv(robot=robot, observation=observation)
        probe.close()
        return probe.layout

    old_layout = layout(old_env["robot"], ObservationConfig(**old_env.get("observation", {})))
    starts, offset = {}, 0
    for name, size in layout(cfg.robot, cfg.observation):
        starts[name] = (offset, size)
        offset += size
    columns = []
    for name, size in old_layout:
        if starts.get(name, (None, None))[1] != size:
            raise ValueError(f"the copied policy observes {name!r}, which this run's observation lacks")
        columns.extend(range(starts[name][0], starts[name][0] + size))
    return np.array(columns, dtype=int)


def _recent_episode_mean(model, key: str, last: int = 100) -> float | None:
    episodes = list(model.ep_info_buffer)[-last:]
    if not episodes or key not in episodes[0]:
        return None
    return round(100 * float(np.mean([e[key] for e in episodes])), 2)


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    return value
