"""Idle parts of a robot: actions that move nothing, observations that never change.

On the α = 0 robot the arm is welded in its confinement and the gripper's
synchronised joints are frozen, yet both have their place in the action (the
arm's controller, the grip command) and in the observation (the arm's joint
readings, the synchronised joints' positions and velocities), because the
layout is the same on every robot of the evolution. A policy trained there
can have learned nothing about them, but it still has weights for them:

- the **idle actions' outputs** drift with every update (their gradient is
  pure noise). Harmless while they move nothing, they command the arm or the
  gripper the moment the evolution frees them;
- the **idle observations' inputs** read the weld's sub-millimetre give,
  which the observation normaliser scales up to unit variance. The first
  change of the robot moves the arm by centimetres, that is hundreds of
  standard deviations, and the clipped ±10 inputs swamp the hidden layer.

:meth:`IdleParts.neutralise` zeroes both: the idle outputs' rows of the last
layer (their bias set to each action's neutral value) and the idle inputs'
columns of the first layer. On the robot where they are idle this changes
nothing the policy does. :meth:`IdleParts.parameter_mask` says which
parameters stay fixed while training there (NPG leaves them alone), so the
policy is still neutral when the evolution reaches a robot where they act.
The public HERD implementation starts new outputs at zero weight for the
same reason; here every output exists from the start and is held instead.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import nn


@dataclass(frozen=True)
class IdleParts:
    """Idle action dimensions with their neutral values, and idle observation dimensions.

    :param actions: ``(index, neutral value)`` pairs of actions that move nothing.
    :param observations: indices of observations that never change.
    """

    actions: tuple[tuple[int, float], ...] = ()
    observations: tuple[int, ...] = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "actions", tuple(sorted((int(i), float(v)) for i, v in self.actions)))
        object.__setattr__(self, "observations", tuple(sorted(int(i) for i in self.observations)))

    def __bool__(self) -> bool:
        return bool(self.actions or self.observations)

    @property
    def action_indices(self) -> list[int]:
        return [i for i, _ in self.actions]

    def _check(self, policy) -> tuple[nn.Linear, nn.Linear]:
        linears = [m for m in policy.mean_net if isinstance(m, nn.Linear)]
        bad_a = [i for i in self.action_indices if not 0 <= i < policy.act_dim]
        bad_o = [i for i in self.observations if not 0 <= i < policy.obs_dim]
        if bad_a or bad_o:
            raise ValueError(f"idle parts out of range for a policy of {policy.obs_dim} observations and "
                             f"{policy.act_dim} actions: actions {bad_a}, observations {bad_o}")
        return linears[0], linears[-1]

    @torch.no_grad()
    def neutralise(self, policy) -> None:
        """Zero the idle outputs' weights (bias: their neutral values) and the idle inputs' weights, in place."""
        first, last = self._check(policy)
        for index, value in self.actions:
            last.weight[index] = 0.0
            last.bias[index] = value
        if self.observations:
            first.weight[:, list(self.observations)] = 0.0

    def is_neutral(self, policy, atol: float = 0.0) -> bool:
        """Whether ``policy`` is as :meth:`neutralise` leaves it."""
        first, last = self._check(policy)
        rows = self.action_indices
        ok = True
        if rows:
            neutral = torch.tensor([v for _, v in self.actions], dtype=last.bias.dtype)
            ok &= bool(last.weight[rows].abs().max() <= atol) and bool((last.bias[rows] - neutral).abs().max() <= atol)
        if self.observations:
            ok &= bool(first.weight[:, list(self.observations)].abs().max() <= atol)
        return ok

    def parameter_mask(self, policy) -> torch.Tensor:
        """1 for each of ``policy``'s parameters (``parameters()`` order, flattened) that training may change, else 0.

        Held: the idle outputs' weight rows, biases and log-stds, and the idle inputs' weight columns.
        """
        first, last = self._check(policy)
        masks = []
        for param in policy.parameters():
            mask = torch.ones_like(param)
            if param is last.weight or param is last.bias or param is policy.log_std:
                mask[self.action_indices] = 0.0
            if param is first.weight and self.observations:
                mask[:, list(self.observations)] = 0.0
            masks.append(mask.reshape(-1))
        return torch.cat(masks)

    def to_dict(self) -> dict:
        return {"actions": [list(a) for a in self.actions], "observations": list(self.observations)}

    @classmethod
    def from_dict(cls, data: dict | None) -> "IdleParts":
        data = data or {}
        return cls(tuple(tuple(a) for a in data.get("actions", ())), tuple(data.get("observations", ())))
