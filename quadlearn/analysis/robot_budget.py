"""Learning on the hardware proxy with a robot's budget (issue 20, notebook 07).

A user with a real quadruped has perhaps 50 to 200 trials. Every learner (the thesis's four, CMA-ES with and
without noise handling, TPE, the Gaussian process) learns on the simulated hardware proxy (quadlearn.analysis.proxy,
nondeterministic: fresh noise every trial, as on a robot) for BUDGETS trials, 10 seeds, from two starts:

- "start": the hand-tuned start (our Table 4.1);
- "simulation": the simulation's optimum (chapter 5's best Hill Climbing 1 policy) with its cycle rate cut as the
  thesis cut it for the Aibo (`proxy.proxy_speed`), then fine-tuned there. This is the transfer of Table 5.3,
  followed by learning on the robot.

Each run's pick at a budget of N trials is, among the policies it held within its first N trials (the search's own
trials, as chapter 5 counts them), the one with the highest held score: a robot owner knows those scores without
further trials. Every pick, the simulation's optimum and the start are re-scored on the same fresh proxy trials,
per seed (common random numbers, so a pick's difference from the simulation's optimum pairs by seed). The falls a
run caused while learning are counted over every trial it simulated up to its budget.

    python -m quadlearn run robot_budget     # runs from the start, then (after chapter 5) the fine-tuning runs

The fine-tuning runs start where chapter 5's `trials` measurement says the simulation's optimum lies, so they are
run by the measurement `fine_tuning` (resumable: a store like any grid's) once chapter 5 is measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions, proxy
from quadlearn.analysis.registry import Bound, in_profile, rules_judging
from quadlearn.experiments.config import Config, override
from quadlearn.experiments.grid import cells, run_grid
from quadlearn.experiments.keys import BudgetKey
from quadlearn.experiments.store import Journal, rebuild_command, store_config, stored_cells, trace_of
from quadlearn.learning.learners import LEARNERS, best_held, learner
from quadlearn.learning.models import FunctionModel
from quadlearn.reporting.decisions import Group, Rule, claims, mean_interval, rules_digest
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.trial import Simulator, fresh_seeds

BUDGETS = (50, 100, 200)  # trials a robot owner may spend
ROBOT_LEARNERS = ("HC1", "HC2", "PG1", "PG2", "CMA", "CMA-NH", "TPE", "GP")  # chapter 5's four and notebook 07's
MODEL = "nondeterministic"  # a robot's trials are never repeated noise
STARTS = {"start": "the hand-tuned start", "simulation": "the simulation's optimum at the proxy's speed"}
STORES = {"start": "from_start", "simulation": "from_simulation"}
# A move the redraws cannot bring inside the reachable space is left out, so an iteration may simulate fewer trials
# than its probe: from the simulation's optimum, on the reachable space's boundary, hill climbing left out 43 to 96
# of 220 moves. The runs are sized for twice the largest budget's trials, so that every one spends that budget.
SIZED_FOR = 2 * max(BUDGETS)
REFERENCE = "simulation's optimum"  # what every pick is measured against: the transfer without learning


def budget_configs(config: Config, start) -> tuple[Config, ...]:
    """Return the configs that run every learner on the proxy from `start` for SIZED_FOR trials: one config per
    iteration count (hill climbing's 10 trials an iteration get 40, policy gradient's 30 get 14)."""
    config = override(proxy.hardware_proxy(config), {"search.start": tuple(float(x) for x in start),
                                                     "grid.models": [MODEL]})
    by_count: dict[int, list[str]] = {}
    for name in ROBOT_LEARNERS:
        count = math.ceil(SIZED_FOR / LEARNERS[name].trials_per_iteration(config.search))
        by_count.setdefault(count, []).append(name)
    return tuple(override(config, {"grid.learners": names, "search.iterations": count})
                 for count, names in by_count.items())


def simulation_optimum(config: Config, chapter5_trials) -> np.ndarray:
    """Return the fine-tuning start: chapter 5's best Hill Climbing 1 policy with its cycle rate cut for the proxy
    (short of where a foot would leave the legs' reach)."""
    initial = GaitParams(*config.search.start)
    with Simulator(proxy.hardware_proxy(config).simulator) as sim:
        return proxy.proxy_speed(GaitParams(*chapter5_trials.optimum), initial, sim.demands).to_array()


@dataclass(frozen=True)
class Pick:
    """A run's pick at a budget: the best policy it held within that many of its own trials, or the policy its
    learner reports from them (`budget_picks`)."""

    iteration: int
    policy: list[float]  # FIELDS' order
    held: float  # its held score [mm/s] (NaN: a policy the run never held, as CMA-ES's mean)
    trials: int  # simulated by the iterations within the budget
    falls_while_learning: int | None  # among those trials (the model's count; None where it kept none)


@dataclass(frozen=True)
class RescoredPick(Pick):
    """A pick and its fresh trials on the proxy."""

    scores: list[float]  # [mm/s]
    fell: int  # of its fresh trials


@dataclass(frozen=True)
class ProxyTrials:
    """A policy's fresh trials on the proxy."""

    scores: list[float]  # [mm/s]
    fell: int


@dataclass(frozen=True)
class Budgets:
    """Every pick re-scored on the proxy (by start, then "<learner>/<seed>/<budget>"), and the simulation's optimum
    and the hand-tuned start on the same trials (by grid seed)."""

    trials: int
    seed: int
    simulation_optimum: dict[str, ProxyTrials]
    start: dict[str, ProxyTrials]
    picks: dict[str, dict[str, RescoredPick]]


@dataclass(frozen=True)
class FineTuning:
    """Where the fine-tuning on the proxy started: the simulation's optimum at the proxy's speed."""

    start: list[float]  # FIELDS' order
    from_run: str  # chapter 5's run it comes from
    cells: list[tuple[str, str, int]]  # the fine-tuning runs (learner, model, seed)


def budget_picks(store, budgets=BUDGETS, reported: bool = False) -> dict[BudgetKey, Pick]:
    """Return every run's pick at each budget, by BudgetKey: the iteration, policy and held score of the best policy
    it held within that many of its own trials, or where `reported` the policy its learner reports from them
    (`Learner.reports`, definitions.BUDGET_PICK; a policy it never held, CMA-ES's mean, has no held score: NaN), the
    trials those iterations simulated, and the falls among every trial it simulated up to there (the model's
    count)."""
    config = store_config(store)
    picks = {}
    with Simulator(config.simulator) as sim:
        space = FunctionModel(lambda x: np.zeros(len(x)), demands=sim.demands)  # the space a CMA-ES run drew in
        for cell in stored_cells(store):
            learner_name, _, seed = cell
            records = Journal(store, cell, rebuild_command(store, config, cell)).read()
            trace = trace_of(records)
            spent = np.cumsum(trace.new_trials)
            for budget in budgets:
                if spent[-1] < budget:
                    continue  # the run has not spent this budget (yet)
                within = int(np.searchsorted(spent, budget, side="right"))  # iterations 0..within-1 fit the budget
                reports = learner(learner_name).reports if reported else best_held
                iteration, policy = reports(trace, space, within - 1)
                held = trace.scores[iteration] if np.array_equal(policy, trace.policies[iteration]) else np.nan
                model = records[within - 1]["model"]
                picks[BudgetKey(learner_name, seed, budget)] = Pick(
                    iteration, policy.tolist(), float(held), int(spent[within - 1]),
                    int(model["falls"]) if model else None)
    return picks


def rescore(config: Config, picks: dict[str, dict[BudgetKey, Pick]], reference: np.ndarray, trials: int,
            seed: int) -> Budgets:
    """Return `trials` fresh proxy trials of every pick (by start, then key), of the simulation's optimum
    (`reference`) and of the hand-tuned start, the same trial seeds for every policy of one grid seed."""
    rng = np.random.default_rng(seed)
    seeds = sorted({key.seed for by_key in picks.values() for key in by_key})
    optimum, start, rescored = {}, {}, {name: {} for name in picks}
    with Simulator(proxy.hardware_proxy(config).simulator) as sim:
        for grid_seed in seeds:
            common = fresh_seeds(rng, trials)
            keys = [(name, key) for name, by_key in picks.items() for key in by_key if key.seed == grid_seed]
            policies = [reference, np.array(config.search.start)] + [picks[name][key].policy for name, key in keys]
            outcome = sim.run(np.repeat(np.array(policies, dtype=float), trials, axis=0),
                              np.tile(common, len(policies)))
            speed, fell = outcome.speed_mm_s.reshape(-1, trials), outcome.fell.reshape(-1, trials)
            optimum[str(grid_seed)] = ProxyTrials(speed[0].tolist(), int(fell[0].sum()))
            start[str(grid_seed)] = ProxyTrials(speed[1].tolist(), int(fell[1].sum()))
            for k, (name, key) in enumerate(keys, start=2):
                rescored[name][str(key)] = RescoredPick(**vars(picks[name][key]), scores=speed[k].tolist(),
                                                        fell=int(fell[k].sum()))
    return Budgets(trials, seed, optimum, start, rescored)


def _runs(data: Budgets) -> pd.DataFrame:
    """Return one row per (start, learner, seed, budget): the pick re-scored [mm/s], its paired difference from
    the simulation's optimum on the same trials, the trials spent and the falls while learning."""
    rows = []
    for start, by_key in data.picks.items():
        for key, pick in by_key.items():
            run = BudgetKey.parse(key)
            rows.append({"start": start, "learner": run.learner, "seed": run.seed, "budget": run.budget,
                         "re-scored": np.mean(pick.scores),
                         "reference": np.mean(data.simulation_optimum[str(run.seed)].scores),
                         "trials": pick.trials, "falls while learning": pick.falls_while_learning,
                         "fresh trials fallen": pick.fell})
    frame = pd.DataFrame(rows)
    frame["difference"] = frame["re-scored"] - frame.reference
    order = {name: k for k, name in enumerate(ROBOT_LEARNERS)}
    return frame.sort_values(["budget", "start", "learner", "seed"],
                             key=lambda c: c.map(order) if c.name == "learner" else c).reset_index(drop=True)


def budget_table(data: Budgets) -> pd.DataFrame:
    """Return, per budget, start and learner: the picks re-scored on the proxy (mean over seeds, 95% bootstrap
    interval, leg lengths/s), their paired difference from the simulation's optimum there (mean and 95% interval),
    the trials spent, and the falls while learning (mean per run and the worst run)."""
    rows = []
    for (budget, start, learner_name), runs in _runs(data).groupby(["budget", "start", "learner"], sort=False):
        low, high = mean_interval(runs["re-scored"]) if len(runs) > 1 else (np.nan, np.nan)
        d_low, d_high = mean_interval(runs.difference) if len(runs) > 1 else (np.nan, np.nan)
        rows.append({"budget [trials]": budget, "start": start, "learner": learner_name, "seeds": len(runs),
                     "re-scored on the proxy [mm/s]": runs["re-scored"].mean(), "95% interval, low": low,
                     "95% interval, high": high, "leg lengths/s": runs["re-scored"].mean() / 1000 / LEG_LENGTH,
                     f"minus the {REFERENCE} [mm/s]": runs.difference.mean(), "difference, low": d_low,
                     "difference, high": d_high, "trials spent, median": runs.trials.median(),
                     "falls while learning, mean": runs["falls while learning"].mean(),
                     "falls while learning, worst run": runs["falls while learning"].max()})
    return pd.DataFrame(rows)


def reference_table(data: Budgets) -> pd.DataFrame:
    """Return the policies without learning on the proxy: the simulation's optimum at the proxy's speed (Table 5.3's
    transfer) and the hand-tuned start, each over every seed's fresh trials."""
    rows = []
    for trials, label in ((data.simulation_optimum, f"the {REFERENCE} at the proxy's speed"),
                          (data.start, "the hand-tuned start")):
        per_seed = np.array([np.mean(entry.scores) for entry in trials.values()])
        low, high = mean_interval(per_seed)
        rows.append({"policy (no learning on the proxy)": label, "seeds": len(per_seed),
                     "on the proxy [mm/s]": per_seed.mean(), "95% interval, low": low, "95% interval, high": high,
                     "leg lengths/s": per_seed.mean() / 1000 / LEG_LENGTH,
                     "fresh trials fallen": sum(entry.fell for entry in trials.values())})
    return pd.DataFrame(rows)


def group(learner_name: str, start: str, budget: int) -> Group:
    """Return the claim group of a learner's picks at a budget from a start, re-scored on the proxy."""
    if learner_name not in ROBOT_LEARNERS or start not in STARTS or not (isinstance(budget, int) and budget > 0):
        raise ValueError(f"the robot-budget study runs {list(ROBOT_LEARNERS)} from {list(STARTS)} with a positive "
                         f"budget of trials (the full profile's: {list(BUDGETS)}), got {learner_name!r}, {start!r}, "
                         f"{budget!r}")
    return Group("robot_budget", learner_name, MODEL, f"{start}, {budget} trials", "on the proxy",
                 label=f"{learner_name} from the {start}, {budget} trials")


REFERENCE_GROUP = Group("robot_budget", "none", MODEL, "no learning", "on the proxy", label=REFERENCE)


def groups(data: Budgets) -> dict[Group, np.ndarray]:
    """Return the per-seed re-scored picks by group, and the simulation's optimum on the same trials."""
    runs = _runs(data)
    found = {group(learner_name, start, int(budget)): part.sort_values("seed")["re-scored"].to_numpy()
             for (learner_name, start, budget), part in runs.groupby(["learner", "start", "budget"])}
    found[REFERENCE_GROUP] = np.array([np.mean(data.simulation_optimum[str(s)].scores)
                                       for s in sorted(runs.seed.unique())])
    return found


# Issue 20's rules, fixed here before the run they judge (the stores under <data>/robot_budget, 10 seeds): for
# every learner and budget, "fine-tuning from the simulation's optimum beats the simulation's optimum on the
# proxy", and "learning from the hand-tuned start beats it". Paired (the same grid seeds, re-scored on the same
# fresh trials), the project's 2% margin (decisions.SPEED_MARGIN). The target is the first at 100 trials.
BUDGET_RULES = tuple(
    Rule(f"{name} {'fine-tuning from the simulation' if start == 'simulation' else 'from the hand-tuned start'}, "
         f"{budget} trials, beats the simulation's optimum on the proxy", "greater", group(name, start, budget),
         REFERENCE_GROUP, "on the proxy", thesis="past the thesis", paired=True)
    for start in STARTS for budget in BUDGETS for name in ROBOT_LEARNERS)

# In the crawl with margin (issue 44): the same rules; the proxy's trials keep the crawl as the simulation's do.
UNDER_MARGIN = (BUDGET_RULES, (*definitions.SIMULATION, definitions.HELD_OPTIMUM, definitions.CHAPTER5_OPTIMUM,
                               definitions.BUDGET_PICK, definitions.PROXY_TRANSFER, definitions.RECOMMENDATION))


def budget_claims(data: Budgets) -> pd.DataFrame:
    """Return the claims of BUDGET_RULES decided on the re-scored picks."""
    return claims(groups(data), BUDGET_RULES)


def recommendations(data: Budgets) -> pd.DataFrame:
    """Return, per budget, the learner and start with the highest mean re-scored pick on the proxy, its paired
    difference from the simulation's optimum, the verdict of its rule ("with N trials, use this, from there"), and
    the learners and starts it does not beat: those whose paired difference from it (same seeds, same fresh
    trials) has a 95% interval that reaches 0."""
    table, decided, per_seed = budget_table(data), budget_claims(data).set_index("claim"), groups(data)
    rows = []
    for budget, part in table.groupby("budget [trials]", sort=False):
        top = part.sort_values("re-scored on the proxy [mm/s]", ascending=False, kind="stable").iloc[0]
        best = per_seed[group(top.learner, top.start, int(budget))]
        tied = [f"{row.learner} from the {row.start}" for row in part.itertuples()
                if (row.learner, row.start) != (top.learner, top.start)
                and len(others := per_seed[group(row.learner, row.start, int(budget))]) == len(best)
                and mean_interval(best - others)[0] <= 0]
        rule = next((r for r in BUDGET_RULES if r.a == group(top.learner, top.start, int(budget))), None)
        rows.append({"budget [trials]": budget, "use": top.learner, "starting from": STARTS[top.start],
                     "re-scored on the proxy [mm/s]": top["re-scored on the proxy [mm/s]"],
                     f"minus the {REFERENCE} [mm/s]": top[f"minus the {REFERENCE} [mm/s]"],
                     "difference, low": top["difference, low"], "difference, high": top["difference, high"],
                     "falls while learning, mean": top["falls while learning, mean"],
                     "verdict against the simulation's optimum": "no rule at this budget" if rule is None
                     else decided.loc[rule.claim, "verdict"], "as good (paired)": ", ".join(tied) or "none"})
    return pd.DataFrame(rows)


def grids(config: Config) -> dict[str, tuple[Config, ...]]:
    return {STORES["start"]: budget_configs(config, config.search.start)}


def measure_fine_tuning(study: Bound) -> FineTuning:
    """Run (or resume) every learner from the simulation's optimum on the proxy; return where it started."""
    trials = study.other("chapter5").load("trials")
    start = simulation_optimum(study.config, trials)
    store = study.folder / STORES["simulation"]
    parts = in_profile(budget_configs(study.config, start), study.config, study.profile, study.overrides,
                       f"study 'robot_budget', store {STORES['simulation']!r}")
    record = {"rules": rules_digest(rules_judging(study.study.name, study.profile))}  # fixed before its runs
    for part in parts:
        run_grid(part, store, progress=False, record=record)
    return FineTuning(start.tolist(), trials.optimum_run, [tuple(cell) for part in parts for cell in cells(part)])


def measure_budgets(study: Bound, budgets: list[int], trials: int, seed: int) -> Budgets:
    start = study.load("fine_tuning").start
    folder = study.folder
    picks = {name: budget_picks(folder / STORES[name], budgets, study.defines(definitions.BUDGET_PICK))
             for name in STARTS}
    return rescore(study.config, picks, np.array(start), trials, seed)
