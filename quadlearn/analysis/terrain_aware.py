"""The terrain-aware crawl against the blind one at a step (issue 21, notebook 08).

The terrain-aware crawl (`quadlearn.simulation.footholds`) plans its feet over the known height map and makes up
the torso's lag behind its commanded sway (`GaitDesign.torso_lag`), so that its body leans over the stance feet when
a hind foot lifts onto a step. Here it meets the blind crawl at the obstacle sweep's steps (`terrain.obstacle_sweep`,
a time allowance scaled to each gait's own flat speed), in four designs, so that the map and the lag are told
apart (DESIGNS):

- `step_grids`: Hill Climbing 1 learning to climb the terrain study's TRAINING_STEP (12 cm) in the terrain-aware
  crawl and in the blind crawl of the design the terrain study's "crawl on a step" is not (that grid is the blind
  crawl of the default design, `default_design`: without the lag made up in the uncompensated controller,
  with it in the default one), each a grid of the terrain study's settings (10 seeds of ITERATIONS iterations, the
  nondeterministic model) from the start moved until its plan is reachable there.
- `FALL_GRID`: Hill Climbing 1 learning the terrain-aware crawl in the fall regime (notebook 06: a narrow track on
  30 cm bumps, where a tenth of the blind crawl's perturbations fall), from the narrow start moved until its plan is
  reachable there; the blind crawl's runs there are the fall-regime study's. `TROT_FALLS`: the diagonal trot
  learned there the same way, to ask whether the crawl falls less than the trot.
- `optima`: each run's optimum (chapter 5's rule, re-scored on its own training ground), and the blind crawl's in
  the fall regime.
- `obstacles`: the start and the flat optimum (learned blind on flat ground) walked in each design, and each
  optimum learned on the step in its own design, at steps of every height of the sweep.
- `fall_regime`: the share of each fall-regime search's perturbations that fell, and each fall-regime optimum
  walked on those bumps and on flat ground.
- `climb`: a recorded trial each of the terrain-aware and the blind crawl's typical optimum learned on the step, for
  the playback.

    python -m quadlearn run terrain_aware      # run (or resume) into figures/studies/terrain_aware, then measure
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions
from quadlearn.analysis.fall_regime import FALL_REGIME, NARROW_START, fall_regime
from quadlearn.analysis.registry import Bound
from quadlearn.analysis.rescoring import finished_traces
from quadlearn.analysis.rough_ground import (
    CROSSING,
    FLAT_CRAWL,
    GRID_BASE,
    OBSTACLE_HEIGHTS,
    ON_THE_STEP,
    TROT_SETTINGS,
    LearnedOptima,
    ObstacleSweep,
    best_run,
    crossing_outcomes,
    crossings,
    from_a_reachable_start,
    group_name,
    highest_crossed,
    learned_optima,
    obstacle_sweep,
    obstacle_table,
    trial_ends,
    walk_on,
)
from quadlearn.analysis.search_analysis import perturbation_falls, perturbation_stops
from quadlearn.experiments.config import Config, override
from quadlearn.experiments.keys import GridRun
from quadlearn.reporting.decisions import Group, Rule, claims
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.terrain import Terrain
from quadlearn.simulation.trial import Recording, Simulator

DESIGNS = {  # name -> whether it plans over the height map and makes up the torso's measured lag
    "blind": {"terrain_aware": False, "lag_made_up": False},
    "blind, lag made up": {"terrain_aware": False, "lag_made_up": True},
    "terrain-aware": {"terrain_aware": True, "lag_made_up": True},
    "terrain-aware, no lag made up": {"terrain_aware": True, "lag_made_up": False},
}
AWARE_ON_A_STEP = "terrain-aware crawl on a step"
BLIND_STEP_GRIDS = {"blind, lag made up": "blind crawl on a step, lag made up",  # blind design -> this study's grid
                    "blind": "blind crawl on a step, no lag made up"}
BLIND_ON_A_STEP = "crawl on a step"  # the terrain study's grid: the blind crawl of the default design
FALL_GRID = "terrain-aware crawl in the fall regime"
TROT_FALLS = "trot in the fall regime"  # the blind diagonal trot, from the narrow start moved to where it reaches
BLIND_FALLS = "blind crawl in the fall regime"  # the fall-regime study's runs
TARGET_STEP = 0.18  # [m]: a quarter of a leg length, issue 21's target
KEPT_SPEED = 0.8  # issue 21's target: the share of its flat speed the terrain-aware crawl keeps in the fall regime
FALL_GROUND = {name: value for name, value in FALL_REGIME.items() if name.startswith("simulator.terrain")}


def made_up_lag(config: Config) -> float:
    """Return the sway lag [s] that makes up the torso's measured lag (`GaitDesign.torso_lag`) in `config`: what the
    legs' command lead (`GaitDesign.command_lead`, which leads the sway's clock too) leaves of it."""
    gait = config.simulator.gait
    return max(round(gait.torso_lag - gait.command_lead, 6), 0.0)


def default_design(config: Config) -> str:
    """Return the blind design that `config` walks: "blind, lag made up" where its sway lag makes up what the legs'
    command lead leaves of the torso's lag (`made_up_lag`; the walked controller's defaults), else "blind"."""
    lag = made_up_lag(config)
    return "blind, lag made up" if lag > 0 and config.simulator.gait.sway_lag == lag else "blind"


def step_grids(config: Config) -> dict[str, str]:
    """Return the step grids this study runs in `config` (grid -> design): the terrain-aware crawl's, and the blind
    crawl's in the blind design that the terrain study's grid (`default_design`) is not."""
    other = next(design for design in BLIND_STEP_GRIDS if design != default_design(config))
    return {AWARE_ON_A_STEP: "terrain-aware", BLIND_STEP_GRIDS[other]: other}


def learned_designs(learned: list[str]) -> dict[str, str]:
    """Return the design of each grid learned on the step (`Obstacles.learned`): this study's by its name, the
    terrain study's grid the blind design that none of this study's has."""
    own = {AWARE_ON_A_STEP: "terrain-aware"} | {grid: design for design, grid in BLIND_STEP_GRIDS.items()}
    designs = {grid: own[grid] for grid in learned if grid != BLIND_ON_A_STEP}
    if BLIND_ON_A_STEP in learned:
        designs[BLIND_ON_A_STEP] = next(design for design in BLIND_STEP_GRIDS if design not in designs.values())
    return designs


def store_name(grid: str) -> str:
    """Return the folder of one of this study's grids under its data folder."""
    return grid.replace(", ", "_").replace(" ", "_").replace("-", "_")


def _design(design: str, config: Config) -> dict:
    """Return the overrides that walk `config` in the named design of DESIGNS (no lag made up: beyond the command
    lead, none)."""
    chosen = DESIGNS[design]
    return {"simulator.gait.terrain_aware": chosen["terrain_aware"],
            "simulator.gait.sway_lag": made_up_lag(config) if chosen["lag_made_up"] else 0.0}


def grids(config: Config) -> dict[str, tuple[Config, ...]]:
    grids = {name: override(config, GRID_BASE | ON_THE_STEP | _design(design, config))
             for name, design in step_grids(config).items()}
    in_the_fall_regime = fall_regime(config) | {"grid.learners": ["HC1"], "search.start": list(NARROW_START)}
    grids[FALL_GRID] = override(config, in_the_fall_regime | _design("terrain-aware", config))
    grids[TROT_FALLS] = override(config, in_the_fall_regime | TROT_SETTINGS)
    return {store_name(name): (from_a_reachable_start(grid),) for name, grid in grids.items()}


def _named(grid: str, learner: str) -> str:
    return f"{grid}, {learner}"


def measure_optima(study: Bound, fresh_trials: int, seed: int) -> LearnedOptima:
    stores = {name: study.stores()[store_name(name)] for name in [*step_grids(study.config), FALL_GRID, TROT_FALLS]}
    return learned_optima([], stores | {BLIND_FALLS: study.other("fall_regime").store()}, fresh_trials, seed, naming=_named)


@dataclass(frozen=True)
class Obstacles:
    """One obstacle sweep per design (`DESIGNS`), and the learned grids whose optima they walk."""

    sweeps: dict[str, ObstacleSweep]
    learned: list[str]


def measure_obstacles(study: Bound, trials: int, seed: int, longest: float) -> Obstacles:
    """Walk the start and the flat optimum in every design, and every learned optimum (this study's and the terrain
    study's blind crawl on a step) in its own, at steps of every OBSTACLE_HEIGHTS; one sweep per design."""
    config = study.config
    named = {"start": np.array(config.search.start),
             "flat optimum (HC1)": best_run(study.other("terrain").load("transfer"), group_name(FLAT_CRAWL, "HC1"), "flat")}
    optima = study.load("optima").policies
    learned = {grid: optima[_named(grid, "HC1")] for grid in step_grids(config)}
    learned[BLIND_ON_A_STEP] = study.other("terrain").load("optima").policies[group_name(BLIND_ON_A_STEP, "HC1")]
    own = learned_designs(list(learned))
    sweeps = {}
    for design in DESIGNS:
        policies = {f"{name}, {design}": policy for name, policy in named.items()}
        policies |= {str(GridRun(grid, int(seed_))): policy for grid, runs in learned.items() if own[grid] == design
                     for seed_, policy in runs.items()}
        sweeps[design] = obstacle_sweep(override(config, _design(design, config)), policies, OBSTACLE_HEIGHTS,
                                        trials, seed, longest, kinds=("step",), while_crawling=study.defines(CROSSING))
    return Obstacles(sweeps, sorted(learned))


@dataclass(frozen=True)
class FallRun:
    """A fall-regime run of Hill Climbing 1: its search's perturbations that fell (or that the crawl limit cut
    short, `search_analysis.perturbation_stops`), and its optimum's fresh trials in the gait it was learned with, on
    the bumps and on flat ground."""

    grid: str
    seed: int
    perturbations: int
    fell_share: float  # of its perturbations' trials, fallen (or, under today's definitions, cut short; NaN: not
    # recorded)
    speed_on_bumps: list[float]  # [mm/s]
    fell_on_bumps: list[bool]
    speed_on_flat: list[float]
    fell_on_flat: list[bool]


@dataclass(frozen=True)
class FallRegimeRuns:
    """Every fall-regime run (`measure_fall_regime`)."""

    rows: list[FallRun]
    trials: int
    seed: int


def measure_fall_regime(study: Bound, trials: int, seed: int) -> FallRegimeRuns:
    """Return per fall-regime run of Hill Climbing 1 (the terrain-aware crawl's, the trot's and the blind crawl's)
    the share of its search's perturbations that fell, and its optimum's `trials` fresh trials, in the gait it was
    learned with, on those bumps and on flat ground. A fall is one as `definitions.FALL` says where it judges the
    study (never a trial cut short), else any stop (`perturbation_stops`)."""
    rng = np.random.default_rng(seed)
    falls_only = study.defines(definitions.FALL)
    optima = study.load("optima")
    own = study.stores()
    stores = {grid: own[store_name(grid)] for grid in (FALL_GRID, TROT_FALLS)} | {BLIND_FALLS: study.other("fall_regime").store()}
    config = override(study.config, FALL_GROUND)
    rows = []
    for grid, path in stores.items():
        runs, gait = optima.policies[_named(grid, "HC1")], optima.designs[_named(grid, "HC1")]
        policies = np.array([runs[k] for k in sorted(runs, key=int)])
        walked = {ground: walk_on(config, terrain, policies, trials, rng, gait)
                  for ground, terrain in (("bumps", config.simulator.terrain), ("flat", Terrain()))}
        falls = {cell[2]: perturbation_falls(trace) if falls_only else np.concatenate(perturbation_stops(trace))
                 for cell, trace in finished_traces(path).items() if cell[0] == "HC1"}
        for k, run in enumerate(sorted(runs, key=int)):
            rows.append(FallRun(grid, int(run), len(falls[int(run)]), float(falls[int(run)].mean()),
                                **{f"{key}_on_{ground}": values[key][k] for ground, values in walked.items()
                                   for key in ("speed", "fell")}))
    return FallRegimeRuns(rows, trials, seed)


POSE_DECIMALS = 5  # the climb's saved poses: 0.01 mm and 1e-5 rad, far finer than a playback shows


@dataclass(frozen=True)
class ClimbGait:
    """One recorded trial of a typical optimum on the step, as poses (`climb_recording` makes a Recording of it)."""

    grid: str
    seed: int
    policy: list[float]  # FIELDS' order
    typical_highest: float  # its grid's median highest step crossed [m]
    speed: float  # [mm/s]
    crossed: bool
    torso_position: list[list[float]]  # per frame [m]
    torso_quaternion: list[list[float]]
    joint_angles: list[list[list[float]]]  # per frame, leg and joint [rad]
    time: list[float]  # [s]


@dataclass(frozen=True)
class Climb:
    """The terrain-aware and the blind crawl's typical optima on a step `height` high (`measure_climb`)."""

    height: float  # [m]
    gaits: list[ClimbGait]
    trials: int
    seed: int


def measure_climb(study: Bound, seconds: float, frame_rate: float, trials: int, seed: int) -> Climb:
    """Return a recorded trial each of the terrain-aware crawl's and the blind crawl's (lag made up) typical optimum
    learned on the step (the lowest seed whose optimum crossed its grid's median highest step) on a step as high as
    the terrain-aware ones' median: of `trials` recorded trials, the one of median distance, as poses at
    `frame_rate` (`climb_recording` makes the playback's Recording again)."""
    obstacles = study.load("obstacles")
    highest, designs, policies = learned_highest(obstacles), learned_designs(obstacles.learned), merged_sweep(obstacles).policies
    typical = {grid: float(np.sort(heights)[len(heights) // 2]) for grid, heights in highest.items()}
    height = max(typical[AWARE_ON_A_STEP], OBSTACLE_HEIGHTS[0])
    seeds = np.random.default_rng(seed).integers(2**32, size=trials, dtype=np.uint64)
    shown = []
    for design in ("terrain-aware", "blind, lag made up"):
        grid = next(grid for grid, its in designs.items() if its == design)
        runs = {GridRun.parse(name).seed: policy for name, policy in policies.items()
                if name.startswith(f"{grid}, seed ")}
        chosen = sorted(runs)[int(np.flatnonzero(highest[grid] == typical[grid])[0])]
        config = override(study.config, _design(design, study.config) | {
            "simulator.terrain.kind": "step", "simulator.terrain.height": height, "simulator.duration": seconds})
        with Simulator(config.simulator) as sim:
            out = sim.run(np.repeat([runs[chosen]], trials, axis=0), seeds, record=True)
        k = int(np.argsort(out.distance)[(trials - 1) // 2])  # the median trial (the lower of two middles)
        recording = out.recording
        every = max(1, round(1.0 / (frame_rate * (recording.time[1] - recording.time[0]))))
        ends = trial_ends(out) if study.defines(CROSSING) else None
        crossed = crossings(recording, config.simulator.terrain, ends)["crossing_time"][k]
        shown.append(ClimbGait(grid, int(chosen), runs[chosen], typical[grid], float(out.speed_mm_s[k]),
                               bool(np.isfinite(crossed)),
                               **{name: np.round(getattr(recording, name)[k, ::every], POSE_DECIMALS).tolist()
                                  for name in ("torso_position", "torso_quaternion", "joint_angles")},
                               time=np.round(recording.time[::every], POSE_DECIMALS).tolist()))
    return Climb(height, shown, trials, seed)


def climb_recording(gait: ClimbGait) -> Recording:
    """Return one gait of `climb` as a Recording of one trial that holds its poses (the forces and toes left 0)."""
    poses = {name: np.array(getattr(gait, name))[None] for name in ("torso_position", "torso_quaternion", "joint_angles")}
    frames = poses["torso_position"].shape[1]
    return Recording(time=np.array(gait.time), **poses, actuator_force=np.zeros((1, frames, 12)),
                     joint_torque=np.zeros((1, frames, 4, 4)), toe_position=np.zeros((1, frames, 4, 3)))


def merged_sweep(data: Obstacles) -> ObstacleSweep:
    """Return the designs' sweeps of `obstacles` as one `obstacle_sweep` result (its policies' names are unique)."""
    sweeps = list(data.sweeps.values())

    def merged(name: str) -> dict:
        return {key: value for sweep in sweeps for key, value in getattr(sweep, name).items()}

    return dataclasses.replace(sweeps[0], rows=[row for sweep in sweeps for row in sweep.rows],
                               policies=merged("policies"), flat_speed=merged("flat_speed"),
                               highest_lift=merged("highest_lift"))


def fall_regime_table(data: FallRegimeRuns) -> pd.DataFrame:
    """Return per design in the fall regime: the share of its searches' perturbations that fell (or that the crawl
    limit cut short, which scores a trial as a fall), its optima's mean
    speed on the bumps and on flat ground (the mean over runs of the mean over trials), the share of the flat speed
    kept on the bumps, and the optima's falls there."""
    frame = pd.DataFrame(data.rows)
    rows = []
    for grid, runs in frame.groupby("grid", sort=False):
        bumps, flat = runs.speed_on_bumps.map(np.mean), runs.speed_on_flat.map(np.mean)
        rows.append({"Hill Climbing 1, deterministic": grid, "runs": len(runs),
                     "perturbations": int(runs.perturbations.sum()), "perturbations fell or cut short (share)":
                     float((runs.fell_share * runs.perturbations).sum() / runs.perturbations.sum()),
                     "optima on the bumps [mm/s]": bumps.mean(), "optima on flat ground [mm/s]": flat.mean(),
                     "kept on the bumps (share of flat)": bumps.mean() / flat.mean(),
                     "optima fell on the bumps (share)": runs.fell_on_bumps.map(np.mean).mean()})
    return pd.DataFrame(rows)


def learned_highest(data: Obstacles) -> dict[str, np.ndarray]:
    """Return per learned grid the highest step each seed's optimum crossed on time in at least half its trials
    [m], by seed."""
    outcomes = crossing_outcomes(merged_sweep(data))
    result = {}
    for grid in data.learned:
        mine = outcomes[outcomes.policy.str.startswith(f"{grid}, seed ")]
        heights = {GridRun.parse(policy).seed: highest_crossed(runs) for policy, runs in mine.groupby("policy")}
        result[grid] = np.array([heights[k] for k in sorted(heights)])
    return result


def learned_table(data: Obstacles) -> pd.DataFrame:
    """Return per learned grid the highest step its optima crossed on time: the median over seeds, its range, how
    many seeds crossed issue 21's TARGET_STEP (a quarter of a leg length), and, averaged over the seeds, what became
    of each optimum's trials at the first height it failed (`terrain.obstacle_table`'s "next" columns)."""
    per_seed = obstacle_table(merged_sweep(data))
    rows = []
    for grid, heights in learned_highest(data).items():
        mine = per_seed[per_seed.policy.str.startswith(f"{grid}, seed ")]
        rows.append({"learned on the 12 cm step": grid, "seeds": len(heights),
                     "highest crossed, median [m]": float(np.median(heights)),
                     "highest crossed, median [leg lengths]": float(np.median(heights)) / LEG_LENGTH,
                     "lowest [m]": heights.min(), "highest [m]": heights.max(),
                     f"seeds crossing {TARGET_STEP} m": int((heights >= TARGET_STEP - 1e-9).sum()),
                     **mine.filter(like="next: ").mean().to_dict()})
    return pd.DataFrame(rows)


def _on_the_step(design: str) -> Group:
    """Return the claim group of the grid learned on the step in a design (`learned_designs`)."""
    name = f"learned on the step, {design}"
    return Group("terrain_aware", "HC1", "nondeterministic", variant=name, measure="highest step", label=name)


def _group(grid: str, measure: str, label: str = "") -> Group:
    """Return the claim group of a fall-regime grid's runs by what each contributes."""
    return Group("terrain_aware", "HC1", "deterministic", variant=grid, measure=measure, label=label or grid)


# Issue 21's rules, fixed here before the step grids they judge (this module: Hill Climbing 1 learning TRAINING_STEP,
# 10 seeds of ITERATIONS iterations, the nondeterministic model). Measure "highest step": each run's optimum walked
# in its own design at the sweep's steps (4 cm apart), the highest that at least half its trials crossed on time.
# Margin: one step of the sweep.
STEP_MARGIN = float(np.round(OBSTACLE_HEIGHTS[1] - OBSTACLE_HEIGHTS[0], 6))
TERRAIN_AWARE_RULES = (
    Rule("Learned on the 12 cm step, the terrain-aware crawl crosses higher steps than the blind crawl (the sway's "
         "lag made up in both)", "greater", _on_the_step("terrain-aware"), _on_the_step("blind, lag made up"),
         "highest step", margin=STEP_MARGIN, thesis="chapter 6: a gait for rough terrain and obstacles"),
    Rule("Learned on the 12 cm step, the blind crawl crosses higher steps with the sway's lag made up than without",
         "greater", _on_the_step("blind, lag made up"), _on_the_step("blind"), "highest step", margin=STEP_MARGIN,
         thesis="past the thesis"),
)


# The fall regime's rules, fixed with FALL_GRID before its runs (Hill Climbing 1, 10 seeds of chapter 5's 200
# iterations, the deterministic model, FALL_REGIME's ground and box). Measure "falls": the share of a search's
# perturbations that fell; "speed": its optimum's mean speed over fresh trials, on those bumps or on flat ground.
# Issue 21's targets as claims: at most half the blind crawl's falls, at least KEPT_SPEED of the flat speed.
# Margins: half a percentage point of falls; for speeds the usual share of B.
FALL_MARGIN = 0.005
_HALF_BLIND = _group(BLIND_FALLS, "half the falls", "half the blind crawl's falls in the fall regime")
_KEPT = _group(FALL_GRID, f"{KEPT_SPEED} of flat speed", f"{KEPT_SPEED} of its flat speed")
FALL_REGIME_RULES = (
    Rule("In the fall regime the terrain-aware crawl's perturbations fall at most half as often as the blind "
         "crawl's (Hill Climbing 1)", "not greater", _group(FALL_GRID, "falls"), _HALF_BLIND, "falls", margin=FALL_MARGIN,
         thesis="chapter 6: the crawl's rationale, balance on rough ground"),
    Rule(f"In the fall regime the terrain-aware crawl keeps at least {KEPT_SPEED:.0%} of its flat speed (its optima, "
         "paired)", "greater", _group(FALL_GRID, "speed"), _KEPT, "speed", paired=True,
         thesis="issue 21's target"),
    Rule("In the fall regime the terrain-aware crawl's optima are faster than the blind crawl's on the bumps",
         "greater", _group(FALL_GRID, "speed"), _group(BLIND_FALLS, "speed"), "speed", thesis="past the thesis"),
    # Fixed before the trot's runs (commit 9aa6ca3, then runs/fall_trot_rule.py; the runs were made into runs/fall_trot
    # and moved here unchanged): the grids share seeds 0-9, so the comparison is paired; margin one percentage point.
    Rule("In the fall regime the crawl falls less than the trot (Hill Climbing 1, paired seeds)", "greater",
         _group(TROT_FALLS, "falls"), _group(BLIND_FALLS, "falls"), "falls", margin=0.01, paired=True,
         thesis="the crawl's rationale: three feet down keep the balance"),
)

# In the crawl with margin (issue 44): the same comparisons with their sources as the thesis gives them; "falls"
# counts a search's perturbations that fell, not those the crawl rule cut short (definitions.FALL), decided where
# they fall (definitions.FALL_CLAIMS); "highest step" as definitions.CROSSING says.
_BALANCE = "section 4.1.1: three legs always down keep the balance over uneven terrain"
_MARGIN_SOURCES = {FALL_REGIME_RULES[0].claim: f"{_BALANCE}; the terrain-aware crawl against the blind is issue 21's "
                                               "target", FALL_REGIME_RULES[3].claim: _BALANCE}
UNDER_MARGIN = (TERRAIN_AWARE_RULES + tuple(dataclasses.replace(rule, thesis=_MARGIN_SOURCES.get(rule.claim, rule.thesis))
                                            for rule in FALL_REGIME_RULES),
                (*definitions.SIMULATION, definitions.HELD_OPTIMUM, definitions.FALL_REGIME, definitions.FALL_CLAIMS,
                 CROSSING))


def step_claims(obstacles: Obstacles) -> pd.DataFrame:
    """Return the claims of TERRAIN_AWARE_RULES (fixed before the runs) decided on `obstacles`."""
    designs = learned_designs(obstacles.learned)
    return claims({_on_the_step(designs[grid]): heights for grid, heights in learned_highest(obstacles).items()},
                  TERRAIN_AWARE_RULES)


def fall_regime_claims(falls: FallRegimeRuns, fall_share: float = 0.0) -> pd.DataFrame:
    """Return the claims of FALL_REGIME_RULES (fixed before the runs) decided on `fall_regime`; a claim on falls only
    where one of the grids it reads fell at least `fall_share` of its perturbations (definitions.FALL_CLAIMS)."""
    groups, counted = {}, {}
    frame = pd.DataFrame(falls.rows).sort_values(["grid", "seed"])
    for grid, runs in frame.groupby("grid"):
        groups[_group(grid, "falls")] = runs.fell_share.to_numpy()
        groups[_group(grid, "speed")] = runs.speed_on_bumps.map(np.mean).to_numpy()
        # the perturbations that fell, of those scored (the half of the blind crawl's reads the blind crawl's)
        counted[_group(grid, "falls")] = (int(np.round(np.nansum(runs.fell_share * runs.perturbations))),
                                          int(runs.perturbations.sum()))
        if grid == BLIND_FALLS:
            groups[_HALF_BLIND] = 0.5 * runs.fell_share.to_numpy()
            counted[_HALF_BLIND] = counted[_group(grid, "falls")]
        if grid == FALL_GRID:
            groups[_KEPT] = KEPT_SPEED * runs.speed_on_flat.map(np.mean).to_numpy()
    return claims(groups, FALL_REGIME_RULES, counted, fall_share)


def designs_table(data: Obstacles) -> pd.DataFrame:
    """Return `terrain.obstacle_table` of `obstacles`'s start and flat optimum, each walked in every design."""
    table = obstacle_table(merged_sweep(data))
    return table[~table.policy.str.contains(", seed ")].reset_index(drop=True)
