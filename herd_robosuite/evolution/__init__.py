"""The evolving robot: robosuite environments of the hand-robot at any α, and the search for a path along α.

- :mod:`~herd_robosuite.evolution.manager`: ``make_env`` and ``set_alpha`` (in place), the
  environments every other stage builds on;
- :mod:`~herd_robosuite.evolution.checks` and :mod:`~herd_robosuite.evolution.render`: that α = 0 is
  Adroit and α = 1 the stock gripper, measured and pictured;
- :mod:`~herd_robosuite.evolution.evolve`: ``herd evolve``, the expert carried along a path of
  robots (DEPS and its baselines), with the path geometry in :mod:`~herd_robosuite.evolution.deps`.
"""
from herd_robosuite.evolution.manager import STOCK, controller_config, make_env, set_alpha

__all__ = ["STOCK", "controller_config", "make_env", "set_alpha"]
