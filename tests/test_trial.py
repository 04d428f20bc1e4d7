import dataclasses

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation import gait, kinematics, robot, trial
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.reach import REACH_TOLERANCE

# A low crouch at twice the start's cycle rate on the narrowest stance, its feet stepping back behind the hips:
# reachable, and it tips over within a few seconds.
UNSTABLE = GaitParams(shoulder_height=0.55, speed=2.0, lift_height=0.1, fore_step=0.1, aft_step=-0.1, leg_width=0.0)


def test_same_seed_gives_bit_identical_outcomes(short_sim):
    policies = [GaitParams.initial(), dataclasses.replace(GaitParams.initial(), speed=1.5)]
    a = short_sim.run(policies, seeds=[3, 4], record=True)
    b = short_sim.run(policies, seeds=[3, 4], record=True)
    for field in ("distance", "fell", "airborne_fraction", "heading_drift"):
        assert np.array_equal(getattr(a, field), getattr(b, field))
    assert np.array_equal(a.recording.joint_angles, b.recording.joint_angles)


def test_different_noise_seeds_give_different_outcomes(short_sim):
    out = short_sim.run([GaitParams.initial()] * 3, seeds=[0, 1, 2])
    assert len(set(out.distance.tolist())) == 3


def test_no_noise_makes_the_seed_irrelevant():
    with ql.Simulator(duration=1.0, noise=0.0) as quiet:
        out = quiet.run([GaitParams.initial()] * 2, seeds=[0, 1])
    assert out.distance[0] == out.distance[1]


def _steps_every_cycle(out: trial.Outcome, p: GaitParams) -> np.ndarray:
    """Return, per leg, whether its toe rose 1 cm off the floor in every whole cycle after the first, every trial."""
    rec = out.recording
    cycles = gait.gait_cycles(p.to_array()[None], rec.time)[0]
    lifted = rec.toe_position[..., 2] > kinematics.TOE_RADIUS + 0.01  # (P, T, 4)
    return np.all([lifted[:, (cycles >= k) & (cycles < k + 1)].any(axis=1).all(axis=0)
                   for k in range(1, int(cycles[-1]))], axis=0)


def test_initial_gait_walks_ten_seconds_without_falling_and_steps_with_its_front_feet(sim):
    p = GaitParams.initial()
    out = sim.run([p] * 10, seeds=list(range(10)), record=True)
    assert not out.fell.any()
    assert (out.ik_clipped == 0).all()
    speed = out.leg_lengths_per_s
    assert (0.15 < speed).all() and (speed < 0.45).all()
    front = [gait.LEGS.index("front_left"), gait.LEGS.index("front_right")]
    assert _steps_every_cycle(out, p)[front].all()
    # the derived lead centres the body at each hind lift-off and a hind foot drags (notebook 04); leaning an eighth
    # of a cycle ahead, as the thesis's crawl leans, every foot steps
    leaning = ql.Simulator(dataclasses.replace(sim.config, gait=ql.GaitDesign(sway_lead=0.125)))
    assert _steps_every_cycle(leaning.run([p] * 10, seeds=list(range(10)), record=True), p).all()


def test_an_unstable_gait_is_detected_as_a_fall(sim):
    sim = ql.Simulator(dataclasses.replace(sim.config, crawl_limit=None))  # run whole: the crawl limit ends it first
    seeds = list(range(6))
    unstable = sim.run([UNSTABLE] * 6, seeds=seeds)
    stable = sim.run([GaitParams.initial()] * 6, seeds=seeds)
    assert unstable.fell.sum() >= 2
    fall_times = unstable.fall_time[unstable.fell]
    assert ((0 < fall_times) & (fall_times < sim.duration)).all()
    assert np.isnan(unstable.fall_time[~unstable.fell]).all()
    assert not stable.fell.any()
    assert np.isfinite(unstable.speed_mm_s).all()


def test_scores_are_consistent_in_every_unit(short_sim):
    out = short_sim.run([GaitParams.initial()], seeds=[0])
    assert out.speed_mm_s[0] == pytest.approx(1000 * out.distance[0] / short_sim.duration)
    assert out.leg_lengths_per_s[0] == pytest.approx(out.distance[0] / short_sim.duration / robot.LEG_LENGTH)


def test_recording_has_every_series_with_matching_shapes(short_sim):
    rec = short_sim.run([GaitParams.initial()] * 2, seeds=[0, 1], record=True).recording
    steps = len(rec.time)
    assert steps == short_sim.nstep - short_sim.settle_steps + 1
    assert rec.torso_position.shape == (2, steps, 3)
    assert rec.torso_quaternion.shape == (2, steps, 4)
    assert rec.joint_angles.shape == (2, steps, 4, 4)
    assert rec.actuator_force.shape == (2, steps, 12)
    assert rec.joint_torque.shape == (2, steps, 4, 4)
    assert rec.toe_position.shape == (2, steps, 4, 3)
    assert np.abs(rec.joint_torque).max() > 1.0


def test_interpolated_plan_follows_the_exact_gait_closely(short_uncompensated_sim):
    # the plan's IK alone: no command lead, no load fed forward
    params = np.array([GaitParams.initial().to_array(), UNSTABLE.to_array()])
    controls = short_uncompensated_sim.plan(params).controls
    exact = kinematics.actuator_lengths(kinematics.inverse_kinematics(
        gait.foot_targets(params, gait.gait_cycles(params, short_uncompensated_sim.times), short_uncompensated_sim.config.gait)).joints)
    exact = kinematics.feedforward_controls(exact, short_uncompensated_sim.timestep, 0.1)
    assert np.abs(controls - exact).max() < 0.05 * np.abs(exact).max()


def test_a_diverging_simulation_is_a_fall_with_a_warning(monkeypatch):
    model = robot.make_model()
    model.opt.timestep = 0.2  # far too coarse for these contacts
    monkeypatch.setattr(robot, "make_model", lambda config, ground: model)
    with (ql.Simulator(duration=2.0, noise=0.0, settle=0.0) as coarse,
          pytest.warns(RuntimeWarning, match="diverged")):
        out = coarse.run([GaitParams.initial()], seeds=[0])
    assert out.fell[0] and out.diverged[0]
    assert np.isfinite(out.speed_mm_s).all()


@pytest.mark.parametrize("kwargs, message", [({"duration": 0.0}, "duration must be a positive"),
                                             ({"duration": -1.0}, "duration must be a positive"),
                                             ({"noise": -0.01}, "noise must be a non-negative"),
                                             ({"settle": -1.0}, "settle must be a non-negative")])
def test_simulator_rejects_bad_settings(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ql.Simulator(**kwargs)


@pytest.mark.parametrize("seeds, message", [([0], "one integer per policy: 2 policies"),
                                            ([0, 1, 2], "one integer per policy"),
                                            ([0.5, 1.5], "non-negative integers"),
                                            ([0, -1], "non-negative integers")])
def test_run_rejects_seeds_that_do_not_match_the_policies(short_sim, seeds, message):
    with pytest.raises(ValueError, match=message):
        short_sim.run([GaitParams.initial()] * 2, seeds=seeds)


def test_run_rejects_policies_out_of_bounds(short_sim):
    bad = GaitParams.initial().to_array()
    bad[1] = 50.0
    with pytest.raises(ValueError, match="speed = 50.0 is outside"):
        short_sim.run([bad], seeds=[0])


def test_large_batches_are_split_but_give_the_same_result(short_sim, monkeypatch):
    policies, seeds = [GaitParams.initial()] * 3, [5, 6, 7]
    whole = short_sim.run(policies, seeds)
    monkeypatch.setattr(trial, "MAX_BATCH", 2)
    split = short_sim.run(policies, seeds)
    assert np.array_equal(whole.distance, split.distance)


def test_noise_added_in_place_equals_the_step_by_step_noise(short_sim):
    controls = np.zeros((3, short_sim.nstep, 12))
    short_sim.add_noise(controls, np.array([0, 5, 9]))
    np.testing.assert_array_equal(controls, short_sim.noise_for(np.array([0, 5, 9])))
    coarse = ql.Simulator(duration=0.51, noise=0.03, settle=0.0)  # 102 steps: the last noise period is cut short
    assert coarse.nstep % trial.NOISE_PERIOD_STEPS != 0
    controls = np.zeros((2, coarse.nstep, 12))
    coarse.add_noise(controls, np.array([1, 2]))
    np.testing.assert_array_equal(controls, coarse.noise_for(np.array([1, 2])))


def test_outcomes_say_how_far_a_policy_asks_beyond_reach_and_beyond_the_control_range(short_uncompensated_sim):
    # no load fed forward: the start asks nothing beyond the control range
    x = GaitParams.initial().to_array()
    far, fast = x.copy(), x.copy()
    far[[3, 4]] = 0.3  # both steps long: the legs cannot follow (issue 10)
    fast[1] = 3.0  # the filter feed-forward then asks for more than the actuators' range
    out = short_uncompensated_sim.run([x, far, fast], seeds=[0, 0, 0])
    targets = gait.foot_targets(far[None], np.arange(trial.CYCLE_SAMPLES) / trial.CYCLE_SAMPLES, short_uncompensated_sim.config.gait)
    assert out.reach_excess[0] < 1e-9 and out.control_excess[0] == 0.0
    assert out.reach_excess[1] == pytest.approx(kinematics.inverse_kinematics(targets).max_error) and out.reach_excess[1] > 0.01
    assert out.control_excess[2] > 0.1 and out.reach_excess[2] < REACH_TOLERANCE  # within reach, out of range


def test_alternating_swing_orders_are_the_eight_where_front_and_back_take_turns():
    from quadlearn.analysis.gait_design import alternating_orders

    orders = alternating_orders()
    assert len(orders) == len(set(orders)) == 8 and gait.DESIGN.swing_order in orders
    assert all(o[0].startswith("front") != o[1].startswith("front") for o in orders)


def test_the_reachable_interval_ends_where_reach_or_the_control_range_ends_it():
    from quadlearn.analysis.space import limits_table

    row = {"policy": "p", "parameter": "fore_step", "own": 0.1, "values": [0.0, 0.05, 0.1, 0.15, 0.2],
           "reach_excess": [0.0, 0.0, 0.0, 0.0, 0.01], "control_excess": [0.3, 0.0, 0.0, 0.0, 0.0]}
    data = {"rows": [row, {**row, "own": 0.2}], "reach_tolerance": 0.002, "control_tolerance": 0.0}
    table = limits_table(data)
    assert table.loc[0, ["lowest", "ended below by", "highest", "ended above by"]].tolist() == [
        0.05, "control range", 0.15, "reach"]
    assert not table.loc[1, "own value reachable and in range"] and np.isnan(table.loc[1, "lowest"])
    row["control_excess"] = [0.0] * 5
    assert limits_table({**data, "rows": [row]}).loc[0, "ended below by"] == "box"


def test_clipped_controls_are_counted_as_saturated_and_the_toes_tracking_error_is_measured(short_uncompensated_sim):
    # no load fed forward: the slow start's controls stay within their range
    import dataclasses

    slow, fast = ql.GaitParams.initial().to_array(), ql.GaitParams.initial().to_array()
    fast[1] = 2.5  # a fast cycle asks the feed-forward for more than the actuators' range
    sim = ql.Simulator(dataclasses.replace(short_uncompensated_sim.config, control_limit=None, noise=0.0))
    out = sim.run(np.array([slow, fast]), seeds=[0, 0])
    assert out.control_excess[0] == 0 and out.saturated[0] == 0
    assert out.control_excess[1] > 0 and 0 < out.saturated[1] < 1
    assert 0 < out.tracking_rms_mm[0] <= out.tracking_max_mm[0] and out.tracking_rms_mm[1] > out.tracking_rms_mm[0]
    assert sim.demands(fast[None]).reachable[0]  # the range is physics here, not a limit
    earlier = ql.Simulator(dataclasses.replace(short_uncompensated_sim.config, control_limit=0.0))
    assert not earlier.demands(fast[None]).reachable[0]  # the earlier rule refuses it


def test_the_least_foot_rise_is_the_lowest_legs_highest_lift_above_the_ground(short_sim):
    low = dataclasses.replace(GaitParams.initial(), lift_height=0.03)
    out = short_sim.run([GaitParams.initial(), low], seeds=[0, 0], record=True)
    rise = out.recording.toe_position[..., 2] - kinematics.TOE_RADIUS  # flat ground: the floor is at 0
    np.testing.assert_allclose(out.least_foot_rise, rise.max(axis=1).min(axis=1))
    assert out.least_foot_rise[1] < out.least_foot_rise[0] <= GaitParams.initial().lift_height + 0.01


def _forward(recording, steps: np.ndarray) -> np.ndarray:
    """Return how far each recorded trial's torso got along x by step `steps` (P,) [m]."""
    return recording.torso_position[np.arange(len(steps)), steps, 0] - recording.torso_position[:, 0, 0]


def test_with_a_crawl_limit_a_trial_ends_where_it_has_had_two_feet_up_that_long_and_keeps_its_distance(short_sim):
    # The walked controller without its swing pause: every foot steps, but each lands as the next lifts.
    overlapping = ql.GaitDesign(swing_pause=0.0)
    free = ql.Simulator(dataclasses.replace(short_sim.config, gait=overlapping, crawl_limit=None))
    limited = ql.Simulator(dataclasses.replace(free.config, crawl_limit=0.05))
    seeds = [0, 1, 2]
    start = GaitParams.initial()
    full, cut = free.run([start] * 3, seeds, record=True), limited.run([start] * 3, seeds)
    assert (full.airborne_fraction > 0.05).all() and (full.missed_steps == 0).all()
    assert np.isnan(full.crawl_end_time).all()
    rec = full.recording
    up = ((rec.toe_position[..., 2] - kinematics.TOE_RADIUS) > trial.AIR_GAP).sum(axis=-1) >= 2
    ends = np.argmax(np.cumsum(up, axis=1) >= 0.05 * up.shape[1], axis=1)  # where 5% of the trial's time is used up
    np.testing.assert_allclose(cut.crawl_end_time, ends * short_sim.timestep)
    np.testing.assert_allclose(cut.distance, _forward(rec, ends), atol=0.01)  # along the initial heading
    assert (cut.speed_mm_s < full.speed_mm_s).all() and not cut.fell.any()
    with pytest.raises(ValueError, match="crawl_limit.*1.5"):
        ql.SimulatorConfig(crawl_limit=1.5)
    with pytest.raises(ValueError, match=r"crawl_limit 0.05 keeps a single-step crawl.*front_left\+back_right"):
        ql.SimulatorConfig(crawl_limit=0.05, gait=gait.TROT)


def test_a_crawl_limited_config_walks_a_trot_whole_and_keeps_its_limit_for_a_crawl():
    config = ql.SimulatorConfig(crawl_limit=0.05)
    with pytest.raises(ValueError, match="swings legs together"):
        dataclasses.replace(config, gait=gait.TROT)
    assert config.walking(gait.TROT).crawl_limit is None
    assert config.walking(gait.TROT).gait == gait.TROT
    assert config.walking(ql.GaitDesign(sway_lead=0.1)).crawl_limit == 0.05


def test_with_a_crawl_limit_a_trial_ends_at_the_end_of_the_first_swing_of_a_dragged_foot(short_sim):
    from quadlearn.simulation.gait import gait_cycles, in_swing

    before = override(default_config(), UNCOMPENSATED).simulator  # the uncompensated controller drags its hind feet
    free = ql.Simulator(dataclasses.replace(before, duration=short_sim.config.duration, noise=0.0))
    limited = ql.Simulator(dataclasses.replace(free.config, crawl_limit=0.05))
    params = GaitParams.initial().to_array()[None]
    full, cut = free.run(params, [0], record=True), limited.run(params, [0])
    rec = full.recording
    rise = rec.toe_position[0, :, :, 2] - kinematics.TOE_RADIUS
    cycles = gait_cycles(params, free.times[free.first_scored_step:])[0]  # the recording's steps
    swinging = in_swing(cycles, free.config.gait, params)  # (T, 4)
    ends = []  # per whole swing of each leg after the first cycle: (step after it, highest rise in it)
    for leg in range(4):
        edges = np.flatnonzero(np.diff(swinging[:, leg].astype(int))) + 1
        lifts, lands = edges[swinging[edges, leg]], edges[~swinging[edges, leg]]
        lifts = lifts[cycles[lifts] >= 1]
        ends += [(land, rise[lift:land, leg].max()) for lift, land in zip(lifts, lands[lands > lifts[0]])]
    dragged = min(end for end, highest in ends if highest < trial.STEP_SHARE * params[0, 2])
    assert full.missed_steps[0] > 0 and np.isnan(full.crawl_end_time[0])
    assert cut.crawl_end_time[0] == pytest.approx(dragged * free.timestep)
    assert cut.distance[0] == pytest.approx(_forward(rec, np.array([dragged]))[0], abs=1e-3)  # along its heading
    assert cut.speed_mm_s[0] < full.speed_mm_s[0]


def test_a_foot_that_drags_misses_its_steps_and_one_that_lifts_half_its_lift_steps():
    from quadlearn.simulation.gait import gait_cycles, in_swing
    from quadlearn.simulation.trial import STEP_SHARE, _missed_share

    with ql.Simulator(duration=4.0, noise=0.0) as sim:
        params = np.array([ql.GaitParams.initial().to_array()])
        swinging = in_swing(gait_cycles(params, sim.times[sim.first_scored_step:]), sim.config.gait, params)
        lift = params[0, 2]
        steps = np.array([swinging.shape[1] - 1])
        every_foot = np.where(swinging, lift, 0.0)

        def missed(rise, first):
            highest, ends = sim._swings(params, rise, first)
            return _missed_share(highest, ends, highest < STEP_SHARE * lift, first)[0]

        dragged = every_foot * np.array([1.0, 1.0, 1.0, 0.9 * STEP_SHARE])  # the back-left foot under half its lift
        just = every_foot * np.array([1.0, 1.0, 1.0, STEP_SHARE])
        assert missed(every_foot, steps) == 0.0
        assert missed(just, steps) == 0.0
        assert missed(dragged, steps) == pytest.approx(0.25, abs=0.05)
        assert 0.15 < missed(dragged, steps // 2) < 0.35  # a trial that ended half way


def test_a_swing_pause_shortens_each_swing_by_the_pause_at_the_policys_cycle_rate_at_most_by_half_a_step():
    from quadlearn.simulation.gait import gait_cycles, in_swing

    design = ql.GaitDesign(swing_pause=0.09)
    slow, fast = GaitParams.initial().to_array(), GaitParams.initial().to_array()
    fast[1] = 3.0
    np.testing.assert_allclose(design.swing_share(np.stack([slow, fast])), [0.25 - 0.09, 0.125])
    cycles = np.linspace(0, 2, 961)
    swinging = in_swing(cycles, design, slow[None])
    assert swinging.any(axis=-1).mean() == pytest.approx(4 * 0.16, abs=0.01)  # all four stand in the pauses
    assert swinging.sum(axis=-1).max() == 1
    with pytest.raises(ValueError, match="swing pause.*params"):
        in_swing(cycles, design)
    targets = gait.foot_targets(slow[None], gait_cycles(slow[None], cycles / slow[1]), design)[0]
    up = targets[..., 2] > targets[..., 2].min() + 1e-9
    np.testing.assert_array_equal(up, swinging & (cycles[:, None] % 0.25 > 0))  # the arc lies within the swing


def test_a_command_lead_runs_the_legs_commands_that_far_ahead_of_the_plans_clock():
    params = GaitParams.initial().to_array()[None]
    lead = 0.07
    with ql.Simulator(duration=2.0, noise=0.0, gait=ql.GaitDesign(command_lead=0.0)) as on_time, \
            ql.Simulator(duration=2.0, noise=0.0, gait=ql.GaitDesign(command_lead=lead)) as early:
        shift = round(lead / on_time.timestep)
        walk = slice(on_time.settle_steps + shift, on_time.nstep - shift)
        ahead = slice(on_time.settle_steps + 2 * shift, on_time.nstep)
        same = np.isclose(early.plan(params).controls[:, walk], on_time.plan(params).controls[:, ahead], atol=1e-9)
        assert same.all(axis=-1).mean() > 0.99  # but where a step falls on a sample and the feed-forward's rate jumps


def test_the_walked_controller_lifts_every_foot_of_the_start_most_of_its_lift_where_the_one_before_dragged_the_hind_ones():
    start = np.array(default_config().search.start)
    rise, missed = {}, {}
    for name, changes in {"before": UNCOMPENSATED, "walked": {}}.items():  # the whole trials, not kept to the crawl
        config = override(default_config(), changes | {"simulator.duration": 4.0, "simulator.crawl_limit": None})
        with ql.Simulator(config.simulator) as sim:
            out = sim.run([start] * 2, seeds=[0, 1])
        rise[name], missed[name] = out.least_foot_rise / start[2], out.missed_steps
    assert (rise["before"] < 0.2).all() and (missed["before"] > 0.4).all()
    assert (rise["walked"] > 0.7).all() and (missed["walked"] < 0.05).all()




def test_the_achieved_toe_paths_follow_the_plan_closer_in_the_walked_controller_than_in_the_one_before():
    start = np.array(default_config().search.start)
    miss = {}
    for name, changes in {"before": UNCOMPENSATED, "walked": {}}.items():
        config = override(default_config(), changes | {"simulator.duration": 4.0})
        with ql.Simulator(config.simulator) as sim:
            went = sim.achieved_toe_paths([start], [0], phases=24)
        assert went.shape == (1, 24, 4, 3) and np.isfinite(went).all()
        planned = gait.foot_targets(start[None], ((np.arange(24) + 0.5) / 24)[None], config.simulator.gait)
        miss[name] = np.linalg.norm(went - planned, axis=-1).mean()
    assert miss["walked"] < 0.8 * miss["before"] and miss["walked"] < 0.06  # [m]


def test_a_blind_gaits_remembered_demands_are_those_computed_afresh_whatever_their_batch(short_sim):
    rng = np.random.default_rng(5)
    policies = GaitParams.initial().to_array() + rng.normal(0, 0.03, (7, 6))
    with ql.Simulator(short_sim.config) as fresh:
        whole = fresh._path(policies, None)[2]
        for batch in (policies[3:], policies[::-1], policies[:1]):
            again = fresh.demands(batch)
            expected = fresh._path(batch, None)[2]
            assert np.array_equal(again.reach_excess, expected.reach_excess)
            assert np.array_equal(again.control_excess, expected.control_excess)
        assert np.array_equal(fresh.demands(policies).control_excess, whole.control_excess)
        assert len(fresh._demanded) == 7 and len(fresh.demands(policies[:0]).reach_excess) == 0


def _crawl_end(config: ql.SimulatorConfig, airborne: np.ndarray, dragged: np.ndarray) -> np.ndarray:
    """Return `Simulator._crawl_end` of 1 Hz trials of 10 s with two feet `airborne` (P, 2000) and `dragged` swings
    (P, 4, 10), swing k of each leg ending at step 200 (k + 1)."""
    params = np.tile(GaitParams.initial().to_array(), (len(airborne), 1))
    params[:, 1] = 1.0
    ends = np.broadcast_to(200 * (np.arange(10) + 1), dragged.shape)
    with ql.Simulator(config) as sim:
        return sim._crawl_end(params, airborne, dragged, ends)


def test_the_crawl_rule_over_a_window_refuses_a_trot_and_a_dragging_gait_but_not_one_marginal_swing():
    steps = np.arange(2000)
    airborne = np.zeros((5, 2000), dtype=bool)
    airborne[1] = steps % 200 < 100  # a trot: two feet up half of every cycle
    airborne[2, 1000:1020] = True  # one landing late by a tenth of a cycle
    airborne[3] = steps % 200 < 4  # brief overlaps, 2% of the time
    airborne[4, 1000:1030] = True  # late by more than the window's limit
    dragged = np.zeros((5, 4, 10), dtype=bool)
    dragged[0, :, 1:] = True  # a dragging gait: every foot drags from its second swing
    dragged[2, 1, 4] = dragged[3, 2, 6] = dragged[3, 3, 7] = True  # single dragged swings, of different feet
    windowed = ql.SimulatorConfig(crawl_limit=0.125, crawl_window=1.0, drag_limit=2)
    np.testing.assert_array_equal(_crawl_end(windowed, airborne, dragged), [600, 399, 2000, 2000, 1024])
    # the whole trial's share and a single dragged swing (the rule before issue 44) end the marginal ones too
    cumulative = ql.SimulatorConfig(crawl_limit=0.01)
    np.testing.assert_array_equal(_crawl_end(cumulative, airborne, dragged), [400, 19, 1000, 803, 1019])
    with pytest.raises(ValueError, match=r"drag_limit 0: expected a whole number of swings, 1 or more"):
        ql.SimulatorConfig(drag_limit=0)
    with pytest.raises(ValueError, match="crawl_window"):
        ql.SimulatorConfig(crawl_window=-1.0)


def test_a_simulated_trot_and_a_dragging_crawl_break_the_windowed_crawl_rule_while_the_start_keeps_it(short_sim):
    windowed = dataclasses.replace(short_sim.config, crawl_limit=None, crawl_window=1.0, drag_limit=2)
    start = GaitParams.initial().to_array()
    dragging = start.copy()
    dragging[1] = 2.5  # [Hz]: swings too short for the servos to lift the feet (they rise about 13 mm of 150)
    with ql.Simulator(windowed) as crawl, ql.Simulator(windowed.walking(gait.TROT)) as trot:
        crawled = crawl.run(np.stack([start, dragging]), [3, 3]).crawled
        trotted = trot.run(start[None], [3]).crawled
    np.testing.assert_array_equal([*crawled, *trotted], [True, False, False])



def test_the_remembered_demands_and_neutral_points_hold_when_searches_in_other_threads_fill_and_clear_them(
        short_sim, monkeypatch):
    from concurrent.futures import ThreadPoolExecutor

    monkeypatch.setattr(trial, "DEMANDS_CACHE", 5)  # cleared again and again while the others read
    monkeypatch.setattr(gait, "NEUTRAL_CACHE", 5)
    rng = np.random.default_rng(6)
    batches = [GaitParams.initial().to_array() + rng.normal(0, 0.03, (4, 6)) for _ in range(24)]
    with ql.Simulator(short_sim.config) as shared:
        expected = [shared._path(batch, None)[2].reach_excess for batch in batches]
        with ThreadPoolExecutor(8) as pool:
            got = list(pool.map(lambda batch: shared.demands(batch).reach_excess, batches * 3))
    for k, reach in enumerate(got):
        assert np.array_equal(reach, expected[k % len(batches)])


def test_a_plan_is_the_same_whether_its_paths_were_remembered_from_other_batches_or_solved_with_it(monkeypatch):
    monkeypatch.setattr(trial, "RECENT_PATHS", 6)  # cleared on the way, so the plan solves some and reads others
    policies = GaitParams.initial().to_array() + np.random.default_rng(2).normal(0, 0.03, (9, 6))
    config = ql.SimulatorConfig(duration=1.0, gait=ql.GaitDesign())  # the load fed forward, too
    with ql.Simulator(config) as solved, ql.Simulator(config) as remembered:
        remembered.demands(policies[:4])
        remembered.demands(policies[2:7])
        assert 0 < len(remembered._paths) <= 6
        a, b = solved.plan(policies), remembered.plan(policies)
    for field in ("controls", "starts", "ik_clipped"):
        assert np.array_equal(getattr(a, field), getattr(b, field))
    assert np.array_equal(a.demands.reach_excess, b.demands.reach_excess)
    assert np.array_equal(a.demands.control_excess, b.demands.control_excess)


def test_a_policys_plan_and_trial_give_the_same_bits_alone_and_in_any_mixed_batch(short_sim):
    """Issue 44: nothing of a policy's plan (IK, load model, controls) or trial depends on the other policies in
    its batch, nor on its place in it: a batch that mixes cycle rates (so cycle lengths), lifts, steps and stances."""
    rng = np.random.default_rng(44)
    start = GaitParams.initial()
    policies = np.array([start.to_array(), *(start.to_array() + rng.normal(0.0, 0.02, (3, 6))),
                         dataclasses.replace(start, speed=1.6, lift_height=0.1, fore_step=0.26, aft_step=0.27,
                                             leg_width=0.32).to_array(),
                         dataclasses.replace(start, speed=0.6, lift_height=0.12).to_array()])
    seeds = rng.integers(0, 2**31, 6)
    with ql.Simulator(short_sim.config) as fresh:
        batch_plan, batch = fresh.plan(policies), fresh.run(policies, seeds)
        for order in (np.arange(6), np.arange(6)[::-1], rng.permutation(6)):
            mixed = fresh.run(policies[order], seeds[order])
            for name in trial._PER_TRIAL:
                np.testing.assert_array_equal(getattr(mixed, name), getattr(batch, name)[order], err_msg=name)
        for k in range(6):
            with ql.Simulator(short_sim.config) as alone:  # nothing remembered from the batch
                plan, out = alone.plan(policies[k : k + 1]), alone.run(policies[k : k + 1], seeds[k : k + 1])
            np.testing.assert_array_equal(plan.controls[0], batch_plan.controls[k])
            np.testing.assert_array_equal(plan.starts[0], batch_plan.starts[k])
            for name in trial._PER_TRIAL:
                np.testing.assert_array_equal(getattr(out, name)[0], getattr(batch, name)[k], err_msg=name)


def test_a_trial_cut_short_is_no_fall_and_under_the_windowed_rule_a_later_fall_is_still_its_fall(monkeypatch):
    """Issue 44: the crawl rule cutting a trial short does not make it a fall; judged over a window, a trial's
    exposure to falls is its whole duration (as a trot's, run whole), so a fall after the cut counts, at its time."""
    base = ql.SimulatorConfig(duration=3.0, crawl_limit=0.01, crawl_window=0.5, drag_limit=1)  # cut within 1.2 s
    start = [GaitParams.initial()] * 2
    with ql.Simulator(base) as sim:
        cut = sim.run(start, [0, 1])
    assert cut.cut_short.all() and not cut.fell.any() and np.isnan(cut.fall_time).all()
    falls_at = 400  # a fall test that holds from 2 s into the scored part, for the second trial only
    monkeypatch.setattr(trial.robot, "has_fallen", lambda height, up: (np.arange(height.shape[1]) >= falls_at)[None]
                        & (np.arange(len(height)) == 1)[:, None])
    for config, later_fall_counts in ((base, True), (dataclasses.replace(base, crawl_window=None), False)):
        with ql.Simulator(config) as sim:
            out = sim.run(start, [0, 1])
        assert out.cut_short.all() and (out.crawl_end_time < falls_at * sim.timestep).all()
        np.testing.assert_array_equal(out.fell, [False, later_fall_counts])
        np.testing.assert_allclose(out.fall_time[1], falls_at * sim.timestep if later_fall_counts else np.nan)
        if later_fall_counts:  # the same rule as `cut`'s: the score ends where the crawl did, fall or not
            np.testing.assert_array_equal(out.distance, cut.distance)


def test_the_commanded_joints_are_the_servos_setpoints_that_the_plans_controls_drive(short_sim):
    """Appendix A's commanded positions: in actuator lengths, what the activation filter reaches under the plan's
    controls (their feed-forward undone by running the filter), at every physics step; they invert to joints."""
    start = ql.GaitParams.initial()
    controls = short_sim.plan(start.to_array()[None]).controls[0]  # (nstep, 12)
    tau = robot.activation_time_constant(short_sim.model)
    activation, reached = controls[0].copy(), []
    for control in controls:  # MuJoCo's Euler step of act' = (ctrl - act) / tau; the start's error decays away
        reached.append(activation.copy())
        activation += short_sim.timestep / tau * (control - activation)
    commanded = short_sim.commanded_joints([start], short_sim.times)[0]
    late = short_sim.times > 1.0
    np.testing.assert_allclose(kinematics.actuator_lengths(commanded)[late], np.array(reached)[late], atol=1e-9)
    joints = np.random.default_rng(0).uniform(-0.5, 0.5, (7, 4, 3))
    np.testing.assert_allclose(kinematics.joints_of_lengths(kinematics.actuator_lengths(joints)), joints, atol=1e-12)


def test_the_joints_follow_the_positions_the_controller_commands_a_little_later(short_sim):
    """Appendix A's commanded positions: every joint of every leg follows them (the measured angles, shifted by the
    best lag up to 0.1 s, within a quarter of the commanded range in RMS), behind them in time, and each leg's own
    command fits it better than another leg's."""
    start = ql.GaitParams.initial()
    rec = short_sim.run([start], seeds=[0], record=True).recording
    commanded, measured = short_sim.commanded_joints([start], rec.time)[0], rec.joint_angles[0, ..., :3]
    assert commanded.shape == measured.shape == (len(rec.time), 4, 3)
    late, n = rec.time > 0.5, len(rec.time)

    def error(lag: int, command: np.ndarray) -> np.ndarray:  # (4, 3) RMS of the measured angle lag steps later
        return np.sqrt(((measured[lag:] - command[:n - lag])[late[lag:]] ** 2).mean(axis=0))

    errors = np.array([error(lag, commanded) for lag in range(int(0.1 / short_sim.timestep) + 1)])
    best = int(errors.sum(axis=(1, 2)).argmin())
    span = np.ptp(commanded[late], axis=0)
    assert best > 0 and (errors[best] < 0.25 * span).all()
    assert (error(best, commanded[:, [1, 0, 3, 2]]) > errors[best]).sum() >= 10  # another leg's command fits worse
