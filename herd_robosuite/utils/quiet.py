"""Silence robosuite's console spam without touching robosuite's folder, and keep MuJoCo's warnings off stdout.

robosuite reads ``robosuite.macros_private`` at import time if such a module
exists; a module registered in ``sys.modules`` under that name is enough. Users
who ship their own private macro file keep it: we only step in where none is
importable. If robosuite was imported before us, the logger is lowered directly.
"""
from __future__ import annotations

import importlib.util
import logging
import os
import sys
import types

_LEVEL = os.environ.get("HERD_ROBOSUITE_LOG_LEVEL", "ERROR")


def silence_robosuite() -> None:
    if "robosuite" not in sys.modules and "robosuite.macros_private" not in sys.modules:
        # Look for the user's own private macro file without importing robosuite.
        spec = importlib.util.find_spec("robosuite")
        folders = list(spec.submodule_search_locations or []) if spec else []
        has_private = any(os.path.exists(os.path.join(f, "macros_private.py")) for f in folders)
        if not has_private:
            private = types.ModuleType("robosuite.macros_private")
            private.CONSOLE_LOGGING_LEVEL = _LEVEL
            sys.modules["robosuite.macros_private"] = private
    # robosuite's import also tries optional packages and warns when absent.
    logging.getLogger("robosuite_logs").setLevel(_LEVEL)
    import robosuite  # noqa: F401  (import under the quiet settings)
    from robosuite.utils.log_utils import ROBOSUITE_DEFAULT_LOGGER

    ROBOSUITE_DEFAULT_LOGGER.setLevel(_LEVEL)
    for handler in ROBOSUITE_DEFAULT_LOGGER.handlers:
        handler.setLevel(_LEVEL)


def mujoco_warnings_to_stderr() -> None:
    """Send MuJoCo's warnings to stderr: the library prints them on stdout, inside a command's JSON.

    MuJoCo still counts each warning in ``MjData.warning``; only where its message goes changes.
    """
    import mujoco

    mujoco.set_mju_user_warning(lambda message: print(f"MuJoCo warning: {message}", file=sys.stderr))
