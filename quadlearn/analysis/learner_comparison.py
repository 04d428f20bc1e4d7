"""The learners past the thesis (issues 11 and 20, notebook 07): CMA-ES, TPE (on a window of its points,
SETTINGS) and a Gaussian process on both models, CMA-ES with pycma's noise handling on the nondeterministic model
only (on the deterministic model a re-evaluation is the memo table's answer, so there is no noise to measure). Each runs chapter 5's config (200 iterations of 10 trials, the same
start, box and seeds) into one store beside the grid (figures/studies/learners), so the thesis's four come from the
chapter-5 grid and all compare at equal trial budgets.

Its tables (final scores, the trials each needs to reach Hill Climbing 1's score, where the optima lie, the
claims of MODERN_RULES) are computed from one saved measurement ("comparison": every run's optimum re-scored on
fresh trials by chapter 5's estimator, its trials simulated, and the re-scored learning curves), and its timings
from two more ("rates": trials per second run alone; "proposal_cost": each learner's own time per proposal).

    python -m quadlearn run learners      # run (or resume) into figures/studies/learners, then measure
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions
from quadlearn.analysis.registry import Bound
from quadlearn.analysis.rescoring import (
    Curves,
    Optima,
    finished_runs,
    finished_traces,
    optima,
    rescore_curves,
    rescored_optima,
    rescored_policies,
    run_key,
)
from quadlearn.experiments.config import Config, override, with_cell
from quadlearn.experiments.grid import cell_seeds
from quadlearn.experiments.keys import RunKey
from quadlearn.learning.learners import LEARNERS
from quadlearn.learning.models import MODEL_KINDS as MODELS
from quadlearn.learning.models import FunctionModel, make_model
from quadlearn.reporting import curves
from quadlearn.reporting.decisions import Definition, Group, Rule, claims, mean_interval, median_within
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.trial import Simulator, fresh_seeds

ON_BOTH_MODELS = ("CMA", "TPE", "GP")
NONDETERMINISTIC_ONLY = ("CMA-NH",)
MODERN_LEARNERS = ON_BOTH_MODELS + NONDETERMINISTIC_ONLY
COMPARED = ("HC1", "HC2", "PG1", "PG2", "CMA", "CMA-NH", "TPE", "GP")  # chapter 5's four and the modern ones, in order
# TPE fits on a window of its points (its recent ones and its best), so that its own cost per proposal stays
# below a trial's as its history grows (issue 20); the study's grids and its timings alike run with it.
SETTINGS = {"search.tpe_window": 100}
REFERENCE = "HC1"  # the learner every other is measured against


def group(learner_name: str, model: str) -> Group:
    """Return the claim group of a learner's runs on a model, as the comparison re-scored them."""
    if learner_name not in COMPARED or model not in MODELS or (learner_name in NONDETERMINISTIC_ONLY
                                                                and model != "nondeterministic"):
        raise ValueError(f"the learners study has no runs of {learner_name!r} on {model!r}; its learners are "
                         f"{list(COMPARED)} on {list(MODELS)} ({', '.join(NONDETERMINISTIC_ONLY)} nondeterministic only)")
    return Group("learners", learner_name, model, label=f"{learner_name}/{model}")


def grids(config: Config) -> dict[str, tuple[Config, ...]]:
    config = override(config, SETTINGS)
    return {"": (override(config, {"grid.learners": list(ON_BOTH_MODELS)}),
                 override(config, {"grid.learners": list(NONDETERMINISTIC_ONLY), "grid.models": ["nondeterministic"]}))}


@dataclass(frozen=True)
class RateRun:
    """One learner's timed run."""

    learner: str
    seed: int
    seconds: float  # wall time
    trials: int  # simulated


@dataclass(frozen=True)
class Rates:
    """Every learner's `iterations` iterations timed alone on the nondeterministic model."""

    iterations: int
    threads: int  # the simulator's threads
    rows: list[RateRun]


def learner_rates(config: Config, learners, seeds, iterations: int = 10) -> Rates:
    """Return, per seed and learner, the wall time [s] and trials simulated of `iterations` iterations run alone
    on the nondeterministic model (one search at a time on one Simulator, the learners alternating seed by seed
    so that the machine's drift falls on all)."""
    rows = []
    with Simulator(config.simulator) as sim:
        for seed in seeds:
            for name in learners:
                run = with_cell(config, name, "nondeterministic")
                model_seed, search_seed = cell_seeds(seed)
                model = make_model(sim, run.model, model_seed)
                began = time.perf_counter()
                LEARNERS[name].run(model, dataclasses.replace(run.search, iterations=iterations), search_seed)
                rows.append(RateRun(name, int(seed), time.perf_counter() - began, model.trials_run))
    return Rates(iterations, sim.nthread, rows)


def learner_rates_table(data: Rates) -> pd.DataFrame:
    """Return, per learner, trials per second run alone (total trials over total seconds) and the ratio to
    Hill Climbing 1's in the same run."""
    frame = pd.DataFrame(data.rows).groupby("learner", sort=False)[["seconds", "trials"]].sum().reset_index()
    frame["trials/s"] = frame.trials / frame.seconds
    frame["of HC1's trials/s"] = frame["trials/s"] / frame.set_index("learner").loc["HC1", "trials/s"]
    return frame


@dataclass(frozen=True)
class LearnerCost:
    """A learner's own time per iteration and the proposals it made there."""

    milliseconds: list[float]
    proposals: list[int]


@dataclass(frozen=True)
class ProposalCost:
    """Every learner's own cost per proposal (`proposal_cost`), by learner."""

    iterations: int
    learners: dict[str, LearnerCost]


def proposal_cost(config: Config, learners, iterations: int, seed: int = 0, demands=None) -> ProposalCost:
    """Return, per learner, the wall time [ms] of each of `iterations` iterations spent in the learner's own
    Python (on an analytic bowl that costs next to nothing to score; its reachable space `demands`, default the
    whole box), and the proposals it made: what a learner adds to the physics per trial, as its history grows."""
    peak = GaitParams.initial().to_array() + config.search.epsilon * np.array([2, -3, 1, 4, -2, 1])
    eps = np.array(config.search.epsilon)
    rows = {}
    for name in learners:
        model = FunctionModel(lambda x: -(((x - peak) / eps) ** 2).sum(axis=1), demands)
        trace = LEARNERS[name].run(model, dataclasses.replace(config.search, iterations=iterations), seed)
        rows[name] = LearnerCost((1000 * np.diff(trace.seconds)).tolist(), list(trace.new_trials[1:]))
    return ProposalCost(iterations, rows)


COST_AT_TRIALS = (50, 200, 2000)  # the histories a robot's budget and chapter 5's grid give a learner


def proposal_cost_table(data: ProposalCost) -> pd.DataFrame:
    """Return, per learner, its own time per proposal [ms] over the first and the last tenth of the iterations, and
    over the iterations that end between 80% and 100% of each of COST_AT_TRIALS trials (blank where none does)."""
    rows = []
    for name, run in data.learners.items():
        ms, proposals = np.array(run.milliseconds), np.array(run.proposals)
        tenth = max(1, len(ms) // 10)
        row = {"learner": name, "iterations": len(ms),
               "ms per proposal, first tenth": ms[:tenth].sum() / proposals[:tenth].sum(),
               "ms per proposal, last tenth": ms[-tenth:].sum() / proposals[-tenth:].sum()}
        made = np.cumsum(proposals)
        for trials in COST_AT_TRIALS:
            near = (made > 0.8 * trials) & (made <= trials)
            row[f"ms per proposal at {trials} trials"] = (ms[near].sum() / proposals[near].sum() if near.any()
                                                          else np.nan)
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class Comparison:
    """Every learner's runs: their optima on fresh trials, the optima's policies, the trials each run simulated
    and the re-scored curves, by run key "<learner>/<model>/<seed>"."""

    optima: Optima
    policies: dict[str, list[float]]  # FIELDS' order
    trials_simulated: dict[str, int]
    curves: Curves
    epsilon: list[float]  # the searches' steps
    fresh_trials: int
    seed: int
    # Where each learner reports the policy its method prescribes (definitions.LEARNER_OPTIMA): the curves of that
    # policy at each sampled iteration, on the same trials, which the trials to a score read (TRIALS_TO_REACH).
    reported_curves: Curves | None = None


def comparison_data(config: Config, grid: pd.DataFrame, traces: dict, fresh_trials: int, curve_every: int,
                    curve_trials: int, seed: int = 0, reported: bool = False) -> Comparison:
    """Return the record the tables are made of, from the finished runs of every learner (`grid`, `traces`): each
    run's optimum (`rescored_optima`), or where `reported` the policy its learner reports (`Learner.reports`,
    definitions.LEARNER_OPTIMA), re-scored on fresh trials common to every run."""
    with Simulator(config.simulator) as sim:
        seeds = fresh_seeds(np.random.default_rng(seed), fresh_trials)
        if reported:
            space = FunctionModel(lambda x: np.zeros(len(x)), demands=sim.demands)
            policies = {str(RunKey(*cell)): LEARNERS[cell[0]].reports(trace, space, trace.iterations)
                        for cell, trace in sorted(traces.items())}
            chosen = rescored_policies(sim, policies, seeds)
        else:
            chosen = rescored_optima(sim, grid, seeds)
            policies = {run_key(row): (row.iteration, row[list(FIELDS)].to_numpy(float))
                        for _, row in optima(grid, chosen).iterrows()}
    spent = grid.groupby(["algorithm", "model", "seed"]).new_trials.sum()
    return Comparison(chosen, {key: policy.tolist() for key, (_, policy) in policies.items()},
                      {str(RunKey(a, m, int(s))): int(n) for (a, m, s), n in spent.items()},
                      rescore_curves(config.simulator, traces, curve_every, curve_trials, seed + 1),
                      list(config.search.epsilon), fresh_trials, seed,
                      rescore_curves(config.simulator, traces, curve_every, curve_trials, seed + 1, reported=True)
                      if reported else None)


def _runs(data: Comparison) -> pd.DataFrame:
    """Return one row per run: learner, model, seed, its optimum re-scored [mm/s], trials simulated, policy."""
    rows = []
    for key, scores in data.optima.reevaluated.items():
        run = RunKey.parse(key)
        rows.append({"learner": run.learner, "model": run.model, "seed": run.seed, "re-scored": float(np.mean(scores)),
                     "two feet up": float(np.mean(data.optima.two_feet_up[key])),
                     "trials": data.trials_simulated[key], **dict(zip(FIELDS, data.policies[key]))})
    order = {name: k for k, name in enumerate(COMPARED)}
    frame = pd.DataFrame(rows)
    return frame.sort_values(["model", "learner", "seed"], key=lambda c: c.map(order) if c.name == "learner" else c)


def groups(data: Comparison) -> dict[Group, np.ndarray]:
    """Return the per-seed re-scored optima by group, as MODERN_RULES name them."""
    return {group(learner, model): runs.sort_values("seed")["re-scored"].to_numpy()
            for (learner, model), runs in _runs(data).groupby(["learner", "model"])}


def final_scores(data: Comparison) -> pd.DataFrame:
    """Return, per learner and model, each run's optimum re-scored (mean over seeds, 95% bootstrap interval, in
    mm/s and leg lengths per second), the trials the runs simulated, and the worst run's time with two feet up."""
    rows = []
    for (model, learner), runs in _runs(data).groupby(["model", "learner"], sort=False):
        fresh = runs["re-scored"].to_numpy()
        low, high = mean_interval(fresh) if len(fresh) > 1 else (np.nan, np.nan)
        rows.append({"learner": learner, "title": LEARNERS[learner].title, "model": model, "seeds": len(runs),
                     "re-scored, mean [mm/s]": fresh.mean(), "95% interval, low": low, "95% interval, high": high,
                     "leg lengths/s": fresh.mean() / 1000 / LEG_LENGTH, "trials simulated, median": runs.trials.median(),
                     "two or more feet up, worst run": runs["two feet up"].max()})
    return pd.DataFrame(rows)


def trials_to_reach(data: Comparison) -> pd.DataFrame:
    """Return, per learner, model and share of Hill Climbing 1's final re-scored score (decisions.SHARES): the
    median over seeds of the trials a run had simulated when its current policy (or, where they were measured, the
    policy it reports: `Comparison.reported_curves`) first re-scored there, its 95% bootstrap interval, the runs
    that never did, and the verdict of "at most BUDGET_SHARE of Hill Climbing 1's trials" (the median of its runs'
    trials simulated)."""
    runs = _runs(data)
    table = curves.curve_table(data.curves if data.reported_curves is None else data.reported_curves)
    rows = []
    for model in MODELS:
        reference = runs[(runs.learner == REFERENCE) & (runs.model == model)]
        if reference.empty:
            continue
        limit = BUDGET_SHARE * reference.trials.median()
        for learner, curve in table[table.model == model].groupby("algorithm", sort=False):
            for share in SHARES:
                target = share * reference["re-scored"].mean()
                reached = [run["trials simulated"][run["re-scored [mm/s]"] >= target].min()
                           for _, run in curve.groupby("seed")]
                needed = np.array([np.inf if np.isnan(n) else n for n in reached], dtype=float)
                median, low, high, verdict = median_within(needed, limit)
                rows.append({"learner": learner, "model": model, "share of HC1's score": share, "target [mm/s]": target,
                             "trials to reach, median": median, "95% interval, low": low, "95% interval, high": high,
                             "runs not reaching it": int(np.isinf(needed).sum()), "seeds": len(needed),
                             f"{BUDGET_SHARE:.0%} of HC1's trials": limit, "verdict": verdict})
    order = {name: k for k, name in enumerate(COMPARED)}
    return pd.DataFrame(rows).sort_values(["model", "learner", "share of HC1's score"], kind="stable",
                                          key=lambda c: c.map(order) if c.name == "learner" else c).reset_index(drop=True)


def optimum_regions(data: Comparison) -> pd.DataFrame:
    """Return, per learner and model, the mean optimum per parameter and the distance in epsilons (our Table
    4.1) from each run's optimum to the mean of Hill Climbing 1's on the same model (a Hill Climbing 1 run's own
    left out), mean over seeds with its 95% interval: the same region or not."""
    runs, eps = _runs(data), np.asarray(data.epsilon, dtype=float)
    rows = []
    for (model, learner), group in runs.groupby(["model", "learner"], sort=False):
        reference = runs[(runs.learner == REFERENCE) & (runs.model == model)][list(FIELDS)].to_numpy() / eps
        points = group[list(FIELDS)].to_numpy() / eps
        if learner == REFERENCE:
            centres = (reference.sum(axis=0) - points) / (len(reference) - 1)
        else:
            centres = reference.mean(axis=0)
        distance = np.linalg.norm(points - centres, axis=1)
        low, high = mean_interval(distance)
        rows.append({"learner": learner, "model": model, **group[list(FIELDS)].mean().to_dict(),
                     "distance to HC1's optima [eps], mean": distance.mean(), "95% interval, low": low,
                     "95% interval, high": high})
    return pd.DataFrame(rows)


def modern_claims(data: Comparison) -> pd.DataFrame:
    """Return the claims of MODERN_RULES (fixed before the run) decided on the re-scored optima."""
    return claims(groups(data), MODERN_RULES)


def recommendations(data: Comparison) -> pd.DataFrame:
    """Return, per model, the learner whose median run reached Hill Climbing 1's final score (100%, then 95%)
    in the fewest trials, and the learner with the highest final re-scored mean, with their figures."""
    reach, scores = trials_to_reach(data), final_scores(data)
    rows = []
    for model, final in scores.groupby("model", sort=False):
        fastest = reach[(reach.model == model) & (reach.learner != REFERENCE)]
        fastest = fastest.sort_values(["share of HC1's score", "trials to reach, median"], ascending=[False, True],
                                      kind="stable").iloc[0]
        top = final.sort_values("re-scored, mean [mm/s]", ascending=False, kind="stable").iloc[0]
        rows.append({"model": model, "fewest trials to HC1's score": fastest.learner,
                     "share reached": fastest["share of HC1's score"],
                     "median trials": fastest["trials to reach, median"],
                     f"{BUDGET_SHARE:.0%} of HC1's trials": fastest[f"{BUDGET_SHARE:.0%} of HC1's trials"],
                     "verdict on the budget": fastest.verdict, "highest final score": top.learner,
                     "its re-scored mean [mm/s]": top["re-scored, mean [mm/s]"],
                     "95% interval, low": top["95% interval, low"], "95% interval, high": top["95% interval, high"]})
    return pd.DataFrame(rows)


# Issue 11's rules, fixed here before the run of the learners past the thesis that they judge (the store
# figures/studies/learners: CMA-ES and TPE on both models, CMA-ES with noise handling on the nondeterministic one,
# 10 seeds, hill climbing's budget of 200 x 10 trials; this module). Beside them, the
# trials each learner needs to reach Hill Climbing 1's score (below).
#
# "best" as chapter 5's: each run's optimum (its best held crawl) re-scored on fresh trials. Groups
# "<learner>/<model>"; the thesis's four are the chapter-5 grid's runs.
MODERN_RULES = tuple(
    [Rule(f"{name} beats Hill Climbing 1 at its trial budget ({m})", "greater", group(name, m), group("HC1", m), "best",
          thesis="past the thesis", paired=True) for name in MODERN_LEARNERS
     for m in ("deterministic", "nondeterministic")
     if m == "nondeterministic" or name not in NONDETERMINISTIC_ONLY]
    + [Rule("Noise handling helps CMA-ES (nondeterministic)", "greater", group("CMA-NH", "nondeterministic"),
            group("CMA", "nondeterministic"), "best", thesis="past the thesis", paired=True)])


# Trials to a score: per run, the trials the search had simulated when the policy it held first re-scored at
# least SHARES of Hill Climbing 1's final re-scored score on the same model (the mean over its seeds of "best");
# a run that never did counts as not reached (infinitely many). The target (issue 11): the median over seeds
# within BUDGET_SHARE of Hill Climbing 1's trials. Decided by the 95% bootstrap interval of the median:
# "reproduced" if it lies wholly at or below the limit, "not reproduced" if wholly above, else inconclusive.
SHARES = (0.95, 1.0)
BUDGET_SHARE = 0.10
# In the crawl with margin (issue 44): the same rules, each learner's reported policy its method's (definitions),
# and how trials to a score are counted.
TRIALS_TO_REACH = Definition(
    "trials to a score", "a run's trials to a score: the trials it had simulated when the policy it reports (as "
                         "`reported policy` says, at each sampled iteration) first re-scored at least SHARES of Hill "
                         "Climbing 1's final re-scored mean on the same model; never: infinitely many; decided on "
                         "the median over seeds against BUDGET_SHARE of Hill Climbing 1's trials by its 95% "
                         "bootstrap interval", (("SHARES", SHARES), ("BUDGET_SHARE", BUDGET_SHARE)))
UNDER_MARGIN = (MODERN_RULES, (*definitions.SIMULATION, definitions.HELD_OPTIMUM, definitions.LEARNER_OPTIMA,
                               TRIALS_TO_REACH))


def measure_comparison(study: Bound, fresh_trials: int, curve_every: int, curve_trials: int, seed: int) -> Comparison:
    stores = [study.other("chapter5").store(), study.store()]  # chapter 5's runs at the seeds this study runs
    seeds = study.config.grid.seeds
    grid = pd.concat([finished_runs(store, seeds) for store in stores], ignore_index=True)
    traces = {cell: trace for store in stores for cell, trace in finished_traces(store, seeds).items()}
    return comparison_data(study.config, grid, traces, fresh_trials, curve_every, curve_trials, seed,
                           reported=study.defines(definitions.LEARNER_OPTIMA))


def measure_rates(study: Bound, seeds: int, iterations: int) -> Rates:
    return learner_rates(override(study.config, SETTINGS), list(COMPARED), range(seeds), iterations)


def measure_proposal_cost(study: Bound, iterations: int, seed: int) -> ProposalCost:
    return proposal_cost(override(study.config, SETTINGS), list(COMPARED), iterations, seed)
