"""The terrain-aware crawl (quadlearn.simulation.footholds): footholds on the map, swings over it, replanning."""

import dataclasses

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation import footholds, gait
from quadlearn.simulation.kinematics import TOE_RADIUS
from quadlearn.simulation.reach import REACH_TOLERANCE

START = ql.GaitParams.initial().to_array()[None]
AWARE = ql.GaitDesign(terrain_aware=True)
STEP = ql.Terrain("step", height=0.12, distance=1.0)
CYCLES = np.arange(0, 12 * 60)[None] / 60  # twelve cycles, 60 samples each: the start walks them in 12 s


def test_on_flat_ground_the_plan_keeps_the_blind_crawls_heights_and_stance():
    aware = footholds.terrain_foot_targets(START, CYCLES, AWARE, [ql.Terrain()])
    blind = gait.foot_targets(START, CYCLES)
    standing = ~gait.in_swing(CYCLES[0], AWARE, START)
    assert np.allclose(aware[..., 2], blind[..., 2], atol=1e-12)
    assert np.allclose(aware[..., 1], blind[..., 1], atol=1e-12)
    assert np.allclose(aware[0, ..., 0][standing], blind[0, ..., 0][standing], atol=1e-12)
    assert not np.allclose(aware[..., 0], blind[..., 0])  # a swing rises first, then moves (lift_first)


def test_on_a_step_a_terrain_aware_swing_lands_on_its_top_and_a_blind_one_does_not():
    plan = footholds.world_plan(START, CYCLES, AWARE, [STEP])
    on_top = ~plan.swinging & (plan.foot_x > STEP.distance + footholds.BRINK_MARGIN)
    assert on_top.any()
    assert np.allclose(plan.toe_z[on_top], STEP.height + TOE_RADIUS, atol=1e-3)
    blind = gait.foot_targets(START, CYCLES)[..., 2] + START[0, 0]  # the blind toe's height above its flat floor
    assert np.allclose(blind[on_top], TOE_RADIUS)


def test_touchdown_heights_follow_the_map_on_bumps():
    bumps = ql.Terrain("bumps", height=0.15, start_patch=1.0)
    plan = footholds.world_plan(START, CYCLES, AWARE, [bumps])
    standing = ~plan.swinging
    y = (gait.HIP_POSITIONS[:, 1] + np.sign(gait.HIP_POSITIONS[:, 1]) * START[0, 5])[None, None]
    ground = bumps.ground_height(plan.foot_x, np.broadcast_to(y, plan.foot_x.shape))
    below = plan.toe_z - TOE_RADIUS - ground
    assert np.ptp(ground[standing]) > 0.03  # the feet do stand on uneven ground
    assert np.abs(below[standing]).max() < 0.005


def test_every_swing_clears_the_ground_under_its_path():
    plan = footholds.world_plan(START, CYCLES, AWARE, [STEP])
    y = (gait.HIP_POSITIONS[:, 1] + np.sign(gait.HIP_POSITIONS[:, 1]) * START[0, 5])[None, None]
    resting = footholds.resting_height(STEP, plan.foot_x, np.broadcast_to(y, plan.foot_x.shape))
    assert (plan.toe_z - resting)[plan.swinging].min() > -0.01
    over_the_face = plan.swinging & (np.abs(plan.foot_x - STEP.distance) < TOE_RADIUS)
    assert over_the_face.any()  # some swing went over the step's face, and above its top there
    assert (plan.toe_z[over_the_face] > STEP.height + TOE_RADIUS).any()


def test_a_swing_over_a_face_clears_it_by_edge_rise_not_by_its_lift_height_on_top():
    steps = footholds.plan_steps(START, AWARE, [STEP], np.arange(-1, 12))
    up = (steps.rest - footholds._previous(steps.rest)) > STEP.height / 2  # the swings that climb the face
    assert up.any()
    assert (steps.arc[up] < START[0, 2] + STEP.height).all()  # not the face's height on top of lift_height
    assert (steps.arc[up] >= footholds.EDGE_RISE).all()
    level = np.isclose(steps.rest, footholds._previous(steps.rest))  # both footholds at one height: the blind arc
    assert np.allclose(steps.arc[level], START[0, 2])


def test_the_torso_pitches_up_and_sits_back_with_its_front_feet_on_a_step_and_is_level_on_the_flat():
    plan = footholds.world_plan(START, CYCLES, AWARE, [STEP])
    on_top = ~plan.swinging & np.isclose(plan.toe_z, STEP.height + TOE_RADIUS)
    before = plan.foot_x < STEP.distance - 0.3  # a foot whose swing, if any, stays on the flat before the face
    front_up = on_top[..., :2].all(axis=-1) & before[..., 2:].all(axis=-1)  # the front pair stands on the top
    flat = before.all(axis=-1)
    assert front_up.any() and flat.any()
    assert (np.degrees(plan.pitch[front_up]) > 3.0).all()
    assert (plan.torso_shift[front_up] < -0.03).all()
    assert np.allclose(plan.pitch[flat], 0.0, atol=1e-12) and np.allclose(plan.torso_shift[flat], 0.0, atol=1e-12)
    assert np.allclose(plan.torso_z[flat], START[0, 0], atol=1e-12)


def test_the_start_stays_within_reach_over_a_12_cm_step_in_the_controller_before_and_leaves_it_in_the_walked_one():
    """The walked controller's start asks beyond the legs' reach on the step (so terrain_aware moves its start until
    it reaches); the uncompensated controller (config.UNCOMPENSATED) reached it."""
    before = dataclasses.replace(override(default_config(), UNCOMPENSATED).simulator.gait, terrain_aware=True)
    with ql.Simulator(ql.SimulatorConfig(gait=before, terrain=STEP)) as sim:
        assert sim.demands(START).reach_excess[0] <= REACH_TOLERANCE
    with ql.Simulator(ql.SimulatorConfig(gait=AWARE, terrain=STEP)) as sim:
        assert sim.demands(START).reach_excess[0] > REACH_TOLERANCE


def test_footholds_move_off_a_steps_face_and_brink_and_stay_elsewhere():
    x = np.array([0.5, STEP.distance - 0.05, STEP.distance + 0.01, STEP.distance + 0.5])
    shift = footholds.edge_shift(STEP, x, np.zeros(4))
    assert shift[0] == 0 and shift[3] == 0
    assert shift[1] != 0 and shift[2] != 0
    assert footholds._clear_of_edges(STEP, x + shift, np.zeros(4)).all()
    assert not footholds._clear_of_edges(STEP, x[1:3], np.zeros(2)).any()


def test_a_measured_correction_moves_the_footholds_that_land_after_it():
    numbers = np.arange(-1, 8)
    before = footholds.plan_steps(START, AWARE, [ql.Terrain()], numbers)
    later = footholds.Corrections(np.array([3.0]), np.array([[0.1]]), np.array([[0.02]]))
    after = footholds.plan_steps(START, AWARE, [ql.Terrain()], numbers, later)
    landing = (numbers[None, :] + AWARE.lift_off()[:, None] + AWARE.swing_share(START)[0]) / START[0, 1]  # (4, M) [s]
    moved = np.isclose(after.x - before.x, 0.1)[0]
    assert np.array_equal(moved, landing >= 3.0)
    assert np.allclose((after.arc - before.arc)[0][landing >= 3.0], 0.02)


def test_the_reach_check_covers_the_ground_the_plan_walks_on():
    with ql.Simulator(ql.SimulatorConfig(duration=6.0, gait=AWARE)) as flat, \
            ql.Simulator(ql.SimulatorConfig(duration=6.0, gait=AWARE, terrain=ql.Terrain(
                "step", height=0.3, distance=1.0))) as high:
        assert flat.demands(START).reachable.all()
        assert not high.demands(START).reachable.any()


def test_replanned_trials_are_bit_identical_for_the_same_seed_and_differ_from_the_open_loop():
    config = ql.SimulatorConfig(duration=1.5, gait=AWARE, terrain=ql.Terrain("step", height=0.06, distance=1.0))
    open_loop = ql.SimulatorConfig(duration=1.5, gait=ql.GaitDesign(terrain_aware=True, replan_every=None),
                                   terrain=config.terrain)
    policies = np.repeat(START, 2, axis=0)
    with ql.Simulator(config) as sim, ql.Simulator(open_loop) as plain:
        a, b = sim.run(policies, [3, 4], record=True), sim.run(policies, [3, 4], record=True)
        c = plain.run(policies, [3, 4], record=True)
    assert np.array_equal(a.recording.joint_angles, b.recording.joint_angles)
    assert np.array_equal(a.distance, b.distance)
    assert not np.array_equal(a.recording.joint_angles, c.recording.joint_angles)


@pytest.mark.parametrize(("changes", "named"), [({"terrain_aware": "yes"}, "terrain_aware"),
                                                ({"replan_every": 0.0}, "replan_every"),
                                                ({"planned_speed_share": -1.0}, "planned_speed_share")])
def test_bad_terrain_aware_settings_are_refused_by_name(changes, named):
    with pytest.raises(ValueError, match=named):
        ql.GaitDesign(**changes)
