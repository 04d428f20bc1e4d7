"""The dm_control quadruped as a MuJoCo model: construction, the upright start state, the fall test.

This is the one module that knows the model's names and state layout; the rest of the package works on
arrays. The model comes from `dm_control.suite.quadruped.make_model` (no walls, ball, terrain or
rangefinders) with a larger floor, and its sensors replaced by the few that scoring and recording read.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import mujoco  # before dm_control: MuJoCo's renderer takes the user's MUJOCO_GL (egl, osmesa, glfw) as it is
import numpy as np
from lxml import etree

_USER_GL = os.environ.get("MUJOCO_GL")
os.environ.setdefault("MUJOCO_GL", "disable")  # dm_control.suite picks an OpenGL backend on import; physics needs none
try:
    from dm_control.suite import common, quadruped
finally:
    if _USER_GL is None:
        del os.environ["MUJOCO_GL"]  # leave the environment as it was, for child processes too

from quadlearn.simulation import terrain
from quadlearn.simulation.kinematics import LEGS, actuator_lengths, ankle_angle
from quadlearn.simulation.terrain import FLAT, Terrain
from quadlearn.validation import number, setting

LEG_LENGTH = 0.704  # hip joint to toe centre at the zero pose [m]; speeds are also reported in leg lengths/s
FLOOR_HALF_SIZE = 50.0  # [m]: planes collide everywhere, this only sets what a renderer draws
# Fall test: a trial has fallen once the torso centre is lower than this [m] (it rests at about 0.45 m
# on straight legs and its ellipsoid is 0.2 m tall, so a torso this low is lying on its legs or the floor) ...
FALL_HEIGHT = 0.22
# ... or once the torso's up axis tilts more than 60 degrees from vertical (z component below cos 60).
FALL_UPRIGHT = 0.5
LEG_JOINTS = ("yaw", "pitch", "knee", "ankle")
STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS  # includes the actuators' filter states (`act`)

# Sensor layout, in order: toe-centre positions (4 x 3), actuator forces (12), joint torques (4 legs x 4).
_SENSORS = (
    [("framepos", {"objtype": "site", "objname": f"toe_{leg}"}) for leg in LEGS]
    + [("actuatorfrc", {"actuator": f"{kind}_{leg}"}) for leg in LEGS for kind in ("yaw", "lift", "extend")]
    + [("jointactuatorfrc", {"joint": f"{joint}_{leg}"}) for leg in LEGS for joint in LEG_JOINTS]
)
TOE_SLICE, ACTUATOR_FORCE_SLICE, JOINT_TORQUE_SLICE = slice(0, 12), slice(12, 24), slice(24, 40)


@dataclass(frozen=True)
class RobotConfig:
    """Changes to the quadruped's physics; the defaults leave the model exactly as dm_control builds it."""

    toe_friction: float | None = setting(None, "sliding friction of the toes on the floor (None: the model's, 1.5)")
    torso_mass_factor: float = setting(1.0, "the torso's mass and inertia are multiplied by this")
    servo_kp: float | None = setting(
        None, "the position servos' gain kp (None: the model's, 1000), before `stiffness_factor`", before=None)
    stiffness_factor: float = setting(1.0, "the position actuators' kp (gain and bias) is multiplied by this")
    filter_time_constant: float | None = setting(
        None, "[s] of the actuators' activation filter (None: the model's, 0.1)")
    damping_factor: float = setting(1.0, "the leg joints' damping (the model's 30, the ankles' included) is multiplied by this",
                                    before=1.0)

    def __post_init__(self) -> None:
        for name in ("toe_friction", "torso_mass_factor", "servo_kp", "stiffness_factor", "filter_time_constant",
                     "damping_factor"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, number(f"robot.{name}", value, 0.0, above=True,
                                                      meaning="a positive number"))


def model_xml(floor_half_size: float = FLOOR_HALF_SIZE, ground: Terrain = FLAT) -> bytes:
    """Return the quadruped's MJCF with a large floor, the terrain on it, and only the sensors this package reads."""
    root = etree.fromstring(quadruped.make_model(floor_size=floor_half_size))
    terrain.add_to(root, ground)
    sensors = root.find("sensor")
    for child in list(sensors):
        sensors.remove(child)
    for kind, attributes in _SENSORS:
        etree.SubElement(sensors, kind, attributes)
    return etree.tostring(root)


def make_model(config: RobotConfig = RobotConfig(), floor_half_size: float = FLOOR_HALF_SIZE,
               ground: Terrain = FLAT) -> mujoco.MjModel:
    """Return the compiled quadruped model with the physics changes of `config`, on the terrain `ground`."""
    model = mujoco.MjModel.from_xml_string(model_xml(floor_half_size, ground), common.ASSETS)
    terrain.fill(model, ground)
    if config.toe_friction is not None:  # MuJoCo takes the larger of two geoms' frictions: set the ground's too
        for name in [f"toe_{leg}" for leg in LEGS] + terrain.ground_geoms(ground):
            model.geom(name).friction[0] = config.toe_friction
    torso = model.body("torso")
    torso.mass[0] *= config.torso_mass_factor
    torso.inertia[:] *= config.torso_mass_factor
    if config.servo_kp is not None:
        model.actuator_gainprm[:, 0] = config.servo_kp
        model.actuator_biasprm[:, 1] = -config.servo_kp
    model.actuator_gainprm[:, 0] *= config.stiffness_factor
    model.actuator_biasprm[:, 1] *= config.stiffness_factor
    if config.filter_time_constant is not None:
        model.actuator_dynprm[:, 0] = config.filter_time_constant
    model.dof_damping[6:] *= config.damping_factor  # every joint but the torso's free one
    return model


def leg_segment_masses(model: mujoco.MjModel) -> np.ndarray:
    """Return one leg's segment masses (3,) [kg]: thigh (the hip body), shin (the knee body), foot with toe (the ankle
    and toe bodies); the four legs are alike (the front left one is read)."""
    mass = lambda body: float(model.body(f"{body}_front_left").mass[0])
    return np.array([mass("hip"), mass("knee"), mass("ankle") + mass("toe")])


def activation_time_constant(model: mujoco.MjModel) -> float:
    """Return the time constant [s] of the actuators' first-order activation filter."""
    return float(model.actuator_dynprm[0, 0])


def leg_joint_addresses(model: mujoco.MjModel) -> np.ndarray:
    """Return qpos addresses (4, 4) of each leg's yaw, pitch, knee and ankle joints, legs in `LEGS` order."""
    return np.array([[model.joint(f"{j}_{leg}").qposadr[0] for j in LEG_JOINTS] for leg in LEGS])


def initial_states(model: mujoco.MjModel, joints: np.ndarray, height: np.ndarray) -> np.ndarray:
    """Return full-physics states (P, nstate): torso level at `height` [m], legs at `joints` (P, 4, 3), at rest.

    The actuators' filter states start at the lengths that hold this pose, so nothing jerks at t = 0.
    """
    data = mujoco.MjData(model)
    addresses = leg_joint_addresses(model)
    full = np.concatenate([joints, ankle_angle(joints)[..., None]], axis=-1)  # (P, 4, 4)
    acts = actuator_lengths(joints)
    states = np.empty((len(joints), mujoco.mj_stateSize(model, STATE_SPEC)))
    for i in range(len(joints)):
        mujoco.mj_resetData(model, data)
        data.qpos[:3] = (0.0, 0.0, height[i])
        data.qpos[addresses] = full[i]
        data.act[:] = acts[i]
        mujoco.mj_getState(model, data, states[i], STATE_SPEC)
    return states


def set_pose(model: mujoco.MjModel, data: mujoco.MjData, position: np.ndarray, quaternion: np.ndarray,
             joint_angles: np.ndarray) -> None:
    """Put the robot in a recorded pose (torso position, w-x-y-z quaternion, leg joints (4, 4)) and run kinematics."""
    data.qpos[:3], data.qpos[3:7] = position, quaternion
    data.qpos[leg_joint_addresses(model)] = joint_angles
    mujoco.mj_kinematics(model, data)


def state_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Return where time, qpos, qvel and act lie in a full-physics state vector."""
    sizes = {"time": 1, "qpos": model.nq, "qvel": model.nv, "act": model.na}
    slices, start = {}, 0
    for name, size in sizes.items():
        slices[name] = slice(start, start + size)
        start += size
    return slices


def torso_position(qpos: np.ndarray) -> np.ndarray:
    """Return the torso's world position (..., 3) from positions qpos (..., nq) (the free joint comes first)."""
    return qpos[..., :3]


def torso_quaternion(qpos: np.ndarray) -> np.ndarray:
    """Return the torso's orientation (..., 4) as w, x, y, z quaternions from positions qpos (..., nq)."""
    return qpos[..., 3:7]


def torso_up_z(quaternions: np.ndarray) -> np.ndarray:
    """Return the world-z component of the torso's up axis for unit quaternions (..., 4) in w, x, y, z order."""
    x, y = quaternions[..., 1], quaternions[..., 2]
    return 1.0 - 2.0 * (x * x + y * y)


def torso_heading(quaternions: np.ndarray) -> np.ndarray:
    """Return the yaw [rad] of the torso's forward (x) axis projected on the ground, quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(quaternions, -1, 0)
    return np.arctan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))


def has_fallen(torso_height: np.ndarray, up_z: np.ndarray) -> np.ndarray:
    """Return where the torso is too low or too tilted to be walking (the fall test)."""
    return (torso_height < FALL_HEIGHT) | (up_z < FALL_UPRIGHT)


def torso_roll(quaternions: np.ndarray) -> np.ndarray:
    """Return the torso's roll [rad] about its forward axis, positive with its left side up, quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(quaternions, -1, 0)
    return np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
