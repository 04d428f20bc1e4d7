"""Rough ground and obstacles (issue 12, notebook 08): the thesis designs its crawl "for future use in rough
terrain"; here we measure it there.

- `bump_sweep`: named gaits on bumps of increasing height, over held-out terrains and noise seeds.
- `ROUGH_GRIDS`: learning on rough ground, and the diagonal trot beside the crawl, each a grid of chapter 5's
  config (iterations of 10 trials, 10 seeds, the nondeterministic model) in a store of its own, at ITERATIONS,
  half chapter 5's 200, which is what this project's 2 cores allow. The crawl on bumps is learned by
  BUMP_LEARNERS, the trot by Hill Climbing 1. On bumps the training ground is TRAINING_BUMPS: 16 fields, a trial
  walking on the one its fresh seed picks, so a search cannot learn one field by heart. The crawl on flat ground
  is the runs of the chapter-5 grid and of the learners' store (issue 11), read to the same iteration, so every
  group has the same budget. "crawl on a step" learns to climb TRAINING_STEP, the lowest step that no gait of
  the first obstacle sweep crossed, to tell whether the limit there is the learner's or the gait space's.
- `transfer`: learned optima (`learned_optima`: each run's best held crawl, or a trot's best held policy) walked
  on flat ground and on held-out bumps (fields the searches never saw), with the claims of TERRAIN_RULES.
- `obstacle_sweep`: the highest step and bar each gait crosses, and what stops it at the next height.

- `search_falls`: the falls of the searches' own perturbations on their training ground.
- `coarse_field`: the learned optima on the held-out bumps drawn on a coarser grid, paired with the 5 cm grid's
  trials (COARSE_FIELD_RULES decides whether the cheaper ground changes results).

    python -m quadlearn run terrain      # run (or resume) into figures/studies/terrain, then measure
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions
from quadlearn.analysis.registry import Bound
from quadlearn.analysis.rescoring import finished_runs, finished_traces, optima, rescored_optima
from quadlearn.analysis.search_analysis import falls_during_search
from quadlearn.analysis.space import reachable_start
from quadlearn.experiments.config import Config, override
from quadlearn.experiments.store import CONFIG_FILE, load_grid, store_config
from quadlearn.learning.learners import LEARNERS
from quadlearn.reporting.decisions import Definition, Group, Rule, claims, mean_interval
from quadlearn.simulation.gait import FIELDS, TROT, GaitDesign
from quadlearn.simulation.kinematics import LEGS, TOE_RADIUS
from quadlearn.simulation.reach import project_along
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.terrain import Terrain, roughness
from quadlearn.simulation.trial import Simulator, fresh_seeds

BUMP_HEIGHTS = (0.05, 0.10, 0.15, 0.20, 0.25)  # [m]: 0.07 to 0.36 leg lengths
TRAINING_BUMPS = Terrain("bumps", height=0.15, variants=16, seed=0)  # 0.21 leg lengths, issue 12's target height
HELD_OUT_SEED = 1000  # evaluation fields start at this seed: none of them is a training field
_BUMPS = {"simulator.terrain": TRAINING_BUMPS}
# the trot by its own settings (and no crawl limit: a trot is no crawl), so that a config's other gait settings (its
# neutral point, its sway lead) stay
TROT_SETTINGS = {"simulator.gait.swing_order": list(TROT.swing_order), "simulator.gait.sway": TROT.sway,
                 "simulator.crawl_limit": None}
OBSTACLE_DISTANCE = 1.0  # [m] from the start to the near face
TRAINING_STEP = Terrain("step", height=0.12, distance=OBSTACLE_DISTANCE)  # 0.17 leg lengths
ON_THE_STEP = {"simulator.terrain": TRAINING_STEP}
ITERATIONS = 100  # per run: 1000 trials
GRID_BASE = {"grid.models": ["nondeterministic"], "grid.learners": ["HC1"], "search.iterations": ITERATIONS}
# Chapter 5's best two (Policy Gradient 1 does not lag Hill Climbing 1 there) and the best learner past the thesis
# (TPE: nearest Hill Climbing 1's score on both models, notebook 07).
BUMP_LEARNERS = ("HC1", "PG1", "TPE")
ROUGH_GRIDS = {  # name -> overrides of the chapter-5 config
    "crawl on bumps": GRID_BASE | _BUMPS | {"grid.learners": list(BUMP_LEARNERS)},
    "trot on flat": GRID_BASE | TROT_SETTINGS,
    "trot on bumps": GRID_BASE | TROT_SETTINGS | _BUMPS,
    "crawl on a step": GRID_BASE | ON_THE_STEP,
}
STORE_NAMES = {name: name.replace(" ", "_") for name in ROUGH_GRIDS}  # folder names under the terrain folder
FLAT_CRAWL = "crawl on flat"  # the flat-learned crawls: the chapter-5 grid's and the learners' store's runs
GROUNDS = ("flat", "bumps")  # where `transfer` walks the learned optima


def held_out(height: float, fields: int) -> Terrain:
    """Return `fields` bump fields of peak `height` that no search trained on."""
    return Terrain("bumps", height=height, variants=fields, seed=HELD_OUT_SEED)


def walk_on(config: Config, ground: Terrain, policies: np.ndarray, trials: int, rng: np.random.Generator,
            gait=None) -> dict[str, list]:
    """Return `trials` fresh trials of each policy (P, 6) on `ground`: speed [mm/s], fell, heading drift [deg],
    distance [m], per policy."""
    simulator = dataclasses.replace(config.simulator.walking(gait or config.simulator.gait), terrain=ground)
    with Simulator(simulator) as sim:
        out = sim.run(np.repeat(policies, trials, axis=0), fresh_seeds(rng, len(policies) * trials))
    return {name: getattr(out, field).reshape(len(policies), trials).tolist()
            for name, field in (("speed", "speed_mm_s"), ("fell", "fell"), ("drift", "heading_drift"),
                                ("distance", "distance"))}


@dataclass(frozen=True)
class Walks:
    """Fresh trials of one policy on one ground, one value per trial."""

    speed: list[float]  # [mm/s]
    fell: list[bool]
    drift: list[float]  # heading drift [deg]
    distance: list[float]  # [m]


@dataclass(frozen=True)
class BumpWalks(Walks):
    """A named policy's trials on bumps of one height (0: flat)."""

    policy: str
    height: float  # [m]


@dataclass(frozen=True)
class BumpSweep:
    """Named policies on flat ground and on held-out bump fields of each height (`bump_sweep`)."""

    rows: list[BumpWalks]
    fields: int
    trials: int
    seed: int


def bump_sweep(config: Config, policies: dict[str, np.ndarray], heights=BUMP_HEIGHTS, fields: int = 8,
               trials: int = 16, seed: int = 0) -> BumpSweep:
    """Return `trials` fresh trials of each named policy on flat ground and on `fields` held-out bump fields of
    each height (a trial's fresh seed picks its field)."""
    rng = np.random.default_rng(seed)
    array = np.array(list(policies.values()), dtype=float)
    grounds = {0.0: Terrain()} | {h: held_out(h, fields) for h in heights}
    rows = []
    for height, ground in grounds.items():
        walked = walk_on(config, ground, array, trials, rng)
        for k, name in enumerate(policies):
            rows.append(BumpWalks(**{key: value[k] for key, value in walked.items()}, policy=name, height=height))
    return BumpSweep(rows, fields, trials, seed)


def bump_sweep_table(data: BumpSweep) -> pd.DataFrame:
    """Return, per policy and bump height, the mean speed, its share of the same policy's flat speed, the falls
    and the mean absolute heading drift."""
    rows = []
    flat = {row.policy: np.mean(row.speed) for row in data.rows if row.height == 0.0}
    for row in data.rows:
        speed = np.array(row.speed)
        rows.append({"policy": row.policy, "bump height [m]": row.height,
                     "bump height [leg lengths]": row.height / LEG_LENGTH, "trials": len(speed),
                     "speed, mean [mm/s]": speed.mean(), "sd": speed.std(ddof=1),
                     "share of its flat speed": speed.mean() / flat[row.policy],
                     "fell (share)": np.mean(row.fell), "|heading drift|, mean [deg]": np.abs(row.drift).mean()})
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class GroundWalks(Walks):
    """A learned optimum's trials on one ground ("flat" or "bumps")."""

    group: str
    seed: int  # the run's grid seed
    ground: str


@dataclass(frozen=True)
class Transfer:
    """Learned optima (`LearnedOptima.policies`) on flat ground and on held-out bumps (`transfer`)."""

    rows: list[GroundWalks]
    policies: dict[str, dict[str, list[float]]]
    fields: int
    trials: int
    seed: int


def transfer(config: Config, learned: LearnedOptima, fields: int = 16, trials: int = 8, seed: int = 0) -> Transfer:
    """Return fresh trials of learned optima (`learned_optima`) on flat ground and on `fields` held-out bump fields of
    the training height, each group walking the gait it was learned with."""
    rng = np.random.default_rng(seed)
    rows = []
    for group, runs in learned.policies.items():
        gait = learned.designs[group]
        policies = np.array(list(runs.values()), dtype=float)
        for ground_name, ground in (("flat", Terrain()), ("bumps", held_out(TRAINING_BUMPS.height, fields))):
            walked = walk_on(config, ground, policies, trials, rng, gait)
            for k, run in enumerate(runs):
                rows.append(GroundWalks(**{key: value[k] for key, value in walked.items()}, group=group,
                                        seed=int(run), ground=ground_name))
    return Transfer(rows, learned.policies, fields, trials, seed)


COARSE_RESOLUTION = 0.2  # [m]: a coarser grid of the same bumps, which MuJoCo collides faster (benchmarks/rough_ground_throughput.py)


@dataclass(frozen=True)
class FieldPair:
    """A learned optimum's paired trials on the fine and the coarse field [mm/s]."""

    group: str
    seed: int
    fine: list[float]
    coarse: list[float]


@dataclass(frozen=True)
class CoarseField:
    """Learned optima on bump fields drawn on the 5 cm grid and on a coarser one, paired (`coarse_field`)."""

    rows: list[FieldPair]
    resolution: float  # the coarse grid's [m]
    fields: int
    trials: int
    seed: int


def coarse_field(config: Config, learned: LearnedOptima, fields: int = 16, trials: int = 8,
                 seed: int = 0) -> CoarseField:
    """Return paired trials of the learned optima (`learned_optima`) on `fields` held-out bump fields of the training
    height drawn on the 5 cm grid and on a COARSE_RESOLUTION grid: the same trial seeds (so the same fields and
    noise) on both, each group walking the gait it was learned with."""
    rng = np.random.default_rng(seed)
    fine = held_out(TRAINING_BUMPS.height, fields)
    rows = []
    for group, runs in learned.policies.items():
        policies = np.repeat(np.array(list(runs.values()), dtype=float), trials, axis=0)
        seeds = fresh_seeds(rng, len(policies))
        speeds = {}
        for name, ground in (("fine", fine), ("coarse", dataclasses.replace(fine, resolution=COARSE_RESOLUTION))):
            simulator = dataclasses.replace(config.simulator.walking(learned.designs[group]), terrain=ground)
            with Simulator(simulator) as sim:
                speeds[name] = sim.run(policies, seeds).speed_mm_s.reshape(len(runs), trials)
        rows += [FieldPair(group, int(run), speeds["fine"][k].tolist(), speeds["coarse"][k].tolist())
                 for k, run in enumerate(runs)]
    return CoarseField(rows, COARSE_RESOLUTION, fields, trials, seed)


def coarse_field_table(data: CoarseField) -> pd.DataFrame:
    """Return per learned group (and over all) the optima's mean speed on the fine and the coarse field, the mean
    paired change with its 95% bootstrap interval over the optima, and the spread of a trial's change."""
    frame = pd.DataFrame(data.rows)
    rows = []
    for group, runs in [*frame.groupby("group", sort=False), ("all optima", frame)]:
        fine, coarse = (np.array(runs[name].tolist()) for name in ("fine", "coarse"))  # (optima, trials)
        change = coarse.mean(axis=1) - fine.mean(axis=1)
        low, high = mean_interval(change)
        rows.append({"group": group, "optima": len(runs), "fine field [mm/s]": fine.mean(),
                     f"{data.resolution:g} m field [mm/s]": coarse.mean(), "change, mean [mm/s]": change.mean(),
                     "change, low": low, "change, high": high, "a trial's change, sd [mm/s]": (coarse - fine).std()})
    return pd.DataFrame(rows)


def coarse_field_claims(data: CoarseField) -> pd.DataFrame:
    """Return the claim of COARSE_FIELD_RULES (fixed before its trials) decided on `coarse_field`."""
    frame = pd.DataFrame(data.rows)
    (rule,) = COARSE_FIELD_RULES
    return claims({rule.a: frame.coarse.map(np.mean).to_numpy(), rule.b: frame.fine.map(np.mean).to_numpy()},
                  COARSE_FIELD_RULES)


def highest_lift(config: Config, policy: np.ndarray) -> np.ndarray:
    """Return `policy` with its lift height raised as far as the box and the reachable space allow (to 1/4096 of
    the way to the box's bound)."""
    policy = np.asarray(policy, dtype=float)
    raised = policy.copy()
    raised[FIELDS.index("lift_height")] = config.search.upper[FIELDS.index("lift_height")]
    with Simulator(config.simulator) as sim:
        return project_along(policy, raised[None], sim.demands, steps=4096)[0][0]


OBSTACLE_HEIGHTS = tuple(np.round(np.arange(0.04, 0.52, 0.04), 2))  # [m]: 0.06 to 0.68 leg lengths
BAR_DEPTH = 0.05  # [m]
PAST = 0.7  # [m] beyond the far face: the torso's centre this far on, its hind feet are past too
# A crossing is on time if the torso gets PAST the far face within TIME_ALLOWANCE times what the gait's own flat
# speed needs from the start to there; the trials last LONGEST_TRIAL seconds (the obstacles measurement's
# "longest"), so a slow gait that gets across later is told from one that stops.
TIME_ALLOWANCE = 2.0
LONGEST_TRIAL = 30.0  # [s]
_FRONT_LEGS = np.array([leg.startswith("front") for leg in LEGS])


def farthest_on(config: Config, policies: dict[str, list], ground: Terrain, trials: int = 8, seed: int = 0
                ) -> np.ndarray:
    """Return the policy of `policies` (by name) that walks farthest on `ground`, mean over `trials` fresh trials."""
    array = np.array(list(policies.values()), dtype=float)
    distance = np.mean(walk_on(config, ground, array, trials, np.random.default_rng(seed))["distance"], axis=1)
    return array[int(np.argmax(distance))]


def obstacle(kind: str, height: float) -> Terrain:
    """Return the sweep's obstacle of a kind ("step" or "bar") and height, OBSTACLE_DISTANCE ahead."""
    return Terrain(kind, height=height, distance=OBSTACLE_DISTANCE, depth=BAR_DEPTH)


def crossings(recording, ground: Terrain, until: np.ndarray | None = None) -> dict[str, list]:
    """Return per recorded trial on an obstacle: when the torso got PAST its far face [s] (NaN: never), and whether
    a front toe and a hind toe ever stood on its top (past its near face, higher than half its height); given each
    trial's end (`until` [s], NaN: none), only what happened up to it counts (CROSSING: while the trial keeps the
    crawl and has not fallen, `trial_ends`)."""
    counted = np.ones((len(recording.torso_position), len(recording.time)), dtype=bool) if until is None else \
        ~(recording.time[None, :] > np.asarray(until, dtype=float)[:, None])  # NaN: no end, all of it
    past = (recording.torso_position[..., 0] >= ground.far_edge + PAST) & counted
    when = np.where(past.any(axis=1), recording.time[past.argmax(axis=1)], np.nan)
    toes = recording.toe_position
    on_top = ((toes[..., 0] >= ground.distance) & (toes[..., 0] <= ground.far_edge + (0 if ground.kind == "bar"
              else np.inf)) & (toes[..., 2] >= ground.height / 2 + TOE_RADIUS) & counted[..., None]).any(axis=1)
    return {"crossing_time": when.tolist(), "front_on_top": on_top[:, _FRONT_LEGS].any(axis=1).tolist(),
            "hind_on_top": on_top[:, ~_FRONT_LEGS].any(axis=1).tolist()}


def trial_ends(out) -> np.ndarray:
    """Return when each trial of `out` (an Outcome) left the crawl or fell, whichever came first [s] (NaN: it did
    neither)."""
    return np.fmin(out.crawl_end_time, out.fall_time)


@dataclass(frozen=True)
class ObstacleTrials:
    """A named policy's trials against one obstacle (`crossings`)."""

    policy: str
    kind: str  # "step" or "bar"
    height: float  # [m]
    fell: list[bool]
    crossing_time: list[float]  # when the torso got past the far face [s] (NaN: never)
    front_on_top: list[bool]
    hind_on_top: list[bool]
    beyond_reach: float | None = None  # how far its plan asks beyond the legs' reach there [m] (None: not measured)


@dataclass(frozen=True)
class ObstacleSweep:
    """Named policies against obstacles of each kind and height (`obstacle_sweep`)."""

    rows: list[ObstacleTrials]
    policies: dict[str, list[float]]  # FIELDS' order
    flat_speed: dict[str, float]  # [mm/s]
    highest_lift: dict[str, float]  # each policy's highest reachable lift [m]
    trials: int
    seed: int
    longest_trial: float  # [s]
    time_allowance: float  # times what its flat speed needs


def obstacle_sweep(config: Config, policies: dict[str, np.ndarray], heights=OBSTACLE_HEIGHTS, trials: int = 8,
                   seed: int = 0, longest: float = LONGEST_TRIAL, kinds=("step", "bar"), while_crawling: bool = False
                   ) -> ObstacleSweep:
    """Return `trials` fresh trials of each named policy on flat ground (its speed there) and, `longest` seconds
    long, against an obstacle of each of `kinds` and height OBSTACLE_DISTANCE ahead (`crossings`, whether it fell
    and how far its plan asks beyond the legs' reach there), and each policy's highest reachable lift (the geometric
    ceiling of what it can step onto). Where `while_crawling` (CROSSING), a trial crosses only if it got past
    before it left the crawl or fell."""
    rng = np.random.default_rng(seed)
    array = np.array(list(policies.values()), dtype=float)
    flat = np.mean(walk_on(config, Terrain(), array, trials, rng)["speed"], axis=1)
    rows = []
    for kind in kinds:
        for height in heights:
            ground = obstacle(kind, float(height))
            simulator = dataclasses.replace(config.simulator, terrain=ground, duration=longest)
            with Simulator(simulator) as sim:
                out = sim.run(np.repeat(array, trials, axis=0), fresh_seeds(rng, len(array) * trials), record=True)
                beyond = sim.demands(array).reach_excess
            crossed = crossings(out.recording, ground, trial_ends(out) if while_crawling else None)
            for k, name in enumerate(policies):
                mine = slice(k * trials, (k + 1) * trials)
                rows.append(ObstacleTrials(name, kind, float(height), out.fell[mine].tolist(),
                                           **{key: values[mine] for key, values in crossed.items()},
                                           beyond_reach=float(beyond[k])))
    ceilings = {name: float(highest_lift(config, policy)[FIELDS.index("lift_height")])
                for name, policy in policies.items()}
    return ObstacleSweep(rows, {name: list(map(float, p)) for name, p in policies.items()},
                         dict(zip(policies, map(float, flat))), ceilings, trials, seed, longest, TIME_ALLOWANCE)


def crossing_outcomes(data: ObstacleSweep) -> pd.DataFrame:
    """Return `obstacle_sweep`'s rows with what became of their trials: the share that crossed on time (the torso
    PAST the far face within TIME_ALLOWANCE times what the policy's flat speed needs), crossed late (slow, not
    stopped), stopped with no front foot on the top, stopped with the front feet up and no hind foot, stopped with a
    front and a hind foot up (the body did not follow them), or fell."""
    frame = pd.DataFrame(data.rows)
    if frame.beyond_reach.isna().all():
        frame = frame.drop(columns="beyond_reach")  # a sweep made before it was measured
    allowance = {name: data.time_allowance * (OBSTACLE_DISTANCE + PAST) / (speed / 1000.0)
                 for name, speed in data.flat_speed.items()}  # [s] (the bar's 5 cm depth left out)
    frame["allowed"] = frame.policy.map(allowance)
    times = frame.crossing_time.map(lambda t: np.array(t, dtype=float))
    on_time = [t <= allowed for t, allowed in zip(times, frame.allowed)]  # NaN (never) compares False
    frame["crossed"] = [np.mean(ok) for ok in on_time]
    frame["late"] = [np.mean(np.isfinite(t) & ~ok) for t, ok in zip(times, on_time)]
    fell, front, hind = (frame[name].map(lambda v: np.array(v, dtype=bool)) for name in ("fell", "front_on_top",
                                                                                         "hind_on_top"))
    never = [~np.isfinite(t) for t in times]
    frame["no front foot up"] = [np.mean(n & ~f & ~down) for n, f, down in zip(never, front, fell)]
    frame["no hind foot up"] = [np.mean(n & f & ~h & ~down) for n, f, h, down in zip(never, front, hind, fell)]
    frame["feet up, stopped"] = [np.mean(n & f & h & ~down) for n, f, h, down in zip(never, front, hind, fell)]
    frame["fell share"] = [np.mean(n & down) for n, down in zip(never, fell)]
    return frame


def highest_crossed(runs: pd.DataFrame) -> float:
    """Return the highest obstacle [m] that at least half of its trials crossed on time, of one policy's and kind's
    `crossing_outcomes` rows (0 where none did)."""
    passed = runs[runs.crossed >= 0.5]
    return float(passed.height.max()) if len(passed) else 0.0


def obstacle_table(data: ObstacleSweep) -> pd.DataFrame:
    """Return, per policy and obstacle, the highest height at least half its trials crossed on time (in metres and
    leg lengths, beside the thesis's goal of 2/3 of a leg length, our target of 1/3 and the policy's highest
    reachable lift), and at the next height what became of its trials (`crossing_outcomes`) and how far its plan
    asks beyond the legs' reach there (where the sweep measured it)."""
    rows = []
    for (policy, kind), runs in crossing_outcomes(data).groupby(["policy", "kind"], sort=False):
        runs = runs.sort_values("height")
        best = highest_crossed(runs)
        above = runs[runs.height > best].head(1)
        following = above.iloc[0] if len(above) else {}
        row = {"policy": policy, "obstacle": kind, "flat speed [mm/s]": data.flat_speed[policy],
               "time allowed [s]": runs.allowed.iloc[0], "highest crossed [m]": best,
               "highest crossed [leg lengths]": best / LEG_LENGTH, "thesis goal [leg lengths]": 2 / 3,
               "our target [leg lengths]": 1 / 3,
               "lift height [m]": data.policies[policy][FIELDS.index("lift_height")],
               "highest reachable lift [m]": data.highest_lift[policy],
               "next height [m]": following.get("height", np.nan),
               "next: crossed late (share)": following.get("late", np.nan),
               "next: stopped, no front foot up (share)": following.get("no front foot up", np.nan),
               "next: stopped, front feet up, no hind foot (share)": following.get("no hind foot up", np.nan),
               "next: stopped, front and hind feet up (share)": following.get("feet up, stopped", np.nan),
               "next: fell (share)": following.get("fell share", np.nan)}
        if "beyond_reach" in runs:
            row["next: beyond reach [mm]"] = 1000 * following.get("beyond_reach", np.nan)
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class LearnedOptima:
    """Each finished run's optimum by group ("<gait> on <ground>, <learner>") and seed, and each group's gait."""

    policies: dict[str, dict[str, list[float]]]  # FIELDS' order
    designs: dict[str, GaitDesign]


def learned_optima(flat_stores: list[str | Path], stores: dict[str, Path], fresh_trials: int, seed: int = 0,
                   naming=None, seeds=None) -> LearnedOptima:
    """Return each finished run's optimum by group ("<gait> on <ground>, <learner>") and seed ("policies"), and the
    gait design each group walks ("designs"): chapter 5's rule (its best held crawl, re-scored on its own training
    ground; a gait that swings two legs at once, its best held policy, as it has two feet up by design).
    "crawl on flat, <learner>" is that learner's nondeterministic runs from the first of
    `flat_stores` (the chapter-5 grid, then the learners' store; a missing one is skipped) that has them, for each
    of BUMP_LEARNERS, read to the rough-ground grids' iteration count (ITERATIONS
    where none exists yet), of `seeds` only if given (the rough-ground grids' own). `naming(grid, learner)` names the
    groups (default `group_name`)."""
    naming = naming or group_name
    rng = np.random.default_rng(seed)
    budget = min((store_config(path).search.iterations for path in stores.values()), default=ITERATIONS)
    sources, taken = [], set()
    for path in flat_stores:
        if not (Path(path) / CONFIG_FILE).exists():
            continue
        flat = load_grid(path, budget)
        flat = flat[(flat.model == "nondeterministic") & flat.algorithm.isin(set(BUMP_LEARNERS) - taken)
                    & (seeds is None or flat.seed.isin(seeds))]
        flat = flat[flat.groupby(["algorithm", "seed"]).iteration.transform("max") == budget]  # got that far
        taken |= set(flat.algorithm)
        sources.append((FLAT_CRAWL, store_config(path), flat))
    sources += [(name, store_config(path), finished_runs(path)) for name, path in stores.items()]
    learned, designs = {}, {}
    for name, config, grid in sources:
        if grid.empty:
            continue
        gait = config.simulator.gait
        with Simulator(config.simulator) as sim:
            chosen = rescored_optima(sim, grid, fresh_seeds(rng, fresh_trials))
        for row in optima(grid, chosen).itertuples():
            learned.setdefault(naming(name, row.algorithm), {})[str(row.seed)] = [getattr(row, f) for f in FIELDS]
            designs[naming(name, row.algorithm)] = gait
    return LearnedOptima(learned, designs)


def group_name(grid: str, learner: str) -> str:
    """Return the name of a learned group: the rough-ground grid (or FLAT_CRAWL) and its learner."""
    if grid != FLAT_CRAWL and grid not in ROUGH_GRIDS or learner not in LEARNERS:
        raise ValueError(f"no learned group {grid!r}, {learner!r}; the grids are {[FLAT_CRAWL, *ROUGH_GRIDS]}")
    return f"{grid}, {learner}"


def group(grid: str, learner: str, walked: str, measure: str = "speed") -> Group:
    """Return the claim group of a learned group's optima walked on `walked` (GROUNDS), by what each seed gives:
    "speed" (the mean over its trials) or "falls" (the share that fell)."""
    if walked not in GROUNDS or measure not in ("speed", "falls"):
        raise ValueError(f"a terrain group walks on {list(GROUNDS)} and measures 'speed' or 'falls', got "
                         f"{walked!r}, {measure!r}")
    label = f"{group_name(grid, learner)}/{walked}" + (" falls" if measure == "falls" else "")
    return Group("terrain", learner, "nondeterministic", variant=f"{grid}/{walked}", measure=measure, label=label)


def best_run(data: Transfer, group: str, ground: str) -> np.ndarray:
    """Return the optimum of `group` whose mean speed on `ground` ("flat" or "bumps") was highest in `transfer`."""
    rows = [row for row in data.rows if row.group == group and row.ground == ground]
    if not rows:
        raise ValueError(f"no runs of {group!r} on {ground!r}; the groups are {sorted(data.policies)}")
    best = max(rows, key=lambda row: np.mean(row.speed))
    return np.array(data.policies[group][str(best.seed)])


def learned_parameters_table(data: LearnedOptima) -> pd.DataFrame:
    """Return, per group, the mean and sd over runs of each optimum parameter: what learning on bumps changes."""
    rows = []
    for group, runs in data.policies.items():
        policies = np.array(list(runs.values()))
        rows.append({"group": group, "runs": len(policies), **dict(zip(FIELDS, policies.mean(axis=0))),
                     **{f"{name} sd": value for name, value in zip(FIELDS, policies.std(axis=0, ddof=1))}})
    return pd.DataFrame(rows)


def transfer_table(data: Transfer) -> pd.DataFrame:
    """Return, per group, each run's optimum on flat ground and on held-out bumps: speeds (mean over runs of the
    mean over trials, with 95% bootstrap intervals), the share kept on bumps, and the falls."""
    frame = pd.DataFrame(data.rows)
    frame["mean speed"] = frame.speed.map(np.mean)
    frame["fell share"] = frame.fell.map(np.mean)
    rows = []
    for group, runs in frame.groupby("group", sort=False):
        row = {"group": group, "runs": runs.seed.nunique()}
        for ground in ("flat", "bumps"):
            speeds = runs[runs.ground == ground].sort_values("seed")["mean speed"].to_numpy()
            low, high = mean_interval(speeds)
            row |= {f"{ground}, mean [mm/s]": speeds.mean(), f"{ground}, low": low, f"{ground}, high": high,
                    f"{ground}: fell (share)": runs[runs.ground == ground]["fell share"].mean()}
        row["kept on bumps (share of flat)"] = row["bumps, mean [mm/s]"] / row["flat, mean [mm/s]"]
        rows.append(row)
    return pd.DataFrame(rows)


def transfer_groups(data: Transfer) -> dict[Group, np.ndarray]:
    """Return per-seed values of `transfer`'s runs by TERRAIN_RULES's groups: the mean speed and the share of
    trials that fell, per learned group and ground walked."""
    frame = pd.DataFrame(data.rows).sort_values("seed")
    names = {group_name(grid, learner): (grid, learner) for grid in (FLAT_CRAWL, *ROUGH_GRIDS) for learner in LEARNERS}
    groups = {}
    for (name, ground), runs in frame.groupby(["group", "ground"], sort=False):
        groups[group(*names[name], ground)] = runs.speed.map(np.mean).to_numpy()
        groups[group(*names[name], ground, "falls")] = runs.fell.map(np.mean).to_numpy()
    return groups


def transfer_falls(data: Transfer) -> dict[Group, tuple[int, int]]:
    """Return, per "falls" group of `transfer`'s runs, the trials that fell and the trials walked (what a fall claim
    reads, definitions.FALL_CLAIMS)."""
    frame = pd.DataFrame(data.rows)
    names = {group_name(grid, learner): (grid, learner) for grid in (FLAT_CRAWL, *ROUGH_GRIDS) for learner in LEARNERS}
    return {group(*names[name], ground, "falls"): (int(runs.fell.map(sum).sum()), int(runs.fell.map(len).sum()))
            for (name, ground), runs in frame.groupby(["group", "ground"], sort=False)}


def terrain_claims(data: Transfer, fall_share: float = 0.0) -> pd.DataFrame:
    """Return the claims of TERRAIN_RULES (fixed before the runs) decided on `transfer`'s runs; a fall claim only
    where one of its groups fell at least `fall_share` of its trials (definitions.FALL_CLAIMS)."""
    return claims(transfer_groups(data), TERRAIN_RULES, transfer_falls(data), fall_share)


def search_falls(stores: dict[str, Path]) -> dict:
    """Return, per finished run of the rough-ground grids, its perturbations scored, the shares that fell and that
    the crawl limit cut short, and the iterations with a fall (`search_analysis.falls_during_search` of that run)."""
    rows = []
    for name, path in stores.items():
        for cell, trace in finished_traces(path).items():
            row = falls_during_search({cell: trace}).iloc[0].to_dict()
            rows.append({"grid": name, "seed": int(cell[2]), **row})
    return {"rows": rows}


def search_falls_table(data: dict) -> pd.DataFrame:
    """Return, per rough-ground grid and learner, the perturbations its runs scored and the shares that fell and that
    the crawl limit cut short (NaN where a run did not record it)."""
    frame = pd.DataFrame(data["rows"])
    if frame.empty:
        return pd.DataFrame(columns=["grid", "algorithm", "runs", "perturbations", "fell (share)", "cut short (share)"])
    for share in ("fell", "cut short"):
        frame[share] = frame[f"{share} (share)"] * frame.perturbations
    table = frame.groupby(["grid", "algorithm"], sort=False).agg(
        runs=("seed", "size"), perturbations=("perturbations", "sum"), fell=("fell", "sum"),
        cut=("cut short", lambda values: values.sum(skipna=False)),
        iterations_with_a_fall=("iterations with a fall", "sum")).reset_index()
    table["fell (share)"], table["cut short (share)"] = table.fell / table.perturbations, table.cut / table.perturbations
    return table.drop(columns=["fell", "cut"]).rename(columns={"iterations_with_a_fall": "iterations with a fall"})


def roughness_table(grounds: dict[str, dict]) -> pd.DataFrame:
    """Return, per named ground (its Terrain's settings), how rough it is along the path
    (`quadlearn.simulation.terrain.roughness`, the mean over its variants): RMS height, slopes and dominant
    wavelength, beside its peak height."""
    rows = []
    for name, settings in grounds.items():
        ground = Terrain(**settings)
        per_variant = pd.DataFrame([roughness(ground.variant(k)) for k in range(ground.variants)])
        rows.append({"ground": name, "kind": ground.kind, "peak height [m]": ground.height,
                     "variants": ground.variants, **per_variant.mean().to_dict()})
    return pd.DataFrame(rows)


# Issue 12's rules, fixed here before the rough-ground grids they judge (this module:
# Hill Climbing 1 learning the crawl and the diagonal trot on flat ground and on 15 cm bumps, 10 seeds each of
# ITERATIONS iterations (every group read to that budget), the
# nondeterministic model; the crawl on flat ground is the chapter-5 grid's). Measure "speed": each run's optimum
# walked on the named ground (flat, or held-out bump fields), the mean over its fresh trials; "falls": the share
# of those trials that fell. Groups "<gait> on <ground learned on>, <learner>/<ground walked>".
# The rules of Policy Gradient 1 and TPE on bumps (BUMP_LEARNERS) were added before their runs,
# after Hill Climbing 1's; their flat crawls are the chapter-5 grid's and the learners' store's. TPE has Hill
# Climbing 1's trials; Policy Gradient 1, as in chapter 5, its iterations (three evaluations per policy: about
# three times the trials).
TERRAIN_RULES = (
    Rule("The trot is faster than the crawl on flat ground (Hill Climbing 1, equal budgets)", "greater",
         group("trot on flat", "HC1", "flat"), group(FLAT_CRAWL, "HC1", "flat"), "speed",
         thesis="the trot's rationale: speed"),
    Rule("On bumps the crawl is faster than the trot (each learned there)", "greater",
         group("crawl on bumps", "HC1", "bumps"), group("trot on bumps", "HC1", "bumps"), "speed",
         thesis="the crawl's rationale: three feet down on rough ground"),
    Rule("On bumps the trot falls more than the crawl (each learned there)", "greater",
         group("trot on bumps", "HC1", "bumps", "falls"), group("crawl on bumps", "HC1", "bumps", "falls"), "falls",
         thesis="the crawl's rationale: balance"),
    *(Rule(f"Learning on bumps pays on bumps ({name}, against the flat-learned crawl)", "greater",
           group("crawl on bumps", learner, "bumps"), group(FLAT_CRAWL, learner, "bumps"), "speed",
           thesis="future work (chapter 6)")
      for learner, name in (("HC1", "Hill Climbing 1"), ("PG1", "Policy Gradient 1"), ("TPE", "TPE"))),
    Rule("On bumps Hill Climbing 1 beats Policy Gradient 1 (each learned there)", "greater",
         group("crawl on bumps", "HC1", "bumps"), group("crawl on bumps", "PG1", "bumps"), "speed",
         thesis="chapter 5's claim, where perturbations may fall"),
    Rule("On bumps TPE beats Hill Climbing 1 (each learned there)", "greater", group("crawl on bumps", "TPE", "bumps"),
         group("crawl on bumps", "HC1", "bumps"), "speed", thesis="past the thesis"),
)


# Issue 21's rule for a cheaper ground, fixed before its trials: every learned optimum's mean speed on held-out
# 15 cm bumps, paired by optimum (the same trial seeds on both fields); equivalent within the usual share of the
# fine field's speed.
COARSE_FIELD_RULES = (
    Rule(f"A {COARSE_RESOLUTION:g} m grid of the bumps gives the learned optima the 5 cm grid's speeds (paired)",
         "equivalent", Group("terrain", "all", "nondeterministic", variant="coarse field", measure="speed",
                             label=f"learned optima on the {COARSE_RESOLUTION:g} m field"),
         Group("terrain", "all", "nondeterministic", variant="fine field", measure="speed",
               label="learned optima on the 5 cm field"), "speed", paired=True,
         thesis="issue 21: cheaper rough ground only where results do not change"),
)

# What decides the terrain verdicts beside the rules, in the crawl with margin (issue 44; definitions.py's kind).
CROSSING = Definition(
    "crossing", "an optimum crosses an obstacle where at least half its trials carry the torso's centre PAST beyond "
                "the obstacle's far face within TIME_ALLOWANCE times the time its own flat-ground speed (its "
                "re-scored mean) takes to get there, the trial at most LONGEST_TRIAL long, counting only while the "
                "trial keeps the crawl and has not fallen; 'highest step' is the highest of OBSTACLE_HEIGHTS it "
                "crosses", (("PAST", PAST), ("TIME_ALLOWANCE", TIME_ALLOWANCE), ("LONGEST_TRIAL", LONGEST_TRIAL),
                            ("OBSTACLE_HEIGHTS", OBSTACLE_HEIGHTS)))
HELD_OUT_GROUND = Definition(
    "rough ground", "learned optima are walked on held-out bump fields (seeds from HELD_OUT_SEED, none a training "
                    "field; the training fields are TRAINING_BUMPS); 'speed' is the mean over an optimum's fresh "
                    "trials on the ground named, 'falls' the share of them that fell; 'equal budgets': the "
                    "flat-learned crawls are read at the rough grids' iteration count; the coarse field is the same "
                    "bumps on a COARSE_RESOLUTION grid", (("HELD_OUT_SEED", HELD_OUT_SEED),
                                                         ("TRAINING_BUMPS", repr(TRAINING_BUMPS)),
                                                         ("COARSE_RESOLUTION", COARSE_RESOLUTION)))


# In the crawl with margin (issue 44): the same comparisons, their sources as the thesis gives them (ours said), the
# trot's falls against the crawl's by an absolute margin (a percentage point: the crawl may not fall at all), and
# "falls" counting falls only (definitions.FALL), decided where they happen (definitions.FALL_CLAIMS).
_SOURCES = {
    "The trot is faster": "section 4.1.1: 'a gait designed for speed can use diagonal legs synchronously'; in the "
                          "crawl's box (its cycle rate to 1.6 Hz)",
    "On bumps the crawl is faster": "ours: the thesis's crawl is for stability, 'as opposed to a gait designed for "
                                    "speed' (section 4.1.1)",
    "On bumps the trot falls more": "section 4.1.1: the single-step walk keeps its balance over uneven terrain, "
                                    "three legs always down",
    "Learning on bumps pays": "chapter 1: 'reinforcement learning can be used to ... optimize a robot's controller "
                              "for a specific terrain'"}


def _as_said(rule: Rule) -> Rule:
    source = next((text for start, text in _SOURCES.items() if rule.claim.startswith(start)), rule.thesis)
    falls = rule.claim.startswith("On bumps the trot falls more")
    return dataclasses.replace(rule, thesis=source, **({"margin": 0.01} if falls else {}))


UNDER_MARGIN = (tuple(map(_as_said, TERRAIN_RULES)) + COARSE_FIELD_RULES,
                (*definitions.SIMULATION, definitions.HELD_OPTIMUM, HELD_OUT_GROUND, CROSSING, definitions.FALL_CLAIMS))


def grids(config: Config) -> dict[str, tuple[Config, ...]]:
    return {STORE_NAMES[name]: (from_a_reachable_start(override(config, changes)),)
            for name, changes in ROUGH_GRIDS.items()}


def from_a_reachable_start(config: Config) -> Config:
    """Return `config` searching from its start with the shoulder moved as far as its gait's space needs
    (`space.reachable_start`: the trot, swinging two legs at once, reaches less of the crawl's start)."""
    start = reachable_start(config.simulator, tuple(config.search.start))
    return override(config, {"search.start": list(start)})


def rough_stores(stores: dict[str, Path]) -> dict[str, Path]:
    """Return the rough-ground grids' stores among the terrain study's existing `stores`, by grid name."""
    return {name: stores[STORE_NAMES[name]] for name in ROUGH_GRIDS if STORE_NAMES[name] in stores}


def measure_optima(study: Bound, fresh_trials: int, seed: int) -> LearnedOptima:
    flat = [study.other("chapter5").store(), study.other("learners").store()]
    return learned_optima(flat, rough_stores(study.stores()), fresh_trials, seed, seeds=study.config.grid.seeds)


def measure_transfer(study: Bound, fields: int, trials: int, seed: int) -> Transfer:
    return transfer(study.config, study.load("optima"), fields, trials, seed)


def named_gaits(config: Config, walked: Transfer) -> dict[str, np.ndarray]:
    """Return the gaits the bump and obstacle sweeps walk: the start, and the best flat and bumps optima of HC1."""
    gaits = {"start": np.array(config.search.start), "flat optimum (HC1)": best_run(walked, group_name(FLAT_CRAWL, "HC1"),
                                                                                    "flat")}
    if group_name("crawl on bumps", "HC1") in walked.policies:
        gaits["bumps optimum (HC1)"] = best_run(walked, group_name("crawl on bumps", "HC1"), "bumps")
    return gaits


def measure_coarse_field(study: Bound, fields: int, trials: int, seed: int) -> CoarseField:
    return coarse_field(study.config, study.load("optima"), fields, trials, seed)


def measure_bump_sweep(study: Bound, fields: int, trials: int, seed: int) -> BumpSweep:
    gaits = named_gaits(study.config, study.load("transfer"))
    return bump_sweep(study.config, gaits, fields=fields, trials=trials, seed=seed)


def measure_obstacles(study: Bound, trials: int, seed: int, longest: float) -> ObstacleSweep:
    config = study.config
    gaits = named_gaits(config, study.load("transfer"))
    climbers = gaits | {f"{name}, highest reachable lift": highest_lift(config, gaits[name])
                        for name in ("start", "flat optimum (HC1)")}
    on_step = study.load("optima").policies.get(group_name("crawl on a step", "HC1"))
    if on_step:
        climbers["step optimum (HC1)"] = farthest_on(config, on_step, TRAINING_STEP, trials, seed)
    return obstacle_sweep(config, climbers, trials=trials, seed=seed, longest=longest,
                          while_crawling=study.defines(CROSSING))
