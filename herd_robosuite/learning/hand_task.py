"""The DexYCB hand task as a learning environment (``herd train-expert``, ``herd evaluate``).

:class:`HandTaskFactory` is the picklable factory the sampler sends to its
workers. It builds ``HerdDexYCB`` on one of three kinds of robot:

- ``robot="hand"``: the α = 0 robot of ``target``, where the evolution starts
  (the Adroit hand on its frozen, confined arm); the expert is trained here;
- ``robot="herd"``: the evolving robot of ``target`` at ``alpha``;
- a stock robosuite robot (``"Sawyer"``, ``"Jaco"``, ``"Panda"``), to try a
  final policy on the real robot model.

and wraps it in :class:`~herd_robosuite.learning.hand_env.HandTaskEnv` (or, for a
stock robot presented as the α = 1 robot, in
:class:`~herd_robosuite.learning.stock_adapter.StockRobotAdapter`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from herd_robosuite.learning.hand_env import SERVO_MODES, SERVO_RATE, HandTaskEnv

HAND = "hand"
HERD = "herd"
STOCK_ROBOTS = ("Sawyer", "Jaco", "Panda")
ADAPTED_ROBOTS = ("Sawyer", "Jaco")  # the stock robots the evolution ends at (interface="herd")
INTERFACES = ("stock", "herd")


@dataclass(frozen=True)
class HandTaskFactory:
    """``HerdDexYCB`` of ``scene`` on ``robot`` as a :class:`HandTaskEnv` (see the module docstring).

    :param scene: embedded scene name (``herd scenes``) or DexYCB sequence folder.
    :param robot: ``"hand"``, ``"herd"`` (with ``alpha``) or a stock robot of :data:`STOCK_ROBOTS`.
    :param target: ``"sawyer"`` or ``"jaco"``: whose evolving robot ``hand``/``herd`` mean.
    :param alpha: the α of ``robot="herd"`` (a number for every parameter, or a tuple of D values).
    :param horizon: steps per episode (200, HERD Table 3).
    :param servo_targets: the hand's action, ``"incremental"`` or ``"absolute"``
        (see :class:`HandTaskEnv`); None: incremental on herd robots, absolute on
        stock robots (which have no hand servos).
    :param servo_rate: normalised target change per unit of incremental action and step.
    :param end_on_success: end episodes once they succeed.
    :param interface: on ``"Sawyer"``/``"Jaco"``, ``"herd"`` presents the stock robot with the
        alpha = 1 robot's observation and action (:class:`StockRobotAdapter`), so that a
        policy of the evolving robot runs on it; ``"stock"`` (the default) is robosuite's own.
    """

    scene: str | None = None
    robot: str = HAND
    target: str = "sawyer"
    alpha: float | tuple = 0.0
    horizon: int = 200
    servo_targets: str | None = None
    servo_rate: float = SERVO_RATE
    end_on_success: bool = True
    interface: str = "stock"

    def __post_init__(self):
        if self.robot not in (HAND, HERD) + STOCK_ROBOTS:
            raise ValueError(f"unknown robot {self.robot!r}; expected {HAND!r}, {HERD!r} or one of {STOCK_ROBOTS}")
        if self.robot != HERD and np.any(np.asarray(self.alpha) != 0.0):
            raise ValueError(f"alpha is only used with robot={HERD!r}; got robot={self.robot!r}, alpha={self.alpha}")
        if self.servo_targets is not None and self.servo_targets not in SERVO_MODES:
            raise ValueError(f"unknown servo_targets {self.servo_targets!r}; expected one of {SERVO_MODES}")
        if self.interface not in INTERFACES:
            raise ValueError(f"unknown interface {self.interface!r}; expected one of {INTERFACES}")
        if self.interface == "herd" and self.robot not in ADAPTED_ROBOTS:
            raise ValueError(f"the alpha = 1 robot's interface exists for the stock robots {ADAPTED_ROBOTS}, "
                             f"not for robot {self.robot!r}")
        if self.servo_targets == "incremental" and self.robot in STOCK_ROBOTS and self.interface != "herd":
            raise ValueError(f"incremental servo targets drive the hand's servos; stock robot {self.robot!r} has none "
                             f"(interface='herd' presents it with the alpha = 1 robot's)")

    @property
    def servo_mode(self) -> str:
        """The hand's action this factory's envs use."""
        if self.servo_targets is not None:
            return self.servo_targets
        return "absolute" if self.robot in STOCK_ROBOTS else "incremental"

    def make_robosuite_env(self):
        """The bare ``HerdDexYCB`` robosuite environment."""
        import herd_robosuite  # noqa: F401  (registers the herd robots and environments)
        import robosuite

        from herd_robosuite.evolution.manager import controller_config, make_env
        from herd_robosuite.tasks.dexycb_env import DEFAULT_SCENE

        options = dict(scene=self.scene or DEFAULT_SCENE, horizon=self.horizon, ignore_done=False)
        if self.robot in (HAND, HERD):
            alpha = 0.0 if self.robot == HAND else (list(self.alpha) if isinstance(self.alpha, tuple) else self.alpha)
            return make_env("HerdDexYCB", self.target, alpha, **options)
        if self.robot in ("Sawyer", "Jaco"):
            options["controller_configs"] = controller_config(self.robot.lower())
        # No initialisation noise: the stock arm starts exactly where its target's alpha = 1 robot does.
        return robosuite.make("HerdDexYCB", robots=self.robot, has_renderer=False, has_offscreen_renderer=False,
                              use_camera_obs=False, hard_reset=False, initialization_noise=None, **options)

    def __call__(self) -> HandTaskEnv:
        if self.interface == "herd":
            from herd_robosuite.learning.stock_adapter import StockRobotAdapter

            return StockRobotAdapter(self.make_robosuite_env(), servo_rate=self.servo_rate,
                                     end_on_success=self.end_on_success)
        return HandTaskEnv(self.make_robosuite_env(), obs_dtype=np.float64, servo_targets=self.servo_mode,
                           servo_rate=self.servo_rate, end_on_success=self.end_on_success)
