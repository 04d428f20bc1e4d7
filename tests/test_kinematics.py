import mujoco
import numpy as np

from quadlearn.simulation import gait, kinematics, robot


def random_joints(rng, n):
    low, high = kinematics.JOINT_RANGES[:3, 0], kinematics.JOINT_RANGES[:3, 1]
    joints = rng.uniform(low, high, size=(n, 4, 3))
    ankle_ok = np.abs(kinematics.ankle_angle(joints) - kinematics.JOINT_RANGES[3].mean()) < np.ptp(
        kinematics.JOINT_RANGES[3]) / 2
    return joints[ankle_ok.all(axis=1)]


def test_forward_kinematics_matches_mujoco_toe_sites():
    model = robot.make_model()
    data = mujoco.MjData(model)
    addresses = robot.leg_joint_addresses(model)
    for joints in random_joints(np.random.default_rng(0), 40):
        mujoco.mj_resetData(model, data)
        data.qpos[addresses] = np.concatenate([joints, kinematics.ankle_angle(joints)[:, None]], axis=1)
        mujoco.mj_kinematics(model, data)
        toes = np.array([data.site(f"toe_{leg}").xpos for leg in kinematics.LEGS]) - data.qpos[:3]
        np.testing.assert_allclose(kinematics.forward_kinematics(joints), toes, atol=1e-12)


def test_leg_length_is_hip_to_toe_at_zero_pose():
    toes = kinematics.forward_kinematics(np.zeros((4, 3)))
    np.testing.assert_allclose(np.linalg.norm(toes - kinematics.HIP_POSITIONS, axis=1), robot.LEG_LENGTH, atol=5e-4)


def test_ik_inverts_fk_within_a_millimetre_over_the_reachable_workspace():
    joints = random_joints(np.random.default_rng(1), 5000)
    toes = kinematics.forward_kinematics(joints)
    solution = kinematics.inverse_kinematics(toes)
    assert solution.max_error < 1e-3
    assert solution.clipped == 0


def test_ik_over_the_gait_workspace_is_exact_where_it_does_not_clip():
    rng = np.random.default_rng(2)
    params = rng.uniform(gait.GaitParams.LOWER.to_array(), gait.GaitParams.UPPER.to_array(), size=(200, 6))
    targets = gait.foot_targets(params, np.arange(240) / 240)
    solution = kinematics.inverse_kinematics(targets)
    reached = kinematics.forward_kinematics(solution.joints)
    exact = solution.error <= kinematics.IK_TOLERANCE
    assert exact.sum() > 10_000  # of 192,000 targets: enough reached ones to check
    assert np.abs(reached - targets)[exact].max() < 1e-3
    assert np.isfinite(solution.joints).all()


def test_unreachable_targets_are_clipped_reported_and_never_nan():
    toes = kinematics.forward_kinematics(np.zeros((1, 4, 3)))
    toes[0, 0] += [2.0, 0.0, 0.0]  # two metres beyond reach
    toes[0, 1] = kinematics.HIP_POSITIONS[1]  # at the hip itself
    solution = kinematics.inverse_kinematics(toes)
    assert np.isfinite(solution.joints).all()
    assert solution.clipped == 2
    assert 1.0 < solution.max_error < 2.0  # the leg reaches towards the far target
    low, high = kinematics.JOINT_RANGES[:3, 0], kinematics.JOINT_RANGES[:3, 1]
    assert ((solution.joints >= low - 1e-12) & (solution.joints <= high + 1e-12)).all()


def test_actuator_lengths_match_mujoco():
    model = robot.make_model()
    data = mujoco.MjData(model)
    addresses = robot.leg_joint_addresses(model)
    joints = random_joints(np.random.default_rng(3), 5)[0]
    data.qpos[addresses] = np.concatenate([joints, kinematics.ankle_angle(joints)[:, None]], axis=1)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(kinematics.actuator_lengths(joints), data.actuator_length, atol=1e-12)


def test_feedforward_makes_the_euler_filter_follow_the_targets_exactly():
    dt, tau = 0.005, 0.1
    targets = np.sin(np.linspace(0, 6, 400))[:, None] * [1.0, 0.5]
    controls = kinematics.feedforward_controls(targets, dt, tau)
    act = targets[0].copy()
    for k in range(len(targets) - 1):
        act = act + dt * (controls[k] - act) / tau
        np.testing.assert_allclose(act, targets[k + 1], atol=1e-12)
