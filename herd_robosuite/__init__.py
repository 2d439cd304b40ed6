"""herd-robosuite: evolve a human hand into a commercial robot, inside robosuite.

Importing this package registers every herd robot, gripper and environment with
robosuite (so ``robosuite.make(..., robots="HerdSawyer")`` works) and quiets
robosuite's console logging.
"""
import os

# Offscreen rendering without a display: EGL (works on CPU through Mesa's llvmpipe).
# MuJoCo reads this when first imported, so it is set before robosuite is.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from herd_robosuite.utils.quiet import silence_robosuite  # noqa: E402

silence_robosuite()

from herd_robosuite import models  # noqa: E402,F401  (registers robots and grippers)
from herd_robosuite import tasks  # noqa: E402,F401  (registers environments)

__version__ = "0.1.0"
