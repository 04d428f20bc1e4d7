"""Rough ground's experiments and reports (notebook 08) on synthetic records with known answers, and the
learned optima read from the committed stores."""

import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.analysis import rough_ground
from quadlearn.experiments.store import record_from
from quadlearn.simulation.robot import LEG_LENGTH

FLAT_SPEED = 250.0  # [mm/s]: the synthetic gait's time allowed is 2 x 1.7 m / 0.25 m/s = 13.6 s


def obstacle_record(crossed_up_to: float, beyond: dict | None = None) -> rough_ground.ObstacleSweep:
    """Every trial crosses each obstacle up to `crossed_up_to` [m] high in 8 s and stops in front of a higher one
    (no foot on its top), or does what `beyond` says there."""
    rows = []
    for kind in ("step", "bar"):
        for height in rough_ground.OBSTACLE_HEIGHTS:
            crossed = height <= crossed_up_to
            row = {"policy": "gait", "kind": kind, "height": float(height), "fell": [False] * 4,
                   "crossing_time": [8.0 if crossed else np.nan] * 4, "front_on_top": [bool(crossed)] * 4,
                   "hind_on_top": [bool(crossed)] * 4}
            rows.append(row | ({} if crossed or beyond is None else beyond))
    return record_from(rough_ground.ObstacleSweep, {
        "rows": rows, "policies": {"gait": [0.6, 1.0, 0.2, 0.1, 0.1, 0.3]}, "flat_speed": {"gait": FLAT_SPEED},
        "highest_lift": {"gait": 0.23}, "trials": 4, "seed": 0, "longest_trial": 30.0,
        "time_allowance": rough_ground.TIME_ALLOWANCE})


def test_the_highest_obstacle_crossed_and_what_stops_the_gait_at_the_next():
    table = rough_ground.obstacle_table(obstacle_record(0.2)).set_index("obstacle")
    assert table.loc["step", "highest crossed [m]"] == 0.2
    assert table.loc["bar", "highest crossed [leg lengths]"] == pytest.approx(0.2 / LEG_LENGTH)
    assert table.loc["bar", "time allowed [s]"] == pytest.approx(2 * 1.7 / 0.25)
    assert table.loc["bar", "next height [m]"] == 0.24
    assert table.loc["bar", "next: stopped, no front foot up (share)"] == 1
    assert table.loc["bar", "next: stopped, front feet up, no hind foot (share)"] == 0
    astride = rough_ground.obstacle_table(obstacle_record(0.2, {"front_on_top": [True] * 4})).set_index("obstacle")
    assert astride.loc["step", "next: stopped, front feet up, no hind foot (share)"] == 1
    assert astride.loc["step", "next: stopped, no front foot up (share)"] == 0
    assert astride.loc["step", "highest crossed [m]"] == 0.2
    assert astride.loc["step", "next: stopped, front and hind feet up (share)"] == 0
    up = rough_ground.obstacle_table(obstacle_record(0.2, {"front_on_top": [True] * 4, "hind_on_top": [True] * 4}))
    assert up.set_index("obstacle").loc["step", "next: stopped, front and hind feet up (share)"] == 1
    assert rough_ground.obstacle_table(obstacle_record(0.0)).loc[0, "highest crossed [m]"] == 0.0


def test_a_gait_that_crosses_only_with_more_time_is_reported_as_slow_not_as_stopped():
    late = {"crossing_time": [20.0] * 4, "front_on_top": [True] * 4, "hind_on_top": [True] * 4}
    table = rough_ground.obstacle_table(obstacle_record(0.2, late)).set_index("obstacle")
    assert table.loc["step", "highest crossed [m]"] == 0.2  # 20 s is past its 13.6 s: not crossed on time
    assert table.loc["step", "next: crossed late (share)"] == 1
    assert table.loc["step", "next: stopped, no front foot up (share)"] == 0
    assert table.loc["step", "next: stopped, front feet up, no hind foot (share)"] == 0
    on_time = rough_ground.obstacle_table(obstacle_record(0.2, late | {"crossing_time": [12.0] * 4}))
    assert on_time.set_index("obstacle").loc["step", "highest crossed [m]"] == max(rough_ground.OBSTACLE_HEIGHTS)


def test_crossings_read_the_torso_and_the_toes_of_a_recording():
    step = rough_ground.obstacle("step", 0.12)
    time = np.arange(5) * 1.0
    torso = np.zeros((2, 5, 3))
    torso[0, :, 0] = [0.0, 0.5, 1.0, 1.6, 1.8]  # past 1.7 m at 4 s
    toes = np.zeros((2, 5, 4, 3))
    toes[0, 2, 0] = [1.2, 0.2, 0.2]  # a front toe on the top
    toes[0, 3, 2] = [1.1, -0.2, 0.2]  # a hind toe on the top
    toes[1, 2, 1] = [1.2, -0.2, 0.1]  # a front toe past the face but below the top: at the face
    recording = ql.Recording(time=time, torso_position=torso, torso_quaternion=np.zeros((2, 5, 4)),
                             joint_angles=np.zeros((2, 5, 4, 4)), actuator_force=np.zeros((2, 5, 12)),
                             joint_torque=np.zeros((2, 5, 4, 4)), toe_position=toes)
    crossed = rough_ground.crossings(recording, step)
    assert crossed["crossing_time"][0] == 4.0 and np.isnan(crossed["crossing_time"][1])
    assert crossed["front_on_top"] == [True, False] and crossed["hind_on_top"] == [True, False]
    # CROSSING: only what happened before the trial left the crawl or fell counts
    out = SimpleNamespace(crawl_end_time=np.array([2.5, np.nan]), fall_time=np.array([np.nan, np.nan]))
    np.testing.assert_array_equal(rough_ground.trial_ends(out), [2.5, np.nan])
    ended = rough_ground.crossings(recording, step, rough_ground.trial_ends(out))
    assert np.isnan(ended["crossing_time"][0]) and ended["front_on_top"] == [True, False]
    assert ended["hind_on_top"] == [False, False]  # the hind toe got up at 3 s, after the crawl's end
    late = rough_ground.crossings(recording, step, np.array([4.0, np.nan]))
    np.testing.assert_array_equal(late.pop("crossing_time"), crossed["crossing_time"])  # at the end's moment it
    assert late == {name: crossed[name] for name in late}  # still counts; with no end, the whole trial does
    assert rough_ground.trial_ends(SimpleNamespace(crawl_end_time=np.array([5.0]), fall_time=np.array([4.0]))) == 4.0


def transfer_record(speeds: dict[tuple[str, str], float], seeds: int = 10) -> rough_ground.Transfer:
    rng = np.random.default_rng(0)
    rows = [{"group": group, "seed": seed, "ground": ground, "speed": list(mean + rng.normal(0, 5, 4)),
             "fell": [False] * 4, "drift": [0.0] * 4, "distance": [1.0] * 4}
            for (group, ground), mean in speeds.items() for seed in range(seeds)]
    policies = {group: {str(seed): [0.6, 1.0 + seed / 100, 0.2, 0.1, 0.1, 0.3] for seed in range(seeds)}
                for group, _ in speeds}
    return record_from(rough_ground.Transfer, {"rows": rows, "policies": policies, "fields": 4, "trials": 4, "seed": 0})


SPEEDS = {("crawl on flat, HC1", "flat"): 500, ("crawl on flat, HC1", "bumps"): 350,
          ("crawl on bumps, HC1", "flat"): 480, ("crawl on bumps, HC1", "bumps"): 450,
          ("trot on flat, HC1", "flat"): 600, ("trot on bumps, HC1", "flat"): 520, ("trot on bumps, HC1", "bumps"): 450}


def test_the_transfer_table_and_the_terrain_claims_on_known_speeds():
    data = transfer_record(SPEEDS)
    table = rough_ground.transfer_table(data).set_index("group")
    assert table.loc["crawl on flat, HC1", "kept on bumps (share of flat)"] == pytest.approx(0.7, abs=0.02)
    verdicts = rough_ground.terrain_claims(data).set_index("claim").verdict
    assert verdicts["The trot is faster than the crawl on flat ground (Hill Climbing 1, equal budgets)"] == "reproduced"
    assert verdicts["Learning on bumps pays on bumps (Hill Climbing 1, against the flat-learned crawl)"] == "reproduced"
    # equal speeds: the interval lies below the 2% margin, so the claim is decided against
    assert verdicts["On bumps the crawl is faster than the trot (each learned there)"] == "not reproduced"


def test_the_trots_falls_claim_is_decided_only_where_one_of_its_groups_fell_often_enough():
    """definitions.FALL_CLAIMS on the held-out bumps: the trials each group walked that fell."""
    data = transfer_record(SPEEDS)
    trot, crawl = (rough_ground.group(grid, "HC1", "bumps", "falls") for grid in ("trot on bumps", "crawl on bumps"))
    assert rough_ground.transfer_falls(data)[trot] == rough_ground.transfer_falls(data)[crawl] == (0, 40)  # none fell
    claim = "On bumps the trot falls more than the crawl (each learned there)"
    rare = rough_ground.terrain_claims(data, fall_share=0.05).set_index("claim").loc[claim]
    assert rare.verdict == "not measurable here" and "0 of 40" in rare.why
    rows = [dataclasses.replace(row, fell=[True, False, False, False]) if row.group == "trot on bumps, HC1"
            and row.ground == "bumps" else row for row in data.rows]
    fell = dataclasses.replace(data, rows=rows)
    assert rough_ground.transfer_falls(fell)[trot] == (10, 40)
    assert rough_ground.terrain_claims(fell, fall_share=0.05).set_index("claim").loc[claim, "verdict"] == "reproduced"


def test_the_claims_of_the_learners_on_bumps_on_known_speeds():
    speeds = SPEEDS | {("crawl on bumps, PG1", "bumps"): 400, ("crawl on flat, PG1", "bumps"): 400,
                       ("crawl on bumps, TPE", "bumps"): 440, ("crawl on flat, TPE", "bumps"): 300}
    verdicts = rough_ground.terrain_claims(transfer_record(speeds)).set_index("claim").verdict
    assert verdicts["On bumps Hill Climbing 1 beats Policy Gradient 1 (each learned there)"] == "reproduced"
    assert verdicts["On bumps TPE beats Hill Climbing 1 (each learned there)"] == "not reproduced"
    assert verdicts["Learning on bumps pays on bumps (TPE, against the flat-learned crawl)"] == "reproduced"
    assert verdicts["Learning on bumps pays on bumps (Policy Gradient 1, against the flat-learned crawl)"] == (
        "not reproduced")  # equal speeds: below the margin


@pytest.mark.slow
def test_each_bump_learners_flat_crawl_is_read_from_the_stores_that_have_it_a_missing_one_skipped(tmp_path):
    data = Path(__file__).resolve().parents[2] / "figures" / "studies"
    learned = rough_ground.learned_optima([data / "grid", tmp_path / "no store", data / "learners"], {}, fresh_trials=1,
                                          seeds=tuple(range(10)))  # chapter 5's first 10 of its 20, the learners' 10
    assert set(learned.policies) == {f"crawl on flat, {name}" for name in rough_ground.BUMP_LEARNERS}
    assert all(len(runs) == 10 for runs in learned.policies.values())
    assert all(design.single_step for design in learned.designs.values())


def test_the_best_run_is_the_fastest_on_the_named_ground():
    data = transfer_record(SPEEDS)
    fastest = [dataclasses.replace(row, speed=[900.0] * 4)
               if (row.group, row.ground, row.seed) == ("crawl on bumps, HC1", "bumps", 7) else row for row in data.rows]
    data = dataclasses.replace(data, rows=fastest)
    assert rough_ground.best_run(data, "crawl on bumps, HC1", "bumps")[1] == pytest.approx(1.07)
    with pytest.raises(ValueError, match="no runs of 'trot on flat, HC1' on 'bumps'"):
        rough_ground.best_run(data, "trot on flat, HC1", "bumps")


def test_an_unknown_group_names_the_grids_and_grounds():
    with pytest.raises(ValueError, match="no learned group 'ice', 'HC1'; the grids are"):
        rough_ground.group("ice", "HC1", "flat")
    with pytest.raises(ValueError, match="walks on \\['flat', 'bumps'\\]"):
        rough_ground.group("crawl on bumps", "HC1", "mud")


def test_the_highest_lift_stays_reachable_and_raises_the_lift():
    config = ql.default_config()
    start = np.array(config.search.start)
    raised = rough_ground.highest_lift(config, start)
    with ql.Simulator(config.simulator) as sim:
        assert sim.demands(raised[None]).reachable[0]
    assert raised[2] > start[2] and np.array_equal(np.delete(raised, 2), np.delete(start, 2))


def test_the_farthest_walker_is_chosen_by_the_distance_its_trials_keep():
    config = ql.override(ql.default_config(), {"simulator.duration": 4.0})
    policies = {"start": ql.GaitParams.initial().to_array().tolist(), "fast": [0.63, 1.6, 0.15, 0.15, 0.12, 0.30]}
    # the fast gait walks about 2.5 m in 8 s run whole, but it leaves the crawl early and its trials end there
    assert rough_ground.farthest_on(config, policies, ql.Terrain(), trials=2).tolist() == policies["start"]
    whole = ql.override(config, {"simulator.crawl_limit": None})
    assert rough_ground.farthest_on(whole, policies, ql.Terrain(), trials=2).tolist() == policies["fast"]
    policies["optimum"] = [0.59, 1.2, 0.11, 0.20, 0.27, 0.38]  # chapter 5's walked optimum keeps the crawl
    assert rough_ground.farthest_on(config, policies, rough_ground.TRAINING_STEP, trials=2).tolist() == (
        policies["optimum"])


def coarse_record(change: float) -> rough_ground.CoarseField:
    """`coarse_field` data: 10 optima of two groups at 600 to 690 mm/s on the fine field, `change` faster on the
    coarse one, give or take 1 mm/s per trial."""
    rows = [{"group": group, "seed": k, "fine": [600.0 + 10 * k, 600.0 + 10 * k],
             "coarse": [600.0 + 10 * k + change + 1, 600.0 + 10 * k + change - 1]}
            for group in ("crawl on flat, HC1", "crawl on bumps, HC1") for k in range(10)]
    return rough_ground.CoarseField([rough_ground.FieldPair(**row) for row in rows], rough_ground.COARSE_RESOLUTION,
                                    2, 2, 0)


def test_a_coarse_field_is_taken_only_where_paired_trials_show_no_change():
    claim = rough_ground.COARSE_FIELD_RULES[0].claim
    assert rough_ground.coarse_field_claims(coarse_record(0.0)).set_index("claim").loc[claim, "verdict"] == "reproduced"
    assert rough_ground.coarse_field_claims(coarse_record(60.0)).set_index("claim").loc[claim, "verdict"] == "not reproduced"
    table = rough_ground.coarse_field_table(coarse_record(5.0)).set_index("group")
    assert table.loc["all optima", "optima"] == 20
    assert table.loc["all optima", "change, mean [mm/s]"] == pytest.approx(5.0)
    assert table.loc["crawl on flat, HC1", "a trial's change, sd [mm/s]"] == pytest.approx(1.0)


def test_the_rough_ground_searches_falls_table_sums_falls_and_cuts_over_the_runs_and_says_where_cuts_are_unknown():
    rows = [{"grid": "crawl on bumps", "algorithm": "HC1", "seed": 0, "perturbations": 100, "fell (share)": 0.1,
             "cut short (share)": 0.3, "iterations with a fall": 4},
            {"grid": "crawl on bumps", "algorithm": "HC1", "seed": 1, "perturbations": 300, "fell (share)": 0.0,
             "cut short (share)": 0.1, "iterations with a fall": 0},
            {"grid": "trot on bumps", "algorithm": "HC1", "seed": 0, "perturbations": 100, "fell (share)": 0.2,
             "cut short (share)": float("nan"), "iterations with a fall": 7}]
    table = rough_ground.search_falls_table({"rows": rows}).set_index("grid")
    assert table.loc["crawl on bumps", "fell (share)"] == pytest.approx(10 / 400)
    assert table.loc["crawl on bumps", "cut short (share)"] == pytest.approx(60 / 400)
    assert np.isnan(table.loc["trot on bumps", "cut short (share)"]) and table.loc["trot on bumps", "runs"] == 1
