import dataclasses
import math

import numpy as np
import pytest

from quadlearn.simulation import gait
from quadlearn.simulation.gait import GaitParams

FILLED = gait.GaitDesign(swing_pause=0.0)  # each swing fills its step's share of the cycle, for any policy


def test_fields_are_in_thesis_order_and_round_trip():
    assert gait.FIELDS == ("shoulder_height", "speed", "lift_height", "fore_step", "aft_step", "leg_width")
    p = GaitParams.initial()
    assert GaitParams.from_array(p.to_array()) == p


def test_a_policy_shows_its_decimal_values_and_keeps_a_real_difference():
    values = GaitParams.initial().to_array()
    for _ in range(4):  # four steps of 0.05 Hz, summed one at a time as a search sums them
        values = values + np.array([0, 0.05, 0, 0, 0, 0])
    on_lattice = GaitParams.from_array(values)
    assert on_lattice.speed == 1.2000000000000002  # stored as summed
    assert repr(on_lattice) == str(on_lattice) == ("GaitParams(shoulder_height=0.63, speed=1.2, lift_height=0.15, "
                                                   "fore_step=0.11, aft_step=0.09, leg_width=0.3)")
    assert "speed=1.20001," in repr(dataclasses.replace(on_lattice, speed=1.20001))


@pytest.mark.parametrize("field, value", [("speed", 99.0), ("leg_width", -1.0), ("lift_height", math.nan),
                                          ("fore_step", math.inf)])
def test_out_of_bounds_or_nan_names_field_value_and_range(field, value):
    values = GaitParams.initial().to_array()
    values[gait.FIELDS.index(field)] = value
    with pytest.raises(ValueError, match=rf"{field} = .*outside the allowed range \["):
        GaitParams(*values.tolist())


@pytest.mark.parametrize("value", ["0.5", None, [0.5], True])
def test_wrong_type_is_rejected(value):
    values = list(GaitParams.initial().to_array())
    values[0] = value
    with pytest.raises(ValueError, match="shoulder_height must be a number"):
        GaitParams(*values)


def test_from_array_rejects_the_wrong_length():
    with pytest.raises(ValueError, match="expected 6 values"):
        GaitParams.from_array([0.5] * 5)


def test_initial_is_inside_bounds_and_epsilons_are_positive():
    low, high = GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array()
    x = GaitParams.initial().to_array()
    assert ((low < x) & (x < high)).all()
    assert (GaitParams.EPSILON.to_array() > 0).all()


def test_exactly_one_leg_swings_at_a_time_in_the_named_order():
    cycles = np.arange(0, 2, 1 / 240)
    swinging = gait.in_swing(cycles, FILLED)
    assert (swinging.sum(axis=-1) == 1).all()
    order = [gait.DESIGN.swing_order.index(leg) for leg in gait.LEGS]
    first_swing = [cycles[swinging[:, leg]].min() for leg in range(4)]
    np.testing.assert_allclose(first_swing, np.array(order) * 0.25)


def test_stance_feet_stay_on_the_ground_and_the_swing_apex_is_the_lift_height():
    p = GaitParams.initial()
    cycles = np.arange(240) / 240
    targets = gait.foot_targets(p.to_array()[None], cycles, FILLED)[0]
    ground = gait.TOE_RADIUS - p.shoulder_height
    swinging = gait.in_swing(cycles, FILLED)
    np.testing.assert_allclose(targets[..., 2][~swinging], ground)
    np.testing.assert_allclose(targets[..., 2].max(axis=0) - ground, p.lift_height, rtol=1e-3)


def test_stance_slides_the_foot_back_by_one_stride_and_rear_legs_mirror_the_front():
    p = GaitParams.initial()
    cycles = np.arange(240) / 240
    x = gait.foot_targets(p.to_array()[None], cycles)[0, :, :, 0]
    stride = p.fore_step + p.aft_step
    np.testing.assert_allclose(np.ptp(x, axis=0), stride, rtol=1e-2)
    front, back = gait.LEGS.index("front_left"), gait.LEGS.index("back_left")
    reach = gait.DESIGN.neutral_at(p.to_array()[None])[0]  # the middle of the leg's reachable stride
    neutral_front = gait.HIP_POSITIONS[front, 0] + reach
    neutral_back = gait.HIP_POSITIONS[back, 0] - reach
    assert x[:, front].max() == pytest.approx(neutral_front + p.fore_step, abs=1e-3)
    assert x[:, back].max() == pytest.approx(neutral_back + p.aft_step, abs=1e-3)
    assert x[:, back].min() == pytest.approx(neutral_back - p.fore_step, abs=1e-3)


def test_a_policy_of_the_wrong_length_names_the_six_fields():
    with pytest.raises(ValueError, match=r"a policy has 6 values \('shoulder_height', 'speed'.*shape \(1, 5\)"):
        gait.as_array([[0.6, 1.0, 0.1, 0.1, 0.1]])


def test_a_gait_design_must_name_every_leg_once_and_sway_a_distance():
    with pytest.raises(ValueError, match="swing_order must name each of"):
        gait.GaitDesign(swing_order=("front_left", "front_left", "back_right", "back_left"))
    with pytest.raises(ValueError, match="sway must be a non-negative distance"):
        gait.GaitDesign(sway=-0.1)


def test_the_trot_swings_two_diagonal_feet_together_and_the_crawl_never_more_than_one():
    cycles = np.arange(0, 2, 1 / 240)
    trot, crawl = gait.in_swing(cycles, dataclasses.replace(gait.TROT, swing_pause=0.0)), gait.in_swing(cycles, FILLED)
    legs = {leg: gait.LEGS.index(leg) for leg in gait.LEGS}
    assert (trot.sum(axis=1) == 2).all() and crawl.sum(axis=1).max() == 1
    assert (trot[:, legs["front_left"]] == trot[:, legs["back_right"]]).all()
    assert (trot[:, legs["front_right"]] == trot[:, legs["back_left"]]).all()
    assert (trot[:, legs["front_left"]] != trot[:, legs["front_right"]]).all()
    x = gait.foot_targets(GaitParams.initial().to_array()[None], cycles, gait.TROT)[0, :, :, 0]
    p = GaitParams.initial()
    np.testing.assert_allclose(np.ptp(x, axis=0), p.fore_step + p.aft_step, rtol=1e-2)  # the same stride


def test_the_design_decides_who_swings_when_and_how_far_the_body_sways():
    cycles = np.arange(240) / 240
    diagonal = gait.GaitDesign(swing_order=("front_left", "back_right", "front_right", "back_left"), sway=0.0,
                               swing_pause=0.0)
    first = gait.in_swing(cycles[:60], diagonal)
    assert first[:, gait.LEGS.index("front_left")].all() and first.sum(axis=1).max() == 1
    still = gait.foot_targets(GaitParams.initial().to_array()[None], cycles, diagonal)[0, :, :, 1]
    swaying = gait.foot_targets(GaitParams.initial().to_array()[None], cycles)[0, :, :, 1]
    start = GaitParams.initial()
    assert np.ptp(still, axis=0).max() == 0
    assert np.ptp(swaying, axis=0).min() == pytest.approx(2 * gait.DESIGN.sway_at(start.to_array())[0], rel=1e-3)


def test_the_sway_shrinks_above_the_cycle_rate_where_its_acceleration_reaches_the_cap():
    design = gait.GaitDesign(sway=0.15, sway_acceleration=5.0)
    corner = np.sqrt(5.0 / 0.15) / (2 * np.pi)  # Hz: full sway below, capped above
    policies = np.repeat(GaitParams.initial().to_array()[None], 2, axis=0)
    policies[:, 1] = 0.5 * corner, 2 * corner
    slow, fast = design.sway_at(policies)
    assert slow == 0.15 and fast == pytest.approx(5.0 / (2 * np.pi * 2 * corner) ** 2) and fast < 0.15
    assert gait.GaitDesign(sway=0.15, sway_acceleration=None).sway_at(policies)[1] == 0.15
    with pytest.raises(ValueError, match="sway_acceleration must be a positive number"):
        gait.GaitDesign(sway_acceleration=0.0)


def test_the_derived_neutral_point_is_the_middle_of_the_reachable_stride():
    from quadlearn.simulation.kinematics import inverse_kinematics
    from quadlearn.simulation.reach import REACH_TOLERANCE

    p = GaitParams.initial().to_array()[None]
    middle = gait.neutral_reach(p)[0]
    front = gait.LEGS.index("front_left")

    def reached(reach):
        x = gait.HIP_POSITIONS[:, 0] + np.sign(gait.HIP_POSITIONS[:, 0]) * reach
        y = gait.HIP_POSITIONS[:, 1] + np.sign(gait.HIP_POSITIONS[:, 1]) * p[0, 5]
        z = np.full(4, gait.TOE_RADIUS - p[0, 0])
        return (inverse_kinematics(np.stack([x, y, z], axis=-1)).error <= REACH_TOLERANCE).all()

    line = np.arange(-0.3, 0.9, 0.001)
    fine = np.array([reached(r) for r in line])
    runs = np.split(line[fine], np.flatnonzero(np.diff(np.flatnonzero(fine)) > 1) + 1)  # contiguous reachable runs
    longest = max(runs, key=len)
    assert middle == pytest.approx((longest[0] + longest[-1]) / 2, abs=0.002) and front == 0
    design = gait.GaitDesign(neutral_reach=None)
    x = gait.foot_targets(p, np.arange(240) / 240, design)[0, :, front, 0]
    assert x.max() == pytest.approx(gait.HIP_POSITIONS[front, 0] + middle + p[0, 3], abs=1e-3)


def test_the_derived_sway_leans_half_way_to_the_feet_and_peaks_midway_through_each_sides_swings():
    p = GaitParams.initial().to_array()[None]
    design = gait.GaitDesign(sway=None, sway_lead=None, sway_acceleration=None)
    assert design.lead == pytest.approx(0.0, abs=1e-12)  # left legs swing over [0, 0.5): the lean peaks at 0.25
    assert design.sway_at(p)[0] == pytest.approx(gait.LEAN_SHARE * (0.2 + p[0, 5]))
    leaning = gait.stability_margins(p, design, design.sway_at(p))[0]
    symmetric = gait.stability_margins(p, gait.GaitDesign(sway=None, sway_lead=0.125, sway_acceleration=None),
                                       design.sway_at(p))[0]
    assert leaning > 0 > symmetric  # the derived lead keeps the centre of mass inside; 0.125 does not
    derived_trot = gait.GaitDesign(swing_order=gait.TROT.swing_order, sway=None, sway_lead=None)
    assert derived_trot.sway_at(p)[0] == 0.0  # a diagonal pair stands under the body: no lean to derive
    with pytest.raises(ValueError, match=r"a derived sway lead .*0.1 m.* needs a single-step crawl"):
        gait.GaitDesign(swing_order=gait.TROT.swing_order, sway=0.1, sway_lead=None)


def test_a_derived_design_asks_nothing_of_no_policies():
    import quadlearn as ql

    design = gait.GaitDesign(sway=None, sway_lead=None, neutral_reach=None)
    assert gait.neutral_reach(np.zeros((0, 6))).shape == (0,) and design.sway_at(np.zeros((0, 6))).shape == (0,)
    for gait_design in (design, gait.GaitDesign(terrain_aware=True)):
        sim = ql.Simulator(gait=gait_design, control_limit=None, duration=0.5)
        assert sim.demands(np.zeros((0, 6))).reachable.shape == (0,)


def test_a_sway_lag_advances_the_commanded_sway_by_lag_times_rate_and_leaves_the_balance_check_alone():
    p = np.repeat(GaitParams.initial().to_array()[None], 2, axis=0)
    p[1, gait.FIELDS.index("speed")] = 1.6
    plain, lagged = gait.GaitDesign(sway_lag=0.0), gait.GaitDesign(sway_lag=0.1)
    assert lagged.commanded_lead(p) == pytest.approx(plain.lead + 0.1 * p[:, 1])
    cycles = np.linspace(0.0, 1.0, 9)[None]
    unswayed = gait.foot_targets(p, cycles, gait.GaitDesign(sway=0.0))[..., 1]
    swayed = gait.foot_targets(p, cycles, lagged)[..., 1] - unswayed
    expected = lagged.sway_at(p)[:, None] * np.sin(2 * np.pi * (cycles + plain.lead + 0.1 * p[:, 1:2]))
    np.testing.assert_allclose(swayed, np.repeat(expected[..., None], 4, axis=-1), atol=1e-12)
    amplitude = plain.sway_at(p)  # the torso, its lag made up, sways where the plain design aims
    np.testing.assert_array_equal(gait.stability_margins(p, lagged, amplitude),
                                  gait.stability_margins(p, plain, amplitude))
    with pytest.raises(ValueError, match=r"sway_lag.*-0.1"):
        gait.GaitDesign(sway_lag=-0.1)


def test_the_remembered_neutral_point_of_a_stance_is_the_one_computed_afresh_whatever_its_batch():
    rng = np.random.default_rng(4)
    policies = gait.GaitParams.initial().to_array() + rng.normal(0, 0.02, (9, 6))
    fresh = gait._neutral_reach(policies)
    gait._NEUTRAL.clear()
    assert np.array_equal(gait.neutral_reach(policies[::2]), fresh[::2])
    assert np.array_equal(gait.neutral_reach(policies[::-1]), fresh[::-1])  # half of them remembered now
