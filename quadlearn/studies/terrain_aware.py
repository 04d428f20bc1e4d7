"""The terrain-aware crawl against the blind one at a step (issue 21, notebook 08).

The terrain-aware crawl (`quadlearn.simulation.footholds`) plans its feet over the known height map and makes up
the torso's lag behind its commanded sway (`footholds.SWAY_LAG`), so that its body leans over the stance feet when
a hind foot lifts onto a step. Here it meets the blind crawl at the obstacle sweep's steps (`terrain.obstacle_sweep`,
a time allowance scaled to each gait's own flat speed), in four designs, so that the map and the lag are told
apart (DESIGNS):

- `STEP_GRIDS`: Hill Climbing 1 learning to climb the terrain study's TRAINING_STEP (12 cm) in the terrain-aware
  crawl and in the blind crawl with the lag made up (the blind crawl without it is the terrain study's "crawl on a
  step"), each a grid of the terrain study's settings (10 seeds of ITERATIONS iterations, the nondeterministic
  model) from the start moved until its plan is reachable there.
- `optima`: each run's optimum (chapter 5's rule, re-scored on the step).
- `obstacles`: the start and the flat optimum (learned blind on flat ground) walked in each design, and each learned
  optimum in its own design, at steps of every height of the sweep.

    python -m quadlearn run terrain_aware      # run (or resume) into figures/data/terrain_aware, then measure
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.experiments.config import Config, override
from quadlearn.reporting.decisions import Group, Rule, claims
from quadlearn.simulation.footholds import SWAY_LAG
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.studies.registry import Context, Measurement, Study, register
from quadlearn.studies.terrain import (
    _BASE, _STEP, FLAT_CRAWL, LONGEST_TRIAL, OBSTACLE_HEIGHTS, _from_a_reachable_start, best_run, crossing_outcomes,
    group_name, highest_crossed, learned_optima, obstacle_sweep)

DESIGNS = {  # name -> the gait design's settings
    "blind": {"terrain_aware": False, "sway_lag": 0.0},
    "blind, lag made up": {"terrain_aware": False, "sway_lag": SWAY_LAG},
    "terrain-aware": {"terrain_aware": True, "sway_lag": SWAY_LAG},
    "terrain-aware, no lag made up": {"terrain_aware": True, "sway_lag": 0.0},
}
STEP_GRIDS = {  # grid name -> its design
    "blind crawl on a step, lag made up": "blind, lag made up",
    "terrain-aware crawl on a step": "terrain-aware",
}
BLIND_ON_A_STEP = "crawl on a step"  # the terrain study's grid: the blind crawl, no lag made up
STORE_NAMES = {name: name.replace(", ", "_").replace(" ", "_").replace("-", "_") for name in STEP_GRIDS}
TARGET_STEP = 0.18  # [m]: a quarter of a leg length, issue 21's target


def _design(design: str) -> dict:
    """Return the overrides that walk a config in the named design of DESIGNS."""
    return {f"simulator.gait.{name}": value for name, value in DESIGNS[design].items()}


def _grids(config: Config) -> dict[str, tuple[Config, ...]]:
    return {STORE_NAMES[name]: (_from_a_reachable_start(override(config, _BASE | _STEP | _design(design))),)
            for name, design in STEP_GRIDS.items()}


def _optima(context: Context, fresh_trials: int, seed: int) -> dict:
    stores = {name: context.stores("terrain_aware")[STORE_NAMES[name]] for name in STEP_GRIDS}
    return learned_optima([], stores, fresh_trials, seed, naming=lambda grid, learner: grid)


def _obstacles(context: Context, trials: int, seed: int, longest: float) -> dict:
    """Walk the start and the flat optimum in every design, and every learned optimum (this study's and the terrain
    study's blind crawl on a step) in its own, at steps of every OBSTACLE_HEIGHTS; one sweep per design."""
    config = context.config
    named = {"start": np.array(config.search.start),
             "flat optimum (HC1)": best_run(context.load("terrain", "transfer"), group_name(FLAT_CRAWL, "HC1"), "flat")}
    learned = dict(context.load("terrain_aware", "optima")["policies"])
    learned[BLIND_ON_A_STEP] = context.load("terrain", "optima")["policies"][group_name(BLIND_ON_A_STEP, "HC1")]
    own = {grid: STEP_GRIDS.get(grid, "blind") for grid in learned}
    sweeps = {}
    for design in DESIGNS:
        policies = {f"{name}, {design}": policy for name, policy in named.items()}
        policies |= {f"{grid}, seed {seed_}": policy for grid, runs in learned.items() if own[grid] == design
                     for seed_, policy in runs.items()}
        sweeps[design] = obstacle_sweep(override(config, _design(design)), policies, OBSTACLE_HEIGHTS,
                                        trials, seed, longest, kinds=("step",))
    return {"sweeps": sweeps, "learned": sorted(learned)}


def merged_sweep(data: dict) -> dict:
    """Return the designs' sweeps of `obstacles` as one `obstacle_sweep` result (its policies' names are unique)."""
    first = next(iter(data["sweeps"].values()))
    merged = {key: first[key] for key in ("trials", "seed", "longest_trial", "time_allowance")}
    merged["rows"] = [row for sweep in data["sweeps"].values() for row in sweep["rows"]]
    for key in ("policies", "flat_speed", "highest_lift"):
        merged[key] = {name: value for sweep in data["sweeps"].values() for name, value in sweep[key].items()}
    return merged


def learned_highest(data: dict) -> dict[str, np.ndarray]:
    """Return per learned grid the highest step each seed's optimum crossed on time in at least half its trials
    [m], by seed."""
    outcomes = crossing_outcomes(merged_sweep(data))
    result = {}
    for grid in data["learned"]:
        mine = outcomes[outcomes.policy.str.startswith(f"{grid}, seed ")]
        heights = {int(policy.rsplit(" ", 1)[1]): highest_crossed(runs) for policy, runs in mine.groupby("policy")}
        result[grid] = np.array([heights[k] for k in sorted(heights)])
    return result


def learned_table(data: dict) -> pd.DataFrame:
    """Return per learned grid the highest step its optima crossed on time: the median over seeds, its range, and
    how many seeds crossed issue 21's TARGET_STEP (a quarter of a leg length)."""
    rows = []
    for grid, heights in learned_highest(data).items():
        rows.append({"learned on the 12 cm step": grid, "seeds": len(heights),
                     "highest crossed, median [m]": float(np.median(heights)),
                     "highest crossed, median [leg lengths]": float(np.median(heights)) / LEG_LENGTH,
                     "lowest [m]": heights.min(), "highest [m]": heights.max(),
                     f"seeds crossing {TARGET_STEP} m": int((heights >= TARGET_STEP - 1e-9).sum())})
    return pd.DataFrame(rows)


def _group(grid: str) -> Group:
    return Group("terrain_aware", "HC1", "nondeterministic", variant=grid, measure="highest step", label=grid)


# Issue 21's rules, fixed here before the step grids they judge (this module: Hill Climbing 1 learning TRAINING_STEP,
# 10 seeds of ITERATIONS iterations, the nondeterministic model). Measure "highest step": each run's optimum walked
# in its own design at the sweep's steps (4 cm apart), the highest that at least half its trials crossed on time.
# Margin: one step of the sweep.
STEP_MARGIN = float(np.round(OBSTACLE_HEIGHTS[1] - OBSTACLE_HEIGHTS[0], 6))
TERRAIN_AWARE_RULES = (
    Rule("Learned on the 12 cm step, the terrain-aware crawl crosses higher steps than the blind crawl (the sway's "
         "lag made up in both)", "greater", _group("terrain-aware crawl on a step"),
         _group("blind crawl on a step, lag made up"), "highest step", margin=STEP_MARGIN,
         thesis="chapter 6: a gait for rough terrain and obstacles"),
    Rule("Learned on the 12 cm step, the blind crawl crosses higher steps with the sway's lag made up than without",
         "greater", _group("blind crawl on a step, lag made up"), _group(BLIND_ON_A_STEP), "highest step",
         margin=STEP_MARGIN, thesis="past the thesis"),
)


def terrain_aware_claims(data: dict) -> pd.DataFrame:
    """Return the claims of TERRAIN_AWARE_RULES (fixed before the runs) decided on `obstacles`."""
    return claims({_group(grid): heights for grid, heights in learned_highest(data).items()}, TERRAIN_AWARE_RULES)


TERRAIN_AWARE_STUDY = register(Study(
    "terrain_aware", "The terrain-aware crawl against the blind one at a step (issue 21)", "terrain_aware", _grids,
    (Measurement("optima", _optima, {"fresh_trials": 8, "seed": 0}, {"fresh_trials": 2}),
     Measurement("obstacles", _obstacles, {"trials": 8, "seed": 0, "longest": LONGEST_TRIAL}, {"trials": 2},
                 reads=("terrain", "chapter5", "learners"), uses=("optima",))),
    notebooks=()))
