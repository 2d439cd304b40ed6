"""A gymnasium ``Env`` around any robosuite environment.

robosuite's own ``GymWrapper`` imports ``h5py`` without declaring it, declares
a float32 observation space but returns float64 arrays, leaves ``metadata``
None, ignores ``reset(seed=...)`` for robosuite's own random generator, and
reports the horizon as ``terminated`` (NOTES §1). This adapter fixes each:

* ``metadata`` names the render modes and ``render_fps`` = the control frequency;
* observations are the chosen observables flattened and cast to the declared dtype;
* ``reset(seed=s)`` re-seeds the environment's ``np.random.Generator``
  (``env.rng``, robosuite 1.5) *in place*, because the placement samplers and
  robots hold a reference to that same object — rebinding ``env.rng`` would
  leave them on the old stream. ``reset()`` without a seed continues the stream;
* reaching the horizon is ``truncated``; ``terminated`` is only an environment's
  own terminal condition (robosuite ``done`` before the horizon), or success
  when ``terminate_on_success`` is set;
* ``info["success"]`` is the environment's ``_check_success()``.

Observation noise/delay "corrupters" of robosuite observables draw from
NumPy's global generator; they are off in the stock environments. Where a user
enables them, pass ``seed_global_numpy=True`` to seed that generator too.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

RENDER_MODES = ("rgb_array",)


def default_observation_keys(env) -> list[str]:
    """The vector observables robosuite's GymWrapper uses: object state, then each robot's proprioception."""
    keys = []
    if getattr(env, "use_object_obs", False):
        keys.append("object-state")
    keys += [f"robot{i}_proprio-state" for i in range(len(env.robots))]
    return keys


class RobosuiteGymEnv(gym.Env):
    """gymnasium view of a robosuite environment (vector observations, Box actions).

    Args:
        env: a robosuite environment (``robosuite.make(...)`` or a herd environment).
        keys: observables to concatenate, in order (default :func:`default_observation_keys`).
        obs_dtype: dtype of the observation space and of every observation.
        render_mode: None or ``"rgb_array"`` (needs ``has_offscreen_renderer=True``).
        camera, width, height: what ``render()`` shows.
        terminate_on_success: end the episode (``terminated``) once the task succeeds.
        seed_global_numpy: also seed ``np.random`` on ``reset(seed=...)``.
    """

    def __init__(
        self,
        env,
        keys: list[str] | None = None,
        *,
        obs_dtype=np.float32,
        render_mode: str | None = None,
        camera: str = "frontview",
        width: int = 256,
        height: int = 256,
        terminate_on_success: bool = False,
        seed_global_numpy: bool = False,
    ):
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}")
        if render_mode == "rgb_array" and not getattr(env, "has_offscreen_renderer", False):
            raise ValueError("render_mode='rgb_array' needs the robosuite env made with has_offscreen_renderer=True")
        self.env = env
        self.render_mode = render_mode
        self.camera, self.width, self.height = camera, int(width), int(height)
        self.terminate_on_success = terminate_on_success
        self.seed_global_numpy = seed_global_numpy
        self.obs_dtype = np.dtype(obs_dtype)
        self.metadata = {"render_modes": list(RENDER_MODES), "render_fps": float(env.control_freq)}

        observation = env.reset()
        self.keys = list(keys) if keys is not None else default_observation_keys(env)
        missing = [k for k in self.keys if k not in observation]
        if missing:
            raise ValueError(f"observation keys {missing} are not observables of {type(env).__name__}; it has {sorted(observation)}")
        self._sizes = {k: int(np.asarray(observation[k]).size) for k in self.keys}
        flat = self._flatten(observation)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=flat.shape, dtype=self.obs_dtype)
        low, high = env.action_spec
        self.action_space = spaces.Box(np.asarray(low, np.float32), np.asarray(high, np.float32), dtype=np.float32)

    def _flatten(self, observation: dict) -> np.ndarray:
        parts = []
        for key in self.keys:
            value = np.asarray(observation[key], dtype=self.obs_dtype).reshape(-1)
            if value.size != self._sizes[key]:
                raise ValueError(f"observable {key!r} changed size from {self._sizes[key]} to {value.size}")
            parts.append(value)
        return np.concatenate(parts) if parts else np.zeros(0, self.obs_dtype)

    @property
    def observation_layout(self) -> list[tuple[str, int]]:
        """``(observable, size)`` pairs of the flat observation, in order (stored beside saved policies)."""
        return [(key, self._sizes[key]) for key in self.keys]

    def observation_slices(self) -> dict[str, slice]:
        """Where each observable sits in the flat observation."""
        out, start = {}, 0
        for key in self.keys:
            out[key] = slice(start, start + self._sizes[key])
            start += self._sizes[key]
        return out

    def observable_slices(self) -> dict[str, slice]:
        """Where each of robosuite's observables sits in the flat observation, modalities opened up.

        A key such as ``robot0_proprio-state`` is robosuite's concatenation of its
        modality's active observables in their registration order
        (``robot0_joint_pos``, ``robot0_joint_vel``, ...); each gets its own slice.
        """
        observation = self.env._get_observations(force_update=True)
        out, start = {}, 0
        for key in self.keys:
            modality = key[: -len("-state")] if key.endswith("-state") else None
            names = [name for name, observable in self.env._observables.items()
                     if modality is not None and observable.modality == modality
                     and observable.is_enabled() and observable.is_active()]
            for name in names or [key]:
                size = int(np.asarray(observation[name]).size)
                out[name] = slice(start, start + size)
                start += size
            if start != self.observation_slices()[key].stop:
                raise ValueError(f"observable {key!r} is not the concatenation of its modality's observables {names}")
        return out

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            fresh = np.random.default_rng(seed)
            self.env.rng.bit_generator.state = fresh.bit_generator.state
            self.env.seed = seed
            if self.seed_global_numpy:
                np.random.seed(seed)
        observation = self.env.reset()
        return self._flatten(observation), {"success": bool(self.env._check_success())}

    def step(self, action):
        action = np.asarray(action, dtype=np.float64).reshape(self.action_space.shape)
        observation, reward, done, info = self.env.step(action)
        info = dict(info)
        success = bool(self.env._check_success())
        info["success"] = success
        at_horizon = (self.env.timestep >= self.env.horizon) and not self.env.ignore_done
        terminated = bool(done and not at_horizon) or (self.terminate_on_success and success)
        return self._flatten(observation), float(reward), terminated, bool(at_horizon and not terminated), info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        image = self.env.sim.render(camera_name=self.camera, width=self.width, height=self.height)
        return np.ascontiguousarray(image[::-1])  # MuJoCo's image rows start at the bottom

    def close(self):
        self.env.close()


def make_gym_env(env_name: str, *, gym_kwargs: dict | None = None, **robosuite_kwargs) -> RobosuiteGymEnv:
    """``robosuite.make(env_name, **robosuite_kwargs)`` (herd environments included) as a gymnasium Env."""
    import herd_robosuite  # noqa: F401  (registers the herd robots and environments)
    import robosuite

    robosuite_kwargs.setdefault("has_renderer", False)
    robosuite_kwargs.setdefault("use_camera_obs", False)
    gym_kwargs = dict(gym_kwargs or {})
    if gym_kwargs.get("render_mode") == "rgb_array":
        robosuite_kwargs.setdefault("has_offscreen_renderer", True)
    else:
        robosuite_kwargs.setdefault("has_offscreen_renderer", False)
    return RobosuiteGymEnv(robosuite.make(env_name, **robosuite_kwargs), **gym_kwargs)
