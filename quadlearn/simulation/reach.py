"""The reachable gait space (issue 10): the policies whose parameters mean what they say.

A policy is reachable when, over its whole gait cycle, every foot target lies within REACH_TOLERANCE of a toe
position the leg can take (its segment lengths and joint ranges): then its parameters mean what they say. The
feed-forward controls that make the actuators' activation follow those targets may leave the actuators' control
range; by default that is physics (the controls are clipped in simulation, and the trial records the share of
saturated samples and how far the toes lag their targets), and a config may make it a limit too
(`SimulatorConfig.control_limit`, the earlier rule). `Demands` says how far a batch of policies asks beyond each.

Every search keeps to this space by one rule, `project_along`: a move from a reachable policy toward a candidate
that is not reachable is cut back along the straight segment between them to a reachable point on the space's
boundary, found by bisection to 1/PROJECTION_STEPS of the move (4 halvings). The candidate's own demands are
kept for the record: how far out of reach it asked.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

REACH_TOLERANCE = 0.002  # [m]: a foot target this close to the toe position the IK reaches counts as reached
PROJECTION_STEPS = 16  # a projected move stops on a multiple of 1/16 of its length (a power of 2)


@dataclass(frozen=True)
class Demands:
    """How far each of a batch of policies asks beyond the legs' reach [m] and the controls' range [share]."""

    reach_excess: np.ndarray  # (P,) the largest distance between a foot target and the toe position reached [m]
    control_excess: np.ndarray  # (P,) the largest excursion of a control beyond its range, as a share of the range
    control_limit: float | None = None  # the control excess a reachable policy may ask (None: no limit)

    @property
    def reachable(self) -> np.ndarray:
        """Return, per policy, whether its targets are reached (and its controls within `control_limit`, if set)."""
        reached = self.reach_excess <= REACH_TOLERANCE
        return reached if self.control_limit is None else reached & (self.control_excess <= self.control_limit)

    @classmethod
    def none(cls, count: int) -> Demands:
        """Return the demands of `count` policies that ask nothing beyond any limit."""
        return cls(np.zeros(count), np.zeros(count))

    def __getitem__(self, index) -> Demands:
        return Demands(self.reach_excess[index], self.control_excess[index], self.control_limit)


DemandsOf = Callable[[np.ndarray], Demands]


def project_along(origin: np.ndarray, candidates: np.ndarray, demands_of: DemandsOf,
                  steps: int = PROJECTION_STEPS) -> tuple[np.ndarray, np.ndarray, Demands]:
    """Return the candidates (C, 6) moved back toward the reachable `origin` (6,) until reachable, the share of
    each move kept (C,) in {0, 1/steps, ..., 1} (`steps` a power of 2), and the candidates' own demands (before
    the move back)."""
    asked = demands_of(candidates)
    scale = np.ones(len(candidates))
    out = np.flatnonzero(~asked.reachable)
    if len(out):
        inside, outside = np.zeros(len(out)), np.ones(len(out))  # shares known reachable / not reachable
        moves = candidates[out] - origin
        for _ in range(int(np.log2(steps))):
            middle = (inside + outside) / 2
            reachable = demands_of(origin + middle[:, None] * moves).reachable
            inside, outside = np.where(reachable, middle, inside), np.where(reachable, outside, middle)
        scale[out] = inside
    projected = origin + scale[:, None] * (candidates - origin)
    return projected, scale, asked
