"""Fresh trials outside a search's budget, shared by the studies' measurements: each run's optimum re-scored
(`rescored_optima`), the learning curves re-scored (`rescore_curves`) and other stores' best policies
(`store_trials`). A study's measurements call these once, when its runs finish, and save what they return
beside its stores (quadlearn.analysis.registry); tables read the saved data.

Every policy re-scored in one call is walked on the same trial seeds (common random numbers): the runs' optima
share their fresh trials' noise, and so do a curve's sampled policies, so comparisons between runs that share a
grid seed can be paired (quadlearn.reporting.decisions).

Learning curves use one estimator for every learner: the search's current policy, re-scored on fresh trials,
against the trials the search itself simulated. A search's own held score is not comparable across learners
(hill climbing holds the maximum of noisy scores, policy gradient a mean of repeats, the deterministic model a
fixed scenario); here every sampled iteration's current policy gets `trials` fresh nondeterministic trials, and
the x axis is the cumulative count of simulations the search ran (memo-table answers and record-only
measurements excluded).
"""

from __future__ import annotations

import dataclasses
import zlib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments.keys import RunKey
from quadlearn.experiments.store import Cell, load_grid, load_traces, store_config
from quadlearn.learning.learners import learner
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import SearchTrace
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.reach import REACH_TOLERANCE
from quadlearn.simulation.trial import CRAWL_SHARE, Simulator, SimulatorConfig, fresh_seeds

# A single-step crawl keeps three feet on the ground: a policy the chapter calls a run's optimum must have two or
# more feet up less than this share of the time in its re-scoring trials (`rescored_optima` applies it).
CRAWL_LIMIT = CRAWL_SHARE


def run_key(row) -> str:
    """Return how measurements name a `load_grid` row's run: its RunKey's text, "<learner>/<model>/<seed>"."""
    return str(RunKey(row.algorithm, row.model, int(row.seed)))


def _by_run(grid: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Return the grid's runs by run key "<learner>/<model>/<seed>", each indexed by iteration."""
    return {str(RunKey(a, m, int(s))): run.set_axis(run.iteration.to_numpy(), axis=0)
            for (a, m, s), run in grid.groupby(["algorithm", "model", "seed"])}


def _ranked(run: pd.DataFrame) -> list[int]:
    """Return a run's iterations in descending held score, one per distinct policy: the first iteration at its
    highest held score (a policy held again on the nondeterministic model carries a new score), so the first is the
    run's best held policy, the one behind its best score."""
    best_first = run.sort_values(["score", "iteration"], ascending=[False, True])
    return best_first.drop_duplicates(list(FIELDS)).iteration.tolist()


@dataclass(frozen=True)
class RunTrials:
    """Fresh trials of one policy per run, by run key "<learner>/<model>/<seed>", one value per trial."""

    optimum_iteration: dict[str, int]  # the iteration whose held policy was walked
    reevaluated: dict[str, list[float]]  # speed [mm/s]
    two_feet_up: dict[str, list[float]]  # share of the trial with two or more feet up
    fell: dict[str, list[bool]]
    saturated: dict[str, list[float]]  # share of control samples clipped to the actuators' range
    tracking_rms_mm: dict[str, list[float]]  # the toes' RMS distance from their targets [mm]
    tracking_max_mm: dict[str, list[float]]  # and its largest [mm]
    least_foot_rise: dict[str, list[float]]  # the lowest rise of any foot in its own swing [m]
    trial_seeds: dict[str, list[int]]  # the trials' seeds, so a reader can simulate any of them again
    # whether each trial kept the crawl to its end or its fall (Outcome.crawled; None: a record made before it)
    crawled: dict[str, list[bool]] | None = dataclasses.field(default=None, kw_only=True)


@dataclass(frozen=True)
class PassedOver:
    """A held policy that `rescored_optima` passed over: not a crawl on the fresh trials."""

    iteration: int
    two_feet_up: float  # mean share of its trials with two or more feet up


@dataclass(frozen=True)
class Optima(RunTrials):
    """Every run's optimum (its best held policy that is a crawl) on fresh trials, and the held policies passed over
    on the way (by run key)."""

    not_a_crawl: dict[str, list[PassedOver]]


# What a re-scoring keeps of each trial: its RunTrials field -> the Outcome field.
RECORDED = {"reevaluated": "speed_mm_s", "two_feet_up": "airborne_fraction", "fell": "fell", "saturated": "saturated",
            "tracking_rms_mm": "tracking_rms_mm", "tracking_max_mm": "tracking_max_mm",
            "least_foot_rise": "least_foot_rise", "crawled": "crawled"}


def run_fields(trials: RunTrials) -> dict:
    """Return a RunTrials record's own fields (of a record that extends it, as `Optima` does), for a larger record."""
    return {f.name: getattr(trials, f.name) for f in fields(RunTrials)}


def _record(per_run: dict, key: str, out, part: slice, seeds: np.ndarray) -> None:
    """Keep trials `part` of `out` (and their seeds) as run `key`'s, in every RECORDED field of `per_run`."""
    for name, source in RECORDED.items():
        per_run.setdefault(name, {})[key] = getattr(out, source)[part].tolist()
    per_run.setdefault("trial_seeds", {})[key] = seeds[part].tolist()


def optimum_crawl_limit(config: SimulatorConfig) -> float:
    """Return the share of time with two or more feet up from which `rescored_optima` passes a held policy over, for
    runs of this simulator config: none (inf) where the trials keep the crawl themselves (`crawl_limit` set: the
    search's own score is the crawl's, so a run's optimum is its best held policy, the thesis's definition) or the
    gait swings legs together (a trot is no crawl); else CRAWL_LIMIT, the rule of the searches run before it."""
    return np.inf if config.crawl_limit is not None or not config.gait.single_step else CRAWL_LIMIT


def rescored_optima(sim: Simulator, grid: pd.DataFrame, seeds: np.ndarray, crawl_limit: float | None = None) -> Optima:
    """Return every run's optimum and its fresh trials, one on each of `seeds` (the same for every run): its best
    held policy that is a crawl, found by re-scoring held policies in descending held score until one has two or
    more feet up less than `crawl_limit` of the time (None: `optimum_crawl_limit` of the simulator's config; a run
    with none keeps its last; a limit above 1 takes the best held policy of any gait).

    A run still looking re-scores its next ranks in one batch, twice as many each round (1, 2, 4, ...): the choice
    is the one rank by rank would make (a policy's trials do not depend on its batch), in a few rollout calls."""
    crawl_limit = optimum_crawl_limit(sim.config) if crawl_limit is None else crawl_limit
    runs = _by_run(grid)
    ranked = {key: _ranked(run) for key, run in runs.items()}
    chosen, passed_over = {}, {}
    per_run = {name: {} for name in (*RECORDED, "trial_seeds")}
    common, trials = np.asarray(seeds), len(seeds)  # every run's optimum is walked on these seeds
    walked, block = dict.fromkeys(runs, 0), 1
    while pending := [key for key in runs if key not in chosen]:
        batch = [(key, iteration) for key in pending for iteration in ranked[key][walked[key]:walked[key] + block]]
        policies = np.array([runs[key].loc[iteration, list(FIELDS)].to_numpy(float) for key, iteration in batch])
        seeds = np.tile(common, len(batch))
        out = sim.run(np.repeat(policies, trials, axis=0), seeds)
        for k, (key, iteration) in enumerate(batch):
            if key in chosen:
                continue  # a better-ranked policy of this run in the same batch is its crawl
            part = slice(k * trials, (k + 1) * trials)
            up = out.airborne_fraction[part]
            if up.mean() < crawl_limit or iteration == ranked[key][-1]:
                chosen[key] = iteration
                _record(per_run, key, out, part, seeds)
            else:
                passed_over.setdefault(key, []).append(PassedOver(int(iteration), float(up.mean())))
        for key in pending:
            walked[key] += block
        block *= 2
    return Optima(optimum_iteration=chosen, not_a_crawl=passed_over, **per_run)


def rescored_policies(sim: Simulator, policies: dict[str, tuple[int, np.ndarray]], seeds: np.ndarray) -> Optima:
    """Return each run's reported policy (by run key: the iteration it is reported at and the policy, as
    `Learner.reports` gives them) on fresh trials, one on each of `seeds` (the same for every run), as
    `rescored_optima`'s record with nothing passed over."""
    keys, common = list(policies), np.asarray(seeds)
    trials = len(common)
    seeds = np.tile(common, len(keys))
    out = sim.run(np.repeat(np.array([policies[key][1] for key in keys], dtype=float), trials, axis=0), seeds)
    per_run = {name: {} for name in (*RECORDED, "trial_seeds")}
    for k, key in enumerate(keys):
        _record(per_run, key, out, slice(k * trials, (k + 1) * trials), seeds)
    return Optima(optimum_iteration={key: int(policies[key][0]) for key in keys}, not_a_crawl={}, **per_run)


def best_held_rescored(sim: Simulator, grid: pd.DataFrame, seeds: dict[str, list[int]]) -> RunTrials:
    """Return every run's best held policy, crawl or not (the first that `rescored_optima` considers), re-scored on
    that run's `seeds` (by run key, as a `rescored_optima` result records them, so the two pair trial by trial)."""
    runs = _by_run(grid)
    best = {key: _ranked(run)[0] for key, run in runs.items()}
    keys, trials = list(runs), len(seeds[next(iter(runs))])
    policies = np.array([runs[key].loc[best[key], list(FIELDS)].to_numpy(float) for key in keys])
    flat = np.concatenate([np.asarray(seeds[key]) for key in keys])
    out = sim.run(np.repeat(policies, trials, axis=0), flat)
    per_run = {}
    for k, key in enumerate(keys):
        _record(per_run, key, out, slice(k * trials, (k + 1) * trials), flat)
    return RunTrials(optimum_iteration={key: int(iteration) for key, iteration in best.items()}, **per_run)


def finished_runs(store: str | Path, seeds=None) -> pd.DataFrame:
    """Return the `load_grid` table of the store's runs that reached its config's iteration count (of `seeds` only,
    if given: another study's runs compared at the seeds they share)."""
    grid = load_grid(store)
    last = grid.groupby(["algorithm", "model", "seed"]).iteration.transform("max")
    return grid[(last == store_config(store).search.iterations) & (seeds is None or grid.seed.isin(seeds))]


@dataclass(frozen=True)
class StoreTrials:
    """Fresh trials of the optima of other stores' runs."""

    scores: dict[str, dict[str, dict[str, list[float]]]]  # speed [mm/s] by store name, learner and seed


def store_trials(stores: dict[str, str | Path], trials: int, seed: int) -> StoreTrials:
    """Return, for each store (name -> path), learner and seed, `trials` fresh trials [mm/s] of every finished run's
    optimum by chapter 5's rule (`rescored_optima`: its best held policy that is a crawl), on the store's own
    simulator settings. Each store draws its trial seeds from a stream of its own (`seed` and its name), so adding
    a store changes no other's trials, and walks every optimum on them."""
    result = {}
    for name, store in stores.items():
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        grid = finished_runs(store)
        if grid.empty:
            continue
        with Simulator(store_config(store).simulator) as sim:
            chosen = rescored_optima(sim, grid, fresh_seeds(rng, trials))
        for key, values in chosen.reevaluated.items():
            run = RunKey.parse(key)
            result.setdefault(name, {}).setdefault(run.learner, {})[str(run.seed)] = values
    return StoreTrials(result)


def finished_traces(store: str | Path, seeds=None) -> dict:
    """Return the traces of the store's runs that reached its config's iteration count (of `seeds` only, if
    given)."""
    iterations = store_config(store).search.iterations
    return {cell: trace for cell, trace in load_traces(store).items()
            if trace.iterations == iterations and (seeds is None or cell[2] in seeds)}


def sampled_iterations(iterations: int, every: int) -> list[int]:
    """Return the iterations a curve re-scores: 0, every, 2 every, ... and always the last."""
    return sorted({*range(0, iterations + 1, every), iterations})


@dataclass(frozen=True)
class Curve:
    """One run's learning curve: its held policy at sampled iterations, re-scored on fresh trials."""

    iterations: list[int]
    trials_simulated: list[int]  # by the search, up to each sampled iteration
    scores: list[list[float]]  # speed [mm/s], per sampled iteration one value per fresh trial


@dataclass(frozen=True)
class Curves:
    """Every run's re-scored learning curve, by run key "<learner>/<model>/<seed>"."""

    curves: dict[str, Curve]
    trials: int  # fresh trials per sampled iteration
    every: int  # iterations between samples (the last always sampled)
    seed: int


def rescore_curves(config: SimulatorConfig, traces: dict[Cell, SearchTrace], every: int, trials: int,
                   seed: int = 0, reported: bool = False) -> Curves:
    """Return, per cell, the sampled iterations, the search's trials simulated by then, and `trials` fresh
    scores [mm/s] of the policy it held there, or where `reported` of the policy its learner reports from the
    iterations up to there (`Learner.reports`; all cells' trials in one batched run, every policy on the same
    `trials` seeds)."""
    common = fresh_seeds(np.random.default_rng(seed), trials)
    plan, policies = [], []
    with Simulator(config) as sim:
        space = FunctionModel(lambda x: np.zeros(len(x)), demands=sim.demands)  # the space a CMA-ES run drew in
        for cell, trace in traces.items():
            its = sampled_iterations(trace.iterations, every)
            spent = np.cumsum(trace.new_trials)
            plan.append((cell, its, [int(spent[i]) for i in its]))
            sampled = [learner(cell[0]).reports(trace, space, i)[1] if reported else trace.policies[i] for i in its]
            policies += [policy for policy in sampled for _ in range(trials)]
        scores = sim.run(np.array(policies), np.tile(common, len(policies) // trials)).speed_mm_s
    scores = scores.reshape(-1, trials)
    curves, row = {}, 0
    for cell, its, spent in plan:
        curves[str(RunKey(*cell))] = Curve(its, spent, scores[row:row + len(its)].tolist())
        row += len(its)
    return Curves(curves, trials, every, seed)


def best_policy(table: pd.DataFrame, **where) -> tuple[GaitParams, pd.Series]:
    """Return the policy with the highest held score in a `load_grid` table (optionally filtered, e.g.
    algorithm="HC1", model="deterministic") and its row."""
    for column, value in where.items():
        table = table[table[column] == value]
    if table.empty:
        raise ValueError(f"no rows match {where}")
    row = table.loc[table.score.idxmax()]
    return GaitParams(*row[list(FIELDS)].astype(float).tolist()), row


def optima(grid: pd.DataFrame, trials: RunTrials) -> pd.DataFrame:
    """Return one row per run: its optimum, the held policy `trials` walked (`rescored_optima`'s choice)."""
    chosen = trials.optimum_iteration
    keys = pd.Series([str(RunKey(*run)) for run in zip(grid.algorithm, grid.model, grid.seed)], dtype=object)
    rows = grid[grid.iteration.to_numpy() == keys.map(chosen).to_numpy()]
    return rows.sort_values(["algorithm", "model", "seed"]).reset_index(drop=True)


SCAN_STEPS = (-2, -1, 1, 2)  # a neighbourhood scan's steps from an optimum, in epsilons of one parameter


@dataclass(frozen=True)
class Scan:
    """One optimum's neighbourhood: its own fresh scores and its neighbours' on the same trials (paired)."""

    own: list[float]  # speed [mm/s]
    steps: dict[str, dict[str, list[float] | str]]  # per parameter and step (epsilons): scores, or what refuses it
    two_feet_up: dict[str, dict[str, float]]  # per parameter and walked step: mean share with two or more feet up


@dataclass(frozen=True)
class Neighbourhood:
    """Scans of named optima (`neighbourhood`), by run key."""

    runs: dict[str, Scan]
    trials: int
    trial_seeds: list[int]
    steps: list[int]  # SCAN_STEPS


def neighbourhood(sim: Simulator, policies: dict[str, np.ndarray], epsilon: np.ndarray, lower: np.ndarray,
                  upper: np.ndarray, trials: int, rng: np.random.Generator) -> Neighbourhood:
    """Return, per named policy, its own `trials` fresh scores and, per parameter and step of SCAN_STEPS epsilons,
    the neighbour's scores on the same trial seeds (paired), or what refuses the neighbour: "the box", "reach" or
    (where the simulator makes the control range a limit) "control range"; and each walked neighbour's mean share
    of time with two or more feet up ("two_feet_up", by parameter and step)."""
    common = fresh_seeds(rng, trials)
    walked, result = [], {}
    for key, policy in policies.items():
        result[key] = {"own": len(walked), "steps": {}}
        walked.append(policy)
        for j, field in enumerate(FIELDS):
            for step in SCAN_STEPS:
                moved = np.array(policy, dtype=float)
                moved[j] += step * epsilon[j]
                if not lower[j] <= moved[j] <= upper[j]:
                    result[key]["steps"].setdefault(field, {})[str(step)] = "the box"
                elif not (demands := sim.demands(moved[None])).reachable[0]:
                    reason = "reach" if demands.reach_excess[0] > REACH_TOLERANCE else "control range"
                    result[key]["steps"].setdefault(field, {})[str(step)] = reason
                else:
                    result[key]["steps"].setdefault(field, {})[str(step)] = len(walked)
                    walked.append(moved)
    out = sim.run(np.repeat(np.array(walked), trials, axis=0), np.tile(common, len(walked)))
    scores = out.speed_mm_s.reshape(len(walked), trials).tolist()
    up = out.airborne_fraction.reshape(len(walked), trials).mean(axis=1)
    for entry in result.values():
        entry["own"] = scores[entry["own"]]
        entry["two_feet_up"] = {field: {step: float(up[index]) for step, index in steps.items()
                                        if isinstance(index, int)} for field, steps in entry["steps"].items()}
        for steps in entry["steps"].values():
            for step, index in steps.items():
                if isinstance(index, int):
                    steps[step] = scores[index]
    return Neighbourhood({key: Scan(**entry) for key, entry in result.items()}, trials, common.tolist(),
                         list(SCAN_STEPS))
