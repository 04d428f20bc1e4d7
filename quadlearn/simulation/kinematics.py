"""Closed-form inverse and forward kinematics of the dm_control quadruped's legs.

Each leg has a yaw joint and a pitch joint at the hip, a knee and an ankle, all pitch-like joints turning
about the leg's own y axis. A soft equality in the model keeps pitch + knee + ankle = 0, so the last
segment (ankle to toe) always hangs vertically below the ankle when the torso is level, and the leg has
three degrees of freedom: yaw turns the leg's plane, pitch and knee place the ankle in that plane like a
planar two-link arm. Everything here is in the torso frame (x forward, y left, z up), in metres and radians,
and vectorised over any leading axes (policies x time samples x legs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Leg order: front_left, front_right, back_right, back_left (the model's actuator order).
LEGS = ("front_left", "front_right", "back_right", "back_left")
# Hip joint centres in the torso frame [m].
HIP_POSITIONS = np.array([[0.2, 0.2, 0.0], [0.2, -0.2, 0.0], [-0.2, -0.2, 0.0], [-0.2, 0.2, 0.0]])
# Yaw of each hip body in the torso frame at zero joint angle [rad]: the legs splay at 45 degrees.
HIP_YAW0 = np.deg2rad([45.0, -45.0, -135.0, 135.0])
# Segments in the leg plane as (forward, up) offsets [m]: hip -> knee, knee -> ankle; ankle -> toe is vertical.
THIGH = np.array([0.3, 0.11])
SHIN = np.array([0.25, -0.25])
FOOT_LENGTH = 0.3
TOE_RADIUS = 0.08  # the toe is a sphere; its centre sits this high above flat ground in stance [m]
# Joint ranges [rad] from the model: yaw, pitch, knee, ankle.
JOINT_RANGES = np.deg2rad([[-50.0, 50.0], [-20.0, 60.0], [-60.0, 50.0], [-45.0, 55.0]])

_L1, _L2 = np.hypot(*THIGH), np.hypot(*SHIN)
_A1, _A2 = np.arctan2(THIGH[1], THIGH[0]), np.arctan2(SHIN[1], SHIN[0])  # segment angles at zero pose
IK_TOLERANCE = 1e-6  # [m]: a solution further than this from its target counts as clipped


@dataclass(frozen=True)
class IKSolution:
    """Joint angles (..., 4, 3) as yaw, pitch, knee (ankle = -pitch - knee), and how far each toe ends from its target."""

    joints: np.ndarray
    error: np.ndarray  # (..., 4) distance between each target and the toe position the joints reach [m]

    @property
    def clipped(self) -> int:
        """Return how many foot targets could not be reached exactly."""
        return int(np.count_nonzero(self.error > IK_TOLERANCE))

    @property
    def max_error(self) -> float:
        """Return the largest distance [m] between a target and the toe position reached."""
        return float(self.error.max(initial=0.0))


def ankle_angle(joints: np.ndarray) -> np.ndarray:
    """Return the ankle angle that the coupling pitch + knee + ankle = 0 implies."""
    return -(joints[..., 1] + joints[..., 2])


def shin_reach(joints: np.ndarray) -> np.ndarray:
    """Return the shin's reach (..., 4) in the leg plane, knee to ankle, for joints (..., 4, 3) = yaw, pitch, knee:
    how far a vertical force on the toe is from the knee's axis."""
    # A rotation by angle q about the leg's y axis turns an in-plane direction at angle a into a - q.
    return _L2 * np.cos(_A2 - joints[..., 1] - joints[..., 2])


def thigh_reach(joints: np.ndarray) -> np.ndarray:
    """Return the thigh's reach (..., 4) in the leg plane, hip to knee, for joints (..., 4, 3) = yaw, pitch, knee."""
    return _L1 * np.cos(_A1 - joints[..., 1])


def leg_reach(joints: np.ndarray) -> np.ndarray:
    """Return the leg's reach (..., 4) in its plane, hip to ankle (= to toe: the foot hangs vertically), for joints
    (..., 4, 3): how far a vertical force on the toe is from the pitch joint's axis."""
    return thigh_reach(joints) + shin_reach(joints)


def forward_kinematics(joints: np.ndarray) -> np.ndarray:
    """Return toe-centre positions (..., 4, 3) in the torso frame for joints (..., 4, 3) = yaw, pitch, knee."""
    yaw, pitch, knee = joints[..., 0], joints[..., 1], joints[..., 2]
    reach = leg_reach(joints)
    up = _L1 * np.sin(_A1 - pitch) + _L2 * np.sin(_A2 - pitch - knee) - FOOT_LENGTH
    heading = HIP_YAW0 + yaw
    return HIP_POSITIONS + np.stack([reach * np.cos(heading), reach * np.sin(heading), up], axis=-1)


def inverse_kinematics(toes: np.ndarray) -> IKSolution:
    """Return the joint angles that put the toe centres at `toes` (..., 4, 3), clipped to what the leg reaches.

    Unreachable targets are moved to the nearest reachable point (radially, then by clipping each joint to its
    range); the solution is never NaN, and its `error`, `clipped` and `max_error` say how far off it is.
    """
    toes = np.asarray(toes, dtype=float)
    offset = toes - HIP_POSITIONS
    yaw = np.arctan2(offset[..., 1], offset[..., 0]) - HIP_YAW0
    yaw = (yaw + np.pi) % (2 * np.pi) - np.pi
    reach = np.hypot(offset[..., 0], offset[..., 1])
    up = offset[..., 2] + FOOT_LENGTH  # the ankle's target, in the leg plane
    dist = np.clip(np.hypot(reach, up), abs(_L1 - _L2) + 1e-9, _L1 + _L2 - 1e-9)
    # Law of cosines: the relative angle between the two segments; the negative branch is the model's knee.
    cos_rel = (dist**2 - _L1**2 - _L2**2) / (2 * _L1 * _L2)
    rel = -np.arccos(np.clip(cos_rel, -1.0, 1.0))
    knee = _A2 - _A1 - rel
    first = np.arctan2(up, reach) - np.arctan2(_L2 * np.sin(rel), _L1 + _L2 * np.cos(rel))
    pitch = _A1 - first
    joints = np.stack([yaw, pitch, knee], axis=-1)
    joints = _clip_to_ranges(joints)
    return IKSolution(joints, np.linalg.norm(forward_kinematics(joints) - toes, axis=-1))


def _clip_to_ranges(joints: np.ndarray) -> np.ndarray:
    """Return joints with yaw, pitch and knee inside their ranges and the implied ankle inside its range."""
    clipped = np.clip(joints, JOINT_RANGES[:3, 0], JOINT_RANGES[:3, 1])
    ankle = ankle_angle(clipped)
    excess = ankle - np.clip(ankle, *JOINT_RANGES[3])
    clipped[..., 2] = np.clip(clipped[..., 2] + excess, *JOINT_RANGES[2])  # move the knee to bring the ankle in
    return clipped


def actuator_lengths(joints: np.ndarray) -> np.ndarray:
    """Return the 12 actuator lengths (..., 12) that hold joints (..., 4, 3), in the model's actuator order.

    Per leg: yaw acts on the yaw joint, lift on the tendon 0.5 pitch - 0.5 ankle, extend on the tendon
    0.25 pitch - 0.5 knee + 0.25 ankle.
    """
    yaw, pitch, knee = joints[..., 0], joints[..., 1], joints[..., 2]
    ankle = ankle_angle(joints)
    lift = 0.5 * pitch - 0.5 * ankle
    extend = 0.25 * pitch - 0.5 * knee + 0.25 * ankle
    per_leg = np.stack([yaw, lift, extend], axis=-1)
    return per_leg.reshape(*per_leg.shape[:-2], 12)


def joints_of_lengths(lengths: np.ndarray) -> np.ndarray:
    """Return the joints (..., 4, 3: yaw, pitch, knee) that actuator lengths (..., 12) hold, the inverse of
    `actuator_lengths` (with the ankle coupled, lift = pitch + 0.5 knee and extend = -0.75 knee)."""
    per_leg = np.asarray(lengths, dtype=float).reshape(*np.shape(lengths)[:-1], 4, 3)
    yaw, lift, extend = per_leg[..., 0], per_leg[..., 1], per_leg[..., 2]
    knee = extend / -0.75
    return np.stack([yaw, lift - 0.5 * knee, knee], axis=-1)


def feedforward_controls(targets: np.ndarray, timestep: float, time_constant: float) -> np.ndarray:
    """Return controls (..., T, n) that make a first-order activation filter follow `targets` exactly.

    MuJoCo integrates the filter act' = (ctrl - act) / tau with Euler steps, so ctrl_k = a_k + tau (a_{k+1} - a_k) / dt
    gives act_{k+1} = a_{k+1}. The last sample holds.
    """
    control = np.diff(targets, axis=-2, append=targets[..., -1:, :])
    control /= timestep
    control *= time_constant
    control += targets  # = targets + time_constant * rate, in place
    return control
