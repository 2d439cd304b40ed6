"""The DexYCB hand task as a learning environment (``herd train-expert``, ``herd evaluate``).

:class:`HandTaskFactory` is the picklable factory the sampler sends to its
workers. It builds ``HerdDexYCB`` on one of three kinds of robot:

- ``robot="hand"``: the α = 0 robot of ``target``, where the evolution starts
  (the Adroit hand on its frozen, confined arm); the expert is trained here;
- ``robot="herd"``: the evolving robot of ``target`` at ``alpha``;
- a stock robosuite robot (``"Sawyer"``, ``"Jaco"``, ``"Panda"``), to try a
  final policy on the real robot model.

and wraps it in :class:`HandTaskEnv`, whose ``info["success"]`` is the
*episode's* success (at the goal for ``success_steps`` steps so far) — the
flag the sampler reads from an episode's last step — and which starts
episodes at demonstration frames for the reverse curriculum.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from herd_robosuite.gym_adapter import RobosuiteGymEnv

HAND = "hand"
HERD = "herd"
STOCK_ROBOTS = ("Sawyer", "Jaco", "Panda")


class HandTaskEnv(RobosuiteGymEnv):
    """``HerdDexYCB`` through the gymnasium adapter, resettable to demonstration frames.

    ``info["success"]`` is the episode's success so far; ``info["at_goal"]`` the
    per-step goal test.
    """

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        observation, info = super().reset(seed=seed, options=options)
        return observation, {"success": False, "at_goal": info["success"]}

    def step(self, action):
        observation, reward, terminated, truncated, info = super().step(action)
        info["at_goal"] = info["success"]
        info["success"] = bool(self.env.episode_success)
        return observation, reward, terminated, truncated, info

    def reset_to_state(self, state):
        """Start the episode at demonstration frame ``state`` (an int, or a ``DemoState``)."""
        observation = self.env.reset_to_state(state)
        return self._flatten(observation), {"success": False, "at_goal": bool(self.env.object_at_goal())}

    @property
    def num_demo_frames(self) -> int:
        return self.env.num_demo_frames


@dataclass(frozen=True)
class HandTaskFactory:
    """``HerdDexYCB`` of ``scene`` on ``robot`` as a :class:`HandTaskEnv` (see the module docstring).

    :param scene: embedded scene name (``herd scenes``) or DexYCB sequence folder.
    :param robot: ``"hand"``, ``"herd"`` (with ``alpha``) or a stock robot of :data:`STOCK_ROBOTS`.
    :param target: ``"sawyer"`` or ``"jaco"``: whose evolving robot ``hand``/``herd`` mean.
    :param alpha: the α of ``robot="herd"`` (a number for every parameter, or a tuple of D values).
    :param horizon: steps per episode (200, HERD Table 3).
    """

    scene: str | None = None
    robot: str = HAND
    target: str = "sawyer"
    alpha: float | tuple = 0.0
    horizon: int = 200

    def __post_init__(self):
        if self.robot not in (HAND, HERD) + STOCK_ROBOTS:
            raise ValueError(f"unknown robot {self.robot!r}; expected {HAND!r}, {HERD!r} or one of {STOCK_ROBOTS}")
        if self.robot != HERD and np.any(np.asarray(self.alpha) != 0.0):
            raise ValueError(f"alpha is only used with robot={HERD!r}; got robot={self.robot!r}, alpha={self.alpha}")

    def make_robosuite_env(self):
        """The bare ``HerdDexYCB`` robosuite environment."""
        import herd_robosuite  # noqa: F401  (registers the herd robots and environments)
        import robosuite

        from herd_robosuite.evolution import controller_config, make_env
        from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE

        options = dict(scene=self.scene or DEFAULT_SCENE, horizon=self.horizon, ignore_done=False)
        if self.robot in (HAND, HERD):
            alpha = 0.0 if self.robot == HAND else (list(self.alpha) if isinstance(self.alpha, tuple) else self.alpha)
            return make_env("HerdDexYCB", self.target, alpha, **options)
        if self.robot in ("Sawyer", "Jaco"):
            options["controller_configs"] = controller_config(self.robot.lower())
        return robosuite.make("HerdDexYCB", robots=self.robot, has_renderer=False, has_offscreen_renderer=False,
                              use_camera_obs=False, hard_reset=False, **options)

    def __call__(self) -> HandTaskEnv:
        return HandTaskEnv(self.make_robosuite_env(), obs_dtype=np.float64)
