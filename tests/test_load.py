"""The stance load fed forward: shares that balance the weight, forces that carry them, a torso that no longer sags."""

import numpy as np

import quadlearn as ql
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation.kinematics import inverse_kinematics
from quadlearn.simulation.load import LOAD_RAMP, foot_loading, load_offsets, stance_shares

FEET = np.array([[0.5, 0.4, -0.5], [0.5, -0.4, -0.5], [-0.5, -0.4, -0.5], [-0.5, 0.4, -0.5]])


def test_the_shares_carry_the_weight_with_no_moment_and_none_on_a_foot_in_the_air():
    for loading in ([1.0, 1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 1.0], [1.0, 0.5, 1.0, 1.0]):
        shares = stance_shares(FEET, np.array(loading))
        assert np.isclose(shares.sum(), 1.0) and np.allclose(shares @ FEET[:, :2], 0.0, atol=1e-9)
    three = stance_shares(FEET, np.array([1.0, 1.0, 1.0, 0.0]))
    assert three[3] == 0.0
    assert np.allclose(three[[0, 2]], 0.5) and np.isclose(three[1], 0.0, atol=1e-6)  # the diagonal carries it


def test_a_foot_takes_its_load_after_touch_down_and_gives_it_before_lift_off():
    phase = np.array([0.1, 0.25, 0.25 + LOAD_RAMP / 2, 0.6, 1 - LOAD_RAMP / 2])  # a quarter-cycle swing
    assert np.allclose(foot_loading(phase, 0.25), [0.0, 0.0, 0.5, 1.0, 0.5])


def test_the_offsets_push_the_loaded_legs_down_and_leave_a_leg_in_the_air_alone():
    joints = inverse_kinematics(FEET).joints
    offsets = load_offsets(joints, FEET, np.array([1.0, 1.0, 1.0, 0.0]), 1000.0, np.zeros(3),
                           np.full(12, 1000.0)).reshape(4, 3)
    assert np.all(offsets[:, 0] == 0.0) and np.all(offsets[3] == 0.0)
    assert np.all(offsets[[0, 2], 1] > 0) and np.all(np.abs(offsets[1]) < 1e-9)
    assert np.all(np.abs(offsets) < 1.0)


def test_with_the_load_fed_forward_the_start_no_longer_sags_on_its_servos():
    """At the start the torso stands 5.6 cm under its planned height on the servos alone; fed forward, within 1 cm
    (benchmarks/walking_the_plan.py): the load alone, in the uncompensated controller (config.UNCOMPENSATED), its trials
    whole."""
    start = np.array(default_config().search.start)
    heights = {}
    for fed in (False, True):
        config = override(default_config(), UNCOMPENSATED | {"simulator.gait.load_feedforward": fed,
                                                      "simulator.duration": 3.0})
        with ql.Simulator(config.simulator) as sim:
            heights[fed] = sim.run([start], seeds=[0], record=True).recording.torso_position[0, :, 2].mean()
    assert start[0] - heights[False] > 0.04
    assert abs(heights[True] - start[0]) < 0.01


def test_a_legs_segment_masses_are_read_from_the_model():
    from quadlearn.simulation import robot

    with ql.Simulator(duration=1.0) as sim:
        masses = robot.leg_segment_masses(sim.model)
        torso = float(sim.model.body("torso").mass[0])
        assert np.all(masses > 0) and np.isclose(torso + 4 * masses.sum(), sim.model.body_subtreemass[1])
