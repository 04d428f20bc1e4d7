"""The terrain-aware crawl's study (notebook 08): its designs and grids, and its reports on synthetic sweeps with
known answers."""

import numpy as np
import pytest

from quadlearn.analysis import rough_ground, terrain_aware
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.experiments.store import record_from
from quadlearn.simulation.gait import SWAY_LAG
from quadlearn.simulation.trial import Simulator
from quadlearn.studies import STUDIES

GRIDS = [terrain_aware.BLIND_STEP_GRIDS["blind, lag made up"], terrain_aware.AWARE_ON_A_STEP]  # those of config.UNCOMPENSATED


def sweep(highest: dict[str, float]) -> dict:
    """An obstacle sweep of one design in which every trial of policy `name` crosses each step up to
    highest[name] [m] in 8 s and stops at its face above that."""
    rows = [{"policy": name, "kind": "step", "height": float(height), "fell": [False] * 2,
             "crossing_time": [8.0 if height <= top else np.nan] * 2, "front_on_top": [bool(height <= top)] * 2,
             "hind_on_top": [bool(height <= top)] * 2, "beyond_reach": 0.0}
            for name, top in highest.items() for height in rough_ground.OBSTACLE_HEIGHTS]
    return {"rows": rows, "policies": {name: [0.6, 1.0, 0.2, 0.1, 0.1, 0.3] for name in highest},
            "flat_speed": dict.fromkeys(highest, 250.0), "highest_lift": dict.fromkeys(highest, 0.2), "trials": 2,
            "seed": 0, "longest_trial": 30.0, "time_allowance": rough_ground.TIME_ALLOWANCE}


def obstacles(aware_top: float, blind_top: float, seeds: int = 10, learned: list[str] | None = None
              ) -> terrain_aware.Obstacles:
    """`obstacles` data: the terrain-aware grid's optima cross up to aware_top, the other grids' up to blind_top
    (the grids learned on the step: those of the uncompensated controller, config.UNCOMPENSATED, by default)."""
    learned = learned or [*GRIDS, terrain_aware.BLIND_ON_A_STEP]
    tops = {grid: aware_top if grid == terrain_aware.AWARE_ON_A_STEP else blind_top for grid in learned}
    design = terrain_aware.learned_designs(learned)
    sweeps = {name: sweep({f"grid, {name}": 0.04} | {f"{grid}, seed {k}": top for grid, top in tops.items()
                                                    if design[grid] == name for k in range(seeds)})
              for name in terrain_aware.DESIGNS}
    return record_from(terrain_aware.Obstacles, {"sweeps": sweeps, "learned": sorted(tops)})


def falls(aware: float, blind: float, bumps: float = 500.0, flat: float = 550.0, trot: float = 0.2,
          seeds: int = 10) -> terrain_aware.FallRegimeRuns:
    """`fall_regime` data: each search's perturbations fell at these shares; the terrain-aware optima walk at
    `bumps` and `flat` mm/s (give or take 1), the blind crawl's at 400 on the bumps, the trot's at 900."""
    rows = [terrain_aware.FallRun(grid, k, 2000, share + 0.001 * (k % 3), [speed + k % 2] * 2, [False] * 2,
                                  [flat if grid == terrain_aware.FALL_GRID else 2 * speed] * 2, [False] * 2)
            for grid, share, speed in ((terrain_aware.FALL_GRID, aware, bumps), (terrain_aware.BLIND_FALLS, blind, 400.0),
                                       (terrain_aware.TROT_FALLS, trot, 900.0))
            for k in range(seeds)]
    return terrain_aware.FallRegimeRuns(rows, 2, 0)


def test_the_designs_tell_the_map_and_the_made_up_lag_apart_and_the_grids_walk_their_own():
    designs = terrain_aware.DESIGNS
    assert {(d["terrain_aware"], d["lag_made_up"]) for d in designs.values()} == {
        (False, False), (False, True), (True, True), (True, False)}
    before = override(default_config(), UNCOMPENSATED)
    assert terrain_aware.made_up_lag(before) == SWAY_LAG
    walked = default_config()  # its legs' command lead makes up part of the lag: not twice
    assert terrain_aware.made_up_lag(walked) + walked.simulator.gait.command_lead == pytest.approx(SWAY_LAG)
    configs = STUDIES["terrain_aware"].configs(before)
    assert terrain_aware.step_grids(before) == dict(zip(GRIDS, ["blind, lag made up", "terrain-aware"]))
    for name, design in terrain_aware.step_grids(before).items():
        config = configs[terrain_aware.store_name(name)][0]
        gait = config.simulator.gait
        assert (gait.terrain_aware, gait.sway_lag) == (designs[design]["terrain_aware"],
                                                       SWAY_LAG if designs[design]["lag_made_up"] else 0.0)
        assert config.simulator.terrain == rough_ground.TRAINING_STEP and config.grid.learners == ("HC1",)
        with Simulator(config.simulator) as sim:  # its start was moved until its plan is reachable on the step
            assert sim.demands(np.array(config.search.start)[None]).reachable[0]


def test_where_the_default_crawl_makes_up_the_lag_the_study_learns_the_blind_crawl_without_it_for_the_comparison():
    walked = default_config()
    assert terrain_aware.default_design(override(walked, UNCOMPENSATED)) == "blind"
    assert terrain_aware.default_design(walked) == "blind, lag made up"
    grids = terrain_aware.step_grids(walked)
    assert grids == {terrain_aware.AWARE_ON_A_STEP: "terrain-aware",
                     terrain_aware.BLIND_STEP_GRIDS["blind"]: "blind"}
    blind = STUDIES["terrain_aware"].configs(walked)[terrain_aware.store_name(terrain_aware.BLIND_STEP_GRIDS["blind"])]
    assert blind[0].simulator.gait.sway_lag == 0.0 and walked.simulator.gait.sway_lag > 0
    learned = [*grids, terrain_aware.BLIND_ON_A_STEP]
    assert terrain_aware.learned_designs(learned)[terrain_aware.BLIND_ON_A_STEP] == "blind, lag made up"
    claims = terrain_aware.step_claims(obstacles(0.2, 0.12, learned=learned)).set_index("claim")
    lag_rule = terrain_aware.TERRAIN_AWARE_RULES[1].claim
    assert claims.loc[lag_rule, "A"] == "learned on the step, blind, lag made up"
    assert claims.loc[lag_rule, "verdict"] == "not reproduced"  # both blind designs cross 12 cm here


def test_each_seeds_highest_step_decides_the_claims():
    higher = terrain_aware.step_claims(obstacles(aware_top=0.2, blind_top=0.12)).set_index("claim")
    rule = terrain_aware.TERRAIN_AWARE_RULES[0].claim
    assert higher.loc[rule, "verdict"] == "reproduced"
    assert higher.loc[rule, "difference (A - B)"] == pytest.approx(0.08)
    same = terrain_aware.step_claims(obstacles(aware_top=0.12, blind_top=0.12)).set_index("claim")
    assert same.loc[rule, "verdict"] == "not reproduced"  # a difference of 0 is below the one-step margin
    table = terrain_aware.learned_table(obstacles(aware_top=0.2, blind_top=0.12)).set_index("learned on the 12 cm step")
    assert table.loc[GRIDS[1], "highest crossed, median [m]"] == pytest.approx(0.2)
    assert table.loc[GRIDS[1], f"seeds crossing {terrain_aware.TARGET_STEP} m"] == 10
    assert table.loc[GRIDS[0], f"seeds crossing {terrain_aware.TARGET_STEP} m"] == 0


def test_the_merged_sweep_keeps_every_designs_policies():
    data = obstacles(0.2, 0.12, seeds=2)
    merged = terrain_aware.merged_sweep(data)
    assert len(merged.flat_speed) == sum(len(s.flat_speed) for s in data.sweeps.values())
    table = rough_ground.obstacle_table(merged).set_index("policy")
    assert table.loc[f"{GRIDS[1]}, seed 1", "highest crossed [m]"] == pytest.approx(0.2)
    assert table.loc["grid, blind", "next: beyond reach [mm]"] == 0.0
    named = terrain_aware.designs_table(data)
    assert sorted(named.policy) == sorted(f"grid, {design}" for design in terrain_aware.DESIGNS)


def test_a_climbs_poses_make_a_recording_the_playback_reads():
    frames = 5
    gait = {"time": np.arange(frames) * 0.04, "torso_position": np.zeros((frames, 3)),
            "torso_quaternion": np.tile([1.0, 0, 0, 0], (frames, 1)), "joint_angles": np.zeros((frames, 4, 4))}
    shown = terrain_aware.ClimbGait("grid", 0, [0.6, 1.0, 0.2, 0.1, 0.1, 0.3], 0.12, 250.0, True,
                                    **{name: np.asarray(v).tolist() for name, v in gait.items()})
    recording = terrain_aware.climb_recording(shown)
    assert recording.torso_position.shape == (1, frames, 3) and recording.joint_angles.shape == (1, frames, 4, 4)
    np.testing.assert_array_equal(recording.time, gait["time"])


def test_the_fall_regimes_targets_are_decided_by_their_rules():
    half, kept, faster, trot = (rule.claim for rule in terrain_aware.FALL_REGIME_RULES)
    met = terrain_aware.fall_regime_claims(falls(0.02, 0.1)).set_index("claim")
    assert met.loc[half, "verdict"] == "reproduced"  # 2% against half of 10%
    assert met.loc[kept, "verdict"] == "reproduced"  # 500 of 550 mm/s: 91%
    assert met.loc[faster, "verdict"] == "reproduced"
    assert met.loc[trot, "verdict"] == "reproduced" and met.loc[trot, "paired"]  # 20% against 10%
    assert terrain_aware.fall_regime_claims(falls(0.02, 0.1, trot=0.1)).set_index("claim").loc[
        trot, "verdict"] == "not reproduced"  # no difference: below the one-point margin
    missed = terrain_aware.fall_regime_claims(falls(0.08, 0.1, bumps=400.0)).set_index("claim")
    assert missed.loc[half, "verdict"] == "not reproduced"  # 8% is above 5%
    assert missed.loc[kept, "verdict"] == "not reproduced"  # 400 of 550: 73%
    table = terrain_aware.fall_regime_table(falls(0.02, 0.1)).set_index("Hill Climbing 1, deterministic")
    assert table.loc[terrain_aware.FALL_GRID, "perturbations fell or cut short (share)"] == pytest.approx(0.02 + 0.001 * 0.9)
    assert table.loc[terrain_aware.FALL_GRID, "kept on the bumps (share of flat)"] == pytest.approx(500.5 / 550)


def test_the_fall_regimes_fall_claims_are_decided_only_where_a_grid_they_read_fell_often_enough():
    """definitions.FALL_CLAIMS: the falls claims read the perturbations their grids' searches scored (the half of the
    blind crawl's reads the blind crawl's); the speed claims are not gated."""
    half, kept, faster, trot = (rule.claim for rule in terrain_aware.FALL_REGIME_RULES)
    rare = terrain_aware.fall_regime_claims(falls(0.01, 0.02, trot=0.04), fall_share=0.05).set_index("claim")
    assert rare.loc[half, "verdict"] == rare.loc[trot, "verdict"] == "not measurable here"
    assert "blind" in rare.loc[half, "why"] and "5%" in rare.loc[trot, "why"]
    assert rare.loc[kept, "verdict"] == rare.loc[faster, "verdict"] == "reproduced"
    often = terrain_aware.fall_regime_claims(falls(0.02, 0.1), fall_share=0.05).set_index("claim")
    decided = terrain_aware.fall_regime_claims(falls(0.02, 0.1)).set_index("claim")
    assert (often.verdict == decided.verdict).all()  # the blind crawl's 10% (and the trot's 20%) decide both
