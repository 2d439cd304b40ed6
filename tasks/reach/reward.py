"""The reach-with-obstacle reward of section II-B of the paper.

    r = c1·R_T + c2·R_A + c3·R_O + c4·R_X

R_T is a (negated) Huber loss of the fingertip-to-target distance, R_A = −‖a‖²
penalises large actions (so the arm stops once it is there), R_O penalises
coming near the obstacle centre and R_X penalises large hinge angles (with
collisions off in training, bending far is how an arm "passes through itself").
The defaults are the optimal constants of the paper's Table II.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class RewardConfig:
    """Constants of the reward (Table II, "optimal value" column)."""

    c1: float = 1500.0  # weight of the target term R_T
    c2: float = 10.0  # weight of the action term R_A
    c3: float = 200.0  # weight of the obstacle term R_O
    c4: float = 0.01  # weight of the joint-angle term R_X
    delta: float = 0.005  # Huber parameter δ (m): quadratic below, linear above
    p: float = 6.0  # decay exponent of R_O
    d_ref: float = 0.03  # distance scale of R_O (m), about the obstacle's size

    def __post_init__(self):
        for name in ("delta", "d_ref", "p"):
            if getattr(self, name) <= 0:
                raise ValueError(f"reward constant {name} must be > 0, got {getattr(self, name)}")

    def as_dict(self) -> dict:
        return asdict(self)


#: Table II's "estimated value" column where it differs from the optimal one: the
#: constants the paper's Fig. 3-5 were trained with, before its Fig. 7 sweep.
ESTIMATED_CONSTANTS = {"c1": 1000.0, "c3": 60.0, "delta": 0.01, "p": 8.0}


def target_term(distance: float, delta: float) -> float:
    """R_T = −L_δ(d): −d²/2 inside |d| < δ, −δ(|d| − δ/2) outside."""
    d = abs(float(distance))
    if d < delta:
        return -0.5 * d * d
    return -delta * (d - 0.5 * delta)


def action_term(action: np.ndarray) -> float:
    """R_A = −‖a‖², with a the joint displacement commanded this step (rad)."""
    a = np.asarray(action, dtype=float)
    return -float(a @ a)


def obstacle_term(obstacle_distance: float, d_ref: float, p: float) -> float:
    """R_O = −(d_ref / (d_O + d_ref))^p, d_O the arm's distance to the obstacle centre.

    d_O is clipped at 0: with collisions off in training the arm may pass through
    the centre, where the penalty is largest (−1).
    """
    d_o = max(float(obstacle_distance), 0.0)
    return -((d_ref / (d_o + d_ref)) ** p)


def joint_term(hinge_angles: np.ndarray) -> float:
    """R_X = Σ_n min(0, π/2 − |θ_n|) over the hinge joints.

    The paper writes θ_n; a hinge bent to −170° passes through the arm just as
    +170° does, so the magnitude is used.
    """
    theta = np.abs(np.asarray(hinge_angles, dtype=float))
    return float(np.minimum(0.0, np.pi / 2 - theta).sum())


def reward_terms(
    target_distance: float,
    action: np.ndarray,
    obstacle_distance: float,
    hinge_angles: np.ndarray,
    config: RewardConfig,
) -> dict[str, float]:
    """Each unweighted term and the weighted total ``reward``."""
    terms = {
        "R_T": target_term(target_distance, config.delta),
        "R_A": action_term(action),
        "R_O": obstacle_term(obstacle_distance, config.d_ref, config.p),
        "R_X": joint_term(hinge_angles),
    }
    terms["reward"] = (
        config.c1 * terms["R_T"] + config.c2 * terms["R_A"] + config.c3 * terms["R_O"] + config.c4 * terms["R_X"]
    )
    return terms
