"""The stance legs' load fed forward through the position servos (`GaitDesign.load_feedforward`).

A position servo gives force kp (act - length) only by lagging its target, so under the robot's weight the legs
give way and the torso sags below its plan. Adding F / kp to a leg's command, F the actuator forces that carry the
leg's static share of the weight, cancels that lag in stance:

- shares: the vertical forces on the feet that hold the weight with no moment about the torso's centre (the
  robot's centre of mass, within a few centimetres), the least-norm solution weighted by how loaded each foot is
  planned to be: zero in swing, rising linearly from touch-down and falling before lift-off over LOAD_RAMP of a
  cycle (a foot loaded or unloaded at once would ask a step of force of the servos);
- torques: a vertical force f on a toe whose foot hangs vertically turns the pitch joint by f times the ankle's
  reach from the hip, the knee by f times the shin's reach, the ankle not at all (`kinematics`' leg plane); the
  leg's own segments (their masses from the model, each centred on its segment, the foot and toe below the ankle)
  pull the other way, in stance and in swing alike;
- forces: the lift tendon (0.5 pitch - 0.5 ankle) and the extend tendon (0.25 pitch - 0.5 knee + 0.25 ankle)
  give those torques with the soft equality pitch + knee + ankle = 0 taking the rest; the yaw carries nothing.
"""

from __future__ import annotations

import numpy as np

from quadlearn.simulation.kinematics import leg_reach, shin_reach, thigh_reach

GRAVITY = 9.81  # [m/s^2]
LOAD_RAMP = 0.05  # part of a cycle over which a foot takes its load after touch-down and gives it before lift-off


def foot_loading(phase: np.ndarray, swing_share: np.ndarray | float) -> np.ndarray:
    """Return how loaded each foot is planned to be (..., 4) in [0, 1] at leg phases (..., 4) (0 at lift-off,
    `swing_share` (broadcast against them) at touch-down): 0 in swing, ramping over LOAD_RAMP after touch-down and
    before lift-off."""
    since_touchdown = phase - swing_share
    until_liftoff = 1.0 - phase
    return np.where(phase < swing_share, 0.0,
                    np.clip(np.minimum(since_touchdown, until_liftoff) / LOAD_RAMP, 0.0, 1.0))


def stance_shares(toes: np.ndarray, loading: np.ndarray) -> np.ndarray:
    """Return each foot's vertical force as a share of the weight (..., 4): the forces whose sum is the weight and
    whose moments about the torso's centre vanish, least-norm weighted by `loading` (..., 4), none negative."""
    x, y = toes[..., 0], toes[..., 1]
    rows = np.stack([np.ones_like(x), x, y], axis=-2)  # (..., 3, 4): total, moment about y, moment about x
    weighted = rows * loading[..., None, :]
    gram = weighted @ np.swapaxes(rows, -1, -2)  # (..., 3, 3) = A W A^T
    gram += 1e-9 * np.eye(3)  # fewer than three loaded feet: the nearest balance
    solution = np.linalg.solve(gram, np.broadcast_to(np.array([1.0, 0.0, 0.0]), gram.shape[:-1])[..., None])
    shares = np.maximum((np.swapaxes(weighted, -1, -2) @ solution)[..., 0], 0.0)
    return shares / np.maximum(shares.sum(axis=-1, keepdims=True), 1e-12)


def load_offsets(joints: np.ndarray, toes: np.ndarray, loading: np.ndarray, weight: float, leg_masses: np.ndarray,
                 gains: np.ndarray) -> np.ndarray:
    """Return the command offsets (..., 12) that carry the stance feet's shares of `weight` [N] and each leg's own
    segments, thigh, shin, and foot with toe, of `leg_masses` (3,) [kg], with servos of `gains` (12,) [force per unit
    of actuator length], at joints (..., 4, 3) = yaw, pitch, knee and toes (..., 4, 3)."""
    force = weight * stance_shares(toes, loading)  # (..., 4) [N] on each toe, upwards
    thigh, shin = thigh_reach(joints), shin_reach(joints)
    thigh_mass, shin_mass, foot_mass = np.asarray(leg_masses, dtype=float) * GRAVITY  # [N]
    pitch_torque = force * leg_reach(joints) - (thigh_mass * thigh / 2 + shin_mass * (thigh + shin / 2)
                                                + foot_mass * (thigh + shin))
    knee_torque = force * shin - (shin_mass * shin / 2 + foot_mass * shin)
    # pitch: 0.5 lift + 0.25 extend + c = torque; knee: -0.5 extend + c = torque; ankle: -0.5 lift + 0.25 extend + c = 0
    # (c the equality's force): pitch less ankle gives lift, then the knee gives extend
    lift = pitch_torque
    extend = (0.5 * pitch_torque - knee_torque) / 0.75
    per_leg = np.stack([np.zeros_like(lift), lift, extend], axis=-1)
    return per_leg.reshape(*per_leg.shape[:-2], 12) / gains
