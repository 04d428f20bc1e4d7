"""The chapter-5 study: the thesis's four learners on both models, 20 seeds of 200 iterations (figures/studies/grid).

Its measurements are the fresh trials its tables are made of (`fresh_trials`: the start and every run's optimum
re-scored, the limits around each optimum, the transfer to the hardware proxy), the re-scored learning curves
and the memo table's wall time. Its tables and claims (CHAPTER5_RULES) are computed from the store and those
saved measurements only, so a test can recompute every committed table. The thesis's numbers are kept here as
constants, beside ours, never mixed into them.

    python -m quadlearn run chapter5      # run (or resume) the grid, then make its missing measurements
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions, fall_regime, proxy, search_analysis, space, sweeps
from quadlearn.analysis.registry import Bound
from quadlearn.analysis.rescoring import (
    CRAWL_LIMIT,
    Curves,
    Neighbourhood,
    Optima,
    RunTrials,
    best_held_rescored,
    best_policy,
    finished_traces,
    neighbourhood,
    optima,
    rescore_curves,
    rescored_optima,
    run_fields,
    run_key,
)
from quadlearn.experiments.config import Config, with_cell
from quadlearn.experiments.grid import cell_seeds
from quadlearn.experiments.keys import RunKey
from quadlearn.experiments.store import load_grid, load_traces, store_config
from quadlearn.learning.learners import LEARNERS, THESIS_LEARNERS, learner
from quadlearn.learning.models import MODEL_KINDS as MODELS
from quadlearn.learning.models import make_model
from quadlearn.reporting.decisions import Group, Rule, claims, mean_interval
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.trial import STEP_SHARE, Simulator, fresh_seeds

# Runs per cell: at 10 seeds three claims' designs could not decide an effect of the thesis's size (the interval's
# half-width above it), so the study runs 20, issue 34's most (a user's grid.seeds still chooses the cells).
SEEDS = 20
MM_PER_INCH = 25.4
THESIS_INITIAL_MM_S = 67.0  # simulated Aibo, hand-tuned gait (section 5.1.1)
THESIS_TABLE_5_1 = {("HC1", "nondeterministic"): 267, ("HC1", "deterministic"): 266,
                    ("PG1", "nondeterministic"): 236, ("PG1", "deterministic"): 236,
                    ("HC2", "nondeterministic"): 126, ("HC2", "deterministic"): 200,
                    ("PG2", "nondeterministic"): 226, ("PG2", "deterministic"): 155}
# Table 5.2 in the thesis's units (Aibo controller units) and the direction our parameter moved if we read it the
# same way: lower body, faster cycle, lower lift, longer fore step, wider stance; the aft step "short", as the
# thesis says ("a short aft step distance, and a much longer forward step distance", section 5.2).
THESIS_TABLE_5_2 = {"shoulder_height": (130, 112, "lower"), "speed": (2000, 11000, "higher"),
                    "lift_height": (57, 33, "lower"), "fore_step": (-20, -34, "longer"),
                    "aft_step": (4, 5, "short"), "leg_width": (6, 40, "wider")}
THESIS_TABLE_5_3 = {"initial": (41.0, 1.622, 0.26), "optimized": (105.0, 4.138, 0.75)}  # mm/s, inches/s, LL/s
_DIRECTION_WORDS = {"shoulder_height": ("higher", "lower"), "speed": ("higher", "lower"),
                    "lift_height": ("higher", "lower"), "fore_step": ("longer", "shorter"),
                    "aft_step": ("longer", "shorter"), "leg_width": ("wider", "narrower")}


ALGORITHMS = {name: LEARNERS[name].title for name in THESIS_LEARNERS}  # chapter 5's tables and claims


def improvement(score, start):
    """Return the improvement over the start as Tables 5.1 and 5.3 give it: score / start - 1 (+1.0 is +100%)."""
    return np.asarray(score) / start - 1


def table_5_1(grid: pd.DataFrame, trials: Chapter5Trials, any_gait: RunTrials) -> pd.DataFrame:
    """Return Table 5.1: per algorithm and model, the held score of each run's optimum (`optima`: its best held
    policy that is a crawl) over seeds and those optima re-scored on fresh trials (`fresh_trials`), with 95%
    bootstrap intervals over seeds, beside the thesis; and what each run's best held policy of any gait
    (`any_gait`) walks on the same trials: how much speed keeping the crawl costs, paired by run."""
    initial = float(np.mean(trials.start))
    best = optima(grid, trials)
    rows = []
    for algorithm, title in ALGORITHMS.items():
        for model in MODELS:
            runs = best[(best.algorithm == algorithm) & (best.model == model)]
            if runs.empty:
                continue
            keys = [run_key(row) for row in runs.itertuples()]
            fresh = np.array([np.mean(trials.reevaluated[key]) for key in keys])
            up = np.array([np.mean(trials.two_feet_up[key]) for key in keys])
            any_fresh = np.array([np.mean(any_gait.reevaluated[key]) for key in keys])
            low, high = mean_interval(fresh) if len(fresh) > 1 else (np.nan, np.nan)
            thesis = THESIS_TABLE_5_1[(algorithm, model)]
            rows.append({
                "algorithm": title, "model": model, "seeds": len(runs),
                "held score, mean [mm/s]": runs.score.mean(), "sd": runs.score.std(ddof=1),
                "min": runs.score.min(), "max": runs.score.max(),
                "re-scored, mean [mm/s]": fresh.mean(), "95% interval, low": low, "95% interval, high": high,
                "re-scored sd": fresh.std(ddof=1), "re-scored [leg lengths/s]": fresh.mean() / 1000 / LEG_LENGTH,
                "leg lengths/s, low": low / 1000 / LEG_LENGTH, "leg lengths/s, high": high / 1000 / LEG_LENGTH,
                "improvement over start (re-scored)": improvement(fresh.mean(), initial),
                "two or more feet up, worst run": up.max(), "runs whose best held policy is not a crawl":
                    sum(key in trials.not_a_crawl for key in keys),
                "optimum's iteration, median": np.median([trials.optimum_iteration[key] for key in keys]),
                "best held of any gait, re-scored mean [mm/s]": any_fresh.mean(),
                "its two or more feet up, mean": np.mean([np.mean(any_gait.two_feet_up[key]) for key in keys]),
                "the crawl's cost, mean [mm/s]": (any_fresh - fresh).mean(), "thesis [mm/s]": thesis,
                "thesis improvement": improvement(thesis, THESIS_INITIAL_MM_S)}
                | _tracking(trials, keys, runs.lift_height.to_numpy()) | _kept(trials, keys))
    return pd.DataFrame(rows)


def _kept(trials: RunTrials, keys: list[str]) -> dict:
    """Return the share of the optima's fresh trials that kept the crawl to their end or their fall, on average over
    the runs and in the lowest run (nothing for a record made before trials recorded it)."""
    if trials.crawled is None:
        return {}
    kept = np.array([np.mean(trials.crawled[key]) for key in keys])
    return {"trials kept as crawls, mean share": kept.mean(), "trials kept as crawls, lowest run": kept.min()}


def _tracking(trials: RunTrials, keys: list[str], lifts: np.ndarray) -> dict:
    """Return the optima's saturated share of controls, the toes' tracking error and the least foot rise, in metres
    and as a share of each optimum's planned lift (`lifts`, by run), with the share of fresh trials in which a foot
    rose less than STEP_SHARE of it in its own swing (a missed step: where the crawl is kept, the trial ends there)."""
    def per_run(values: dict[str, list[float]]) -> np.ndarray:
        return np.array([np.mean(values[key]) for key in keys])

    rise = per_run(trials.least_foot_rise)  # the lowest any foot's toe got off the ground in a trial
    shares = [np.array(trials.least_foot_rise[key]) / lift for key, lift in zip(keys, lifts)]  # per run, per trial
    return {"saturated controls, mean share": per_run(trials.saturated).mean(),
            "tracking error RMS, mean [mm]": per_run(trials.tracking_rms_mm).mean(),
            "tracking error max, worst run [mm]": per_run(trials.tracking_max_mm).max(),
            "least foot rise, mean [mm]": 1000 * rise.mean(), "least foot rise, lowest run [mm]": 1000 * rise.min(),
            "least foot rise / planned lift, median run": np.median([share.mean() for share in shares]),
            "least foot rise / planned lift, lowest run": min(share.mean() for share in shares),
            "trials with a missed step (share)": np.mean([np.mean(share < STEP_SHARE) for share in shares])}


def table_5_2(grid: pd.DataFrame, trials: Optima, initial: GaitParams, epsilon: np.ndarray) -> pd.DataFrame:
    """Return Table 5.2: the initial and the optimal parameters of Hill Climbing 1 on both models, with the
    direction of each change (a change under a thousandth of the search's `epsilon` is none) in every seed beside
    the thesis's."""
    best = optima(grid, trials)
    best = best[best.algorithm == "HC1"]
    rows = []
    for j, name in enumerate(FIELDS):
        row = {"parameter": name, "initial": initial.to_array()[j]}
        for model in MODELS:
            values = best[best.model == model][name].to_numpy()
            if len(values):
                row[f"optimal, {model} (mean)"] = values.mean()
                row[f"sd, {model}"] = values.std(ddof=1) if len(values) > 1 else np.nan
        values = best[name].to_numpy()
        up, down = _DIRECTION_WORDS[name]
        moved = np.sign(np.round((values - initial.to_array()[j]) / epsilon[j], 6))
        row["ours"] = f"{up} in {int((moved > 0).sum())}, {down} in {int((moved < 0).sum())} of {len(values)} runs"
        row["thesis"] = "{} ({} -> {})".format(THESIS_TABLE_5_2[name][2], *THESIS_TABLE_5_2[name][:2])
        rows.append(row)
    return pd.DataFrame(rows)


def table_5_3(trials: Chapter5Trials, hc1: pd.DataFrame, start_speed: float) -> pd.DataFrame:
    """Return Table 5.3 on the simulated hardware proxy: the start against Hill Climbing 1's optima (`hc1`,
    `optima`'s rows) with their speed cut, as the mean over runs of each run's trials and, labelled as such, the best
    run alone, in three units; beside them the cycle rate walked and the share of each optimum's speed gain over the
    start (`start_speed`) that its cut kept (undefined where it gained none), the thesis's (5000 - 2000) /
    (11000 - 2000) beside it: the cut stops short where a foot would leave the legs' reach (`proxy.proxy_speed`)."""
    runs = trials.proxy_runs
    walked = {key: trials.proxy_policies[key][FIELDS.index("speed")] for key in runs}
    optimum_speed = dict(zip(map(run_key, hc1.itertuples()), hc1["speed"]))
    kept = {key: (walked[key] - start_speed) / gain if (gain := optimum_speed[key] - start_speed) else np.nan
            for key in runs}  # an optimum at the start's speed has no gain to keep
    rows = []
    for policy, scores, thesis, rates, shares in (
            ("initial", np.array(trials.proxy_start), THESIS_TABLE_5_3["initial"], [start_speed], [np.nan]),
            (f"optimized, mean over {len(runs)} Hill Climbing 1 runs", np.array([np.mean(v) for v in runs.values()]),
             THESIS_TABLE_5_3["optimized"], list(walked.values()), list(kept.values())),
            (f"optimized, the best run alone ({trials.optimum_run})", np.array(runs[trials.optimum_run]),
             THESIS_TABLE_5_3["optimized"], [walked[trials.optimum_run]], [kept[trials.optimum_run]])):
        rows.append({"policy (simulated hardware proxy)": policy, "values": len(scores),
                     "mm/s": scores.mean(), "sd [mm/s]": scores.std(ddof=1), "inches/s": scores.mean() / MM_PER_INCH,
                     "leg lengths/s": scores.mean() / 1000 / LEG_LENGTH, "cycle rate [Hz]": np.mean(rates),
                     "speed gain kept": np.mean(shares), "thesis mm/s (Aibo)": thesis[0],
                     "thesis inches/s": thesis[1], "thesis leg lengths/s": thesis[2],
                     "thesis speed gain kept": np.nan if np.isnan(shares[0]) else proxy.SPEED_KEPT})
    table = pd.DataFrame(rows)
    table["improvement"] = improvement(table["mm/s"], table["mm/s"].iloc[0])
    table["thesis improvement"] = improvement(table["thesis mm/s (Aibo)"], table["thesis mm/s (Aibo)"].iloc[0])
    return table


def optima_limits(grid: pd.DataFrame, trials: Chapter5Trials) -> pd.DataFrame:
    """Return, per algorithm, model and parameter, in how many runs the best policy cannot move a quarter
    epsilon down or up without leaving the space, and what stops it (reach, control range, the box)."""
    best = optima(grid, trials)
    rows = []
    for (algorithm, model), runs in best.groupby(["algorithm", "model"], sort=False):
        for field in FIELDS:
            row = {"algorithm": algorithm, "model": model, "parameter": field, "runs": len(runs)}
            for direction in ("down", "up"):
                stops = Counter(trials.limits[run_key(r)][field][direction] for r in runs.itertuples())
                stops.pop("", None)
                row[f"stopped {direction}"] = sum(stops.values())
                row[f"{direction}: by"] = ", ".join(f"{name} ({count})" for name, count in stops.most_common())
            rows.append(row)
    return pd.DataFrame(rows)


def optimum_neighbourhood(data: Neighbourhood) -> pd.DataFrame:
    """Return, per scanned optimum and parameter, where the optimum sits along it on each side: "falls" (the
    nearest neighbour that one of the side's steps reaches scores lower, paired on common trials), "rises" (a
    neighbour scores higher by more than twice its paired standard error), "rises, not a crawl" (so, but that
    neighbour has two or more feet up CRAWL_LIMIT of the time or more: the chapter's rule refuses it), "flat"
    (neither), or the limit that refuses the first step ("reach", "control range", "the box"); and whether the
    parameter is interior (falls on both sides)."""
    rows = []
    for key, entry in data.runs.items():
        own = np.array(entry.own)
        run = RunKey.parse(key)
        for field, steps in entry.steps.items():
            row = {"run": key, "algorithm": run.learner, "model": run.model, "seed": run.seed, "parameter": field}
            up = entry.two_feet_up.get(field, {})
            for side, sign in (("down", -1), ("up", 1)):
                names = [str(sign * abs(k)) for k in sorted({abs(k) for k in data.steps})]
                row[side] = _side(own, [steps[name] for name in names], [up.get(name, 0.0) for name in names])
            row["interior"] = row["down"] == row["up"] == "falls"
            rows.append(row)
    return pd.DataFrame(rows)


def _side(own: np.ndarray, steps: list, two_feet_up: list[float]) -> str:
    """Return what one side of an optimum's scan says, its steps nearest first, with each walked step's share of
    time with two or more feet up (see `optimum_neighbourhood`)."""
    if isinstance(steps[0], str):
        return steps[0]
    verdict = "flat"
    for scores, up in zip(steps, two_feet_up):
        if isinstance(scores, str):
            break
        difference = np.array(scores) - own
        error = difference.std(ddof=1) / np.sqrt(len(difference)) if len(difference) > 1 else 0.0
        if difference.mean() > 2 * error and difference.mean() > 0:
            return "rises" if up < CRAWL_LIMIT else "rises, not a crawl"
        if difference.mean() < 0:
            verdict = "falls"
    return verdict


def neighbourhood_summary(data: Neighbourhood) -> pd.DataFrame:
    """Return, per algorithm, model and parameter, how many scanned optima are interior, and on each side how many
    fall, rise, stay flat or are refused (by reach, the control range or the box)."""
    table = optimum_neighbourhood(data)
    rows = []
    for (algorithm, model, field), runs in table.groupby(["algorithm", "model", "parameter"], sort=False):
        row = {"algorithm": algorithm, "model": model, "parameter": field, "runs": len(runs),
               "interior": int(runs.interior.sum())}
        for side in ("down", "up"):
            row[side] = ", ".join(f"{name} ({count})" for name, count in Counter(runs[side]).most_common())
        rows.append(row)
    return pd.DataFrame(rows)


# What a seed contributes (CHAPTER5_RULES): its optimum's re-scored speed, on the proxy, its distance from Hill
# Climbing 1's region, the memo timing's seconds, or one of its optimum's parameters (the start's, for the start).
# From the re-scored curves: "curve mean" (the current policy's re-scored speed averaged over the sampled
# iterations) and "late gain" (its gain from LATE_ITERATION to the last); from the grid: "trials" (simulated).
# "distance": a run's optimum from Hill Climbing 1's region (the mean of its other runs' optima) in epsilons;
# "closest approach": the nearest any policy a Policy Gradient 1 run held came to that region.
# "proxy leg lengths/s": on the proxy in leg lengths per second ("thesis": the thesis's 0.75 on the Aibo, as a group).
# "last score" and "score at 120": the re-scored curve's mean at the last sampled iteration and at LATE_ITERATION.
LATE_ITERATION = 120  # "the completely greedy versions remain stuck in local optima after 120 iterations" (5.1.1)
MEASURES = ("best", "on the proxy", "distance", "closest approach", "seconds", "curve mean", "late gain", "trials",
            "proxy leg lengths/s", "last score", f"score at {LATE_ITERATION}", *FIELDS)


def group(learner_name: str, model: str = "", measure: str = "best") -> Group:
    """Return the claim group of a chapter-5 learner's runs on a model ("start": the initial gait, no model), by
    what each seed contributes (MEASURES)."""
    if learner_name == "thesis":
        if model or measure != "proxy leg lengths/s":
            raise ValueError(f"the thesis's group is its hardware speed, 'proxy leg lengths/s', got {measure!r}")
        return Group("chapter5", "thesis", "", measure=measure, label="thesis: 0.75 leg lengths/s on the Aibo")
    if learner_name == "start":
        if model or measure not in ("best", "on the proxy", *FIELDS):
            raise ValueError(f"the start is one group per measure 'best', 'on the proxy' or a parameter "
                             f"{list(FIELDS)}, got {model!r}, {measure!r}")
        return Group("chapter5", "start", "", measure=measure, label="start" + ("" if measure == "best" else
                                                                                 f" {measure}"))
    if learner_name not in THESIS_LEARNERS or model not in MODELS or measure not in MEASURES:
        raise ValueError(f"chapter 5 has no group {learner_name!r}, {model!r}, {measure!r}: its learners are "
                         f"{list(THESIS_LEARNERS)}, models {list(MODELS)}, measures {list(MEASURES)}")
    label = f"{learner_name}/{model}" + ("" if measure == "best" else f" {measure}")
    return Group("chapter5", learner_name, model, measure=measure, label=label)


def claim_groups(grid: pd.DataFrame, trials: Chapter5Trials, epsilon: np.ndarray,
                 others: dict[Group, np.ndarray] | None = None, memo_time: MemoWallTime | None = None,
                 fall_traces: dict | None = None, curves: Curves | None = None, falls_only: bool = False
                 ) -> dict[Group, np.ndarray]:
    """Return the per-seed values each rule of CHAPTER5_RULES compares, by group: from the grid (its searches
    stepping by `epsilon`) and its fresh trials, the other studies' groups (`others`: the sweeps', the fall
    regime's), the memo-table timing, and the fall regime's traces (for the tilt of policy gradient's step by its
    fallen perturbations: falls alone where `falls_only`, else every stop) and the re-scored curves."""
    best = optima(grid, trials)
    eps = np.asarray(epsilon, dtype=float)
    groups = {group("start"): np.array(trials.start), group("start", measure="on the proxy"):
              np.array(trials.proxy_start)}
    for (algorithm, model), runs in best.groupby(["algorithm", "model"], sort=False):
        runs = runs.sort_values("seed")
        groups[group(algorithm, model)] = np.array([np.mean(trials.reevaluated[run_key(r)]) for r in runs.itertuples()])
        if algorithm == "HC1":
            groups[group("HC1", model, "on the proxy")] = np.array([np.mean(trials.proxy_runs[run_key(r)])
                                                                     for r in runs.itertuples()])
            groups[group("HC1", model, "proxy leg lengths/s")] = groups[group("HC1", model, "on the proxy")] / (
                1000 * LEG_LENGTH)
            groups[group("thesis", measure="proxy leg lengths/s")] = np.full(len(runs), THESIS_TABLE_5_3["optimized"][2])
    start = grid[grid.iteration == 0][list(FIELDS)].iloc[0].to_numpy(float)  # every run's iteration 0
    for (algorithm, model), runs in grid.groupby(["algorithm", "model"], sort=False):
        groups[group(algorithm, model, "trials")] = runs.groupby("seed").new_trials.sum().sort_index().to_numpy(float)
    groups |= _curve_groups(curves)
    for model in MODELS:
        runs = best[(best.algorithm == "HC1") & (best.model == model)].sort_values("seed")
        for j, field in enumerate(FIELDS):
            groups[group("HC1", model, field)] = runs[field].to_numpy(float)
            groups[group("start", measure=field)] = np.full(len(runs), start[j])
    for model in MODELS:
        hc1 = best[(best.algorithm == "HC1") & (best.model == model)][list(FIELDS)].to_numpy() / eps
        if len(hc1) < 2:
            continue
        for algorithm in ("HC1", "PG1"):
            runs = best[(best.algorithm == algorithm) & (best.model == model)].sort_values("seed")
            points = runs[list(FIELDS)].to_numpy() / eps
            if algorithm == "HC1":  # each run against the mean of the others
                centres = (hc1.sum(axis=0) - points) / (len(hc1) - 1)
            else:
                centres = hc1.mean(axis=0)
            groups[group(algorithm, model, "distance")] = np.linalg.norm(points - centres, axis=1)
        held = grid[(grid.algorithm == "PG1") & (grid.model == model)]
        closest = held.assign(distance=np.linalg.norm(held[list(FIELDS)].to_numpy() / eps - hc1.mean(axis=0), axis=1))
        groups[group("PG1", model, "closest approach")] = closest.groupby("seed").distance.min().sort_index().to_numpy()
    for name, (algorithm, model, seeds) in sweeps.GRID_REFERENCES.items():
        runs = best[(best.algorithm == algorithm) & (best.model == model) & best.seed.isin(seeds)].sort_values("seed")
        if len(runs):
            groups[sweeps.group(name)] = np.array([np.mean(trials.reevaluated[run_key(r)]) for r in runs.itertuples()])
    groups |= others or {}
    tilts = [search_analysis.gradient_tilt(trace, np.array(trace.settings["epsilon"]), seed, falls_only)
             for (algorithm, _, seed), trace in sorted((fall_traces or {}).items()) if algorithm == "PG1"]
    if tilts:
        groups[fall_regime.group("PG1", "tilt")] = np.array([tilt for tilt, _, _ in tilts])
        groups[fall_regime.group("PG1", "tilt by chance")] = np.array([chance for _, chance, _ in tilts])
    if memo_time is not None:
        frame = pd.DataFrame(memo_time.rows)
        for (name, model), rows in frame.groupby(["learner", "model"]):
            groups[group(name, model, "seconds")] = rows.sort_values("seed").seconds.to_numpy()
    return groups


def _curve_groups(curves: Curves | None) -> dict[Group, np.ndarray]:
    """Return per learner and model, by seed, the re-scored curve's mean over its sampled iterations and its gain
    from LATE_ITERATION to the last (the `curves` measurement)."""
    per = {}
    for key, curve in (curves.curves if curves else {}).items():
        run = RunKey.parse(key)
        scores = np.array(curve.scores).mean(axis=1)
        iterations = curve.iterations
        at = scores[iterations.index(LATE_ITERATION)] if LATE_ITERATION in iterations else np.nan
        per.setdefault((run.learner, run.model), []).append((run.seed, scores.mean(), scores[-1], at))
    groups = {}
    for (algorithm, model), rows in per.items():
        rows.sort()
        groups[group(algorithm, model, "curve mean")] = np.array([mean for _, mean, _, _ in rows])
        last, at = np.array([row[2] for row in rows]), np.array([row[3] for row in rows])
        if not np.isnan(at).any():
            groups[group(algorithm, model, "late gain")] = last - at
            groups[group(algorithm, model, "last score")] = last
            groups[group(algorithm, model, f"score at {LATE_ITERATION}")] = at
    return groups


@dataclass(frozen=True)
class Chapter5Trials(Optima):
    """Chapter 5's fresh trials: the start's, every run's optimum's (`Optima`, by run key), what stops a small step
    from each optimum, and the transfer of Hill Climbing 1's optima to the hardware proxy."""

    start: list[float]  # speed [mm/s], one per trial
    limits: dict[str, dict[str, dict[str, str]]]  # per run, parameter and direction: what stops it ("" nothing)
    proxy_start: list[float]  # the start on the proxy [mm/s]
    proxy_runs: dict[str, list[float]]  # each Hill Climbing 1 optimum on the proxy, its speed cut [mm/s]
    proxy_falls: dict[str, int]  # falls on the proxy: "start" and per run
    proxy_policies: dict[str, list[float]]  # the policies walked on the proxy (FIELDS' order)
    optimum: list[float]  # chapter 5's optimum: the best Hill Climbing 1 run's (FIELDS' order)
    optimum_run: str
    fresh_trials: int
    proxy_trials: int
    seed: int


def fresh_trials_of(config: Config, grid: pd.DataFrame, trials: int, seed: int,
                    proxy_trials: int | None = None, by_rescored_mean: bool = False) -> Chapter5Trials:
    """Return fresh trials of the start (4 x `trials`) and of every run's optimum (`trials` each): speed, the time
    with two or more feet up, falls; what a small step from each optimum runs into (the limits active there); and
    on the hardware proxy (`proxy_trials` each, default 2 x `trials`) the start and every Hill Climbing 1 run's
    optimum, its speed cut as the thesis cut it (short of where a foot would leave the legs' reach). A run's optimum
    is its best held policy that is a crawl (`rescored_optima`; where the trials keep the crawl, its best held
    policy). Chapter 5's optimum is the Hill Climbing 1 optimum of highest held score, or of highest re-scored mean
    where `by_rescored_mean` (definitions.CHAPTER5_OPTIMUM)."""
    proxy_trials = 2 * trials if proxy_trials is None else proxy_trials
    rng = np.random.default_rng(seed)
    initial = GaitParams(*config.search.start)
    with Simulator(config.simulator) as sim:
        start = sim.run([initial] * (4 * trials), fresh_seeds(rng, 4 * trials)).speed_mm_s
        chosen = rescored_optima(sim, grid, fresh_seeds(rng, trials))
        best = optima(grid, chosen)
        keys = [run_key(row) for row in best.itertuples()]
        limits = {key: space.limits_at(sim, policy) for key, policy in zip(keys, best[list(FIELDS)].to_numpy())}
    hc1 = best[best.algorithm == "HC1"]
    with Simulator(proxy.hardware_proxy(config).simulator) as proxy_sim:
        cut = np.array([proxy.proxy_speed(GaitParams(*p), initial, proxy_sim.demands).to_array()
                        for p in hc1[list(FIELDS)].to_numpy()])
        transfer = proxy_sim.run(np.concatenate([np.repeat(initial.to_array()[None], proxy_trials, axis=0),
                                                 np.repeat(cut, proxy_trials, axis=0)]),
                                 np.tile(fresh_seeds(rng, proxy_trials), 1 + len(cut)))  # common to every policy
    on_proxy = transfer.speed_mm_s.reshape(-1, proxy_trials)
    proxy_falls = transfer.fell.reshape(-1, proxy_trials).sum(axis=1)
    optimum, optimum_row = chapter5_optimum(hc1, chosen.reevaluated if by_rescored_mean else None)
    hc1_keys = [run_key(row) for row in hc1.itertuples()]
    return Chapter5Trials(
        **run_fields(chosen), not_a_crawl=chosen.not_a_crawl, start=start.tolist(), limits=limits,
        proxy_start=on_proxy[0].tolist(), proxy_runs=dict(zip(hc1_keys, on_proxy[1:].tolist())),
        proxy_falls={"start": int(proxy_falls[0]), **dict(zip(hc1_keys, proxy_falls[1:].tolist()))},
        proxy_policies=dict(zip(hc1_keys, cut.tolist())), optimum=optimum.to_array().tolist(),
        optimum_run=run_key(optimum_row), fresh_trials=trials, proxy_trials=proxy_trials, seed=seed)


def chapter5_optimum(hc1: pd.DataFrame, reevaluated: dict[str, list[float]] | None = None
                     ) -> tuple[GaitParams, pd.Series]:
    """Return chapter 5's optimum among Hill Climbing 1's optima (`optima`'s rows) and its row: the one of highest
    held score, or given their fresh trials (`reevaluated`, by run key) the one of highest re-scored mean
    (definitions.CHAPTER5_OPTIMUM)."""
    if reevaluated is None:
        return best_policy(hc1)
    optimum, row = best_policy(hc1.assign(score=[np.mean(reevaluated[run_key(r)]) for r in hc1.itertuples()]))
    return optimum, hc1.loc[row.name]


def chapter5_tables(store: str | Path, trials: Chapter5Trials, scan: Neighbourhood, any_gait: RunTrials) -> dict[str, pd.DataFrame]:
    """Return section 5.1's tables (notebook 05) by file name, from the grid store, its fresh trials, the scan
    of its optima's neighbourhoods and its best held policies of any gait."""
    grid, start = load_grid(store), GaitParams(*store_config(store).search.start)
    return {"table5-1_best_scores": table_5_1(grid, trials, any_gait),
            "table5-2_parameters": table_5_2(grid, trials, start, np.array(store_config(store).search.epsilon)),
            "table5-3_transfer_to_proxy": table_5_3(trials, optima(grid, trials).query("algorithm == 'HC1'"),
                                                      start.speed),
            "optima_limits": optima_limits(grid, trials),
            "optima_neighbourhood": neighbourhood_summary(scan)}


def analysis_tables(store: str | Path, trials: Chapter5Trials, others: dict[Group, np.ndarray] | None = None,
                    memo_time: MemoWallTime | None = None, fall_store: str | Path | None = None,
                    curves: Curves | None = None, fall_share: float = 0.0) -> dict[str, pd.DataFrame]:
    """Return section 5.2's tables (notebook 06) by file name, from the grid store, its fresh trials, the other
    studies' claim groups (the sweeps', the fall regime's), the memo-table timing (whose own table is
    `memo_wall_time_table`), the fall regime's store and the re-scored curves; the claims are decided by
    CHAPTER5_RULES, a claim on the fall regime's runs only where its perturbations fell at least `fall_share` of
    the time (definitions.FALL_CLAIMS)."""
    grid, traces = load_grid(store), load_traces(store)
    epsilon = np.array(traces[next(iter(traces))].settings["epsilon"])
    fall_traces = {} if fall_store is None else finished_traces(fall_store)
    # where the trials show later falls, a fall is a fall alone (definitions.FALL), else any stop
    falls_only, fall_regime_falls_only = (store_config(path).simulator.shows_later_falls if path else False
                                          for path in (store, fall_store))
    groups = claim_groups(grid, trials, epsilon, others, memo_time, fall_traces, curves, fall_regime_falls_only)
    tables = {"falls_during_search": search_analysis.falls_during_search(traces),
              "gradient_tilt_from_falls": search_analysis.gradient_tilt_from_falls(traces, epsilon, falls_only),
              "space_boundary": search_analysis.space_boundary(traces),
              "hill_climbing_versions": search_analysis.hill_climbing_versions(grid),
              "learning_speed": search_analysis.learning_speed(grid),
              "memo_table_savings": search_analysis.memo_table_savings(grid),
              "policy_gradient_sweeps": sweeps.sweep_table(groups),
              "claims": claims(groups, CHAPTER5_RULES, fall_regime.fall_counts(fall_traces, fall_regime_falls_only),
                               fall_share)}
    if fall_traces:
        tables["fall_regime_falls"] = search_analysis.falls_during_search(fall_traces)
        tables["fall_regime_tilt"] = search_analysis.gradient_tilt_from_falls(fall_traces, epsilon,
                                                                              fall_regime_falls_only)
    return tables


# Chapter 5's rules, fixed here before the 10-seed rerun in the reachable gait space that they will judge.
#
# Measures. "best": each run's best held policy (Table 5.1's) re-scored on fresh trials outside the search
# budget, so the maximum of noisy scores does not bias it. "start": the initial gait re-scored the same way, one
# value per re-scoring seed. "on the proxy": the same policies re-scored on the hardware proxy (PROXY). "distance":
# the distance in epsilons (our Table 4.1) from a run's best policy to the mean of Hill Climbing 1's best policies
# on the same model (a Hill Climbing 1 run's own policy left out of that mean). "seconds": the wall time of
# Hill Climbing 1's first 50 iterations run alone (one search on the simulator, not batched with other cells;
# the measurement times Policy Gradient 1 beside it, not judged here).
# "tilt": per run, the mean angle [deg] between the gradient estimated from all perturbations and from those that
# did not fall, over the iterations where some fell; "tilt by chance": the same with as many perturbations left
# out at random from those that did not fall.
#
# Groups. "<learner>/<model>" are the chapter-5 grid's cells (SEEDS seeds, 200 iterations). The sweeps run Policy
# Gradient 1 on 5 seeds: the learning rate on the deterministic model ("PG1/eta=k", beside the grid's eta 2),
# the evaluations per policy on the nondeterministic model at an equal trial budget (6000 search trials: repeats
# 1, 3, 5 for 600, 200, 120 iterations; "PG1/repeats=k"). "fall regime": HC1 and PG1 on the deterministic model
# in a documented condition where at least 5% of perturbation trials fall, 10 seeds.
CHAPTER5_RULES = tuple(
    [Rule(f"Hill Climbing 1 beats Policy Gradient 1 ({m})", "greater", group("HC1", m), group("PG1", m), "best",
          thesis=f"{THESIS_TABLE_5_1['HC1', m]} vs {THESIS_TABLE_5_1['PG1', m]} mm/s", paired=True,
          thesis_a=THESIS_TABLE_5_1["HC1", m], thesis_b=THESIS_TABLE_5_1["PG1", m]) for m in MODELS]
    + [Rule(f"The greedy version gets stuck: {v}1 beats {v}2 ({m})", "greater", group(f"{v}1", m), group(f"{v}2", m),
            "best", thesis=f"{THESIS_TABLE_5_1[f'{v}1', m]} vs {THESIS_TABLE_5_1[f'{v}2', m]} mm/s", paired=True,
            thesis_a=THESIS_TABLE_5_1[f"{v}1", m], thesis_b=THESIS_TABLE_5_1[f"{v}2", m])
       for v in ("HC", "PG") for m in MODELS]
    + [Rule(f"Policy gradient never finds the optimized region ({m}): the nearest any of its held policies comes to "
            "Hill Climbing 1's region, against Hill Climbing 1's own spread", "greater",
            group("PG1", m, "closest approach"), group("HC1", m, "distance"), "distance [epsilons]",
            thesis="stated from the optima's parameters (Table 5.2)")
       for m in MODELS]
    + [Rule("Both models reach the same score (Hill Climbing 1)", "equivalent", group("HC1", "deterministic"),
            group("HC1", "nondeterministic"), "best", thesis="266 vs 267 mm/s", paired=True,
            thesis_a=THESIS_TABLE_5_1["HC1", "deterministic"], thesis_b=THESIS_TABLE_5_1["HC1", "nondeterministic"]),
       Rule("Hill Climbing 1 improves on the start in simulation (thesis: +297%)", "greater",
            group("HC1", "nondeterministic"), group("start"), "best", thesis="+297% (67 -> 267 mm/s)",
            thesis_a=THESIS_TABLE_5_1["HC1", "nondeterministic"], thesis_b=THESIS_INITIAL_MM_S),
       Rule("Hill Climbing 1 improves on the start on the hardware (proxy; thesis: +155%)", "greater",
            group("HC1", "nondeterministic", "on the proxy"), group("start", measure="on the proxy"), "best",
            thesis="+155% on the Aibo (41 -> 105 mm/s)", thesis_a=THESIS_TABLE_5_3["optimized"][0],
            thesis_b=THESIS_TABLE_5_3["initial"][0]),
       Rule("On the hardware the optimum walks 0.75 leg lengths/s (the proxy, nondeterministic; within 25%)",
            "equivalent", group("HC1", "nondeterministic", "proxy leg lengths/s"),
            group("thesis", measure="proxy leg lengths/s"), "leg lengths/s", margin_share=0.25,
            thesis="0.75 leg lengths/s on the Aibo (Table 5.3)"),
       Rule("No real-world difference: both models' optima transfer equally to the proxy", "equivalent",
            group("HC1", "deterministic", "on the proxy"), group("HC1", "nondeterministic", "on the proxy"), "best",
            thesis="Hill Climbing 1 found the same region with both", paired=True)]
    + [Rule(f"Hill climbing stays ahead of policy gradient over the iterations: HC{v} against PG{v}, the re-scored "
            f"curve's mean ({m})", "greater", group(f"HC{v}", m, "curve mean"), group(f"PG{v}", m, "curve mean"),
            "curve mean", thesis="hill climbing above policy gradient at every iteration (Figs. 5-1 to 5-4)",
            paired=True) for v in ("1", "2") for m in MODELS]
    + [Rule(f"The greedy version is stuck after {LATE_ITERATION} iterations: {v}1 gains more than {v}2 from there "
            f"({m}; margin 10 mm/s)", "greater", group(f"{v}1", m, "late gain"), group(f"{v}2", m, "late gain"),
            "late gain", margin=10.0, thesis="the greedy versions stop improving after about 120 iterations",
            paired=True) for v in ("HC", "PG") for m in MODELS]
    + [Rule(f"Both models learn equally per iteration ({v}1, the re-scored curve's mean)", "equivalent",
            group(f"{v}1", "deterministic", "curve mean"), group(f"{v}1", "nondeterministic", "curve mean"),
            "curve mean", thesis="the two models' curves lie together (Figs. 5-6, 5-7)", paired=True)
       for v in ("HC", "PG")]
    + [Rule(f"The memo table saves {v}'s repeated evaluations (nondeterministic over deterministic trials "
            "simulated)", "greater", group(v, "nondeterministic", "trials"), group(v, "deterministic", "trials"),
            "trials", thesis="PEGASUS's memo table answers repeated policies (section 3.3.2)", paired=True)
       for v in ("PG1", "HC1")]
    + [Rule(f"Leg speed rises: the cycle rate of Hill Climbing 1's optima over the start's ({m}; thesis: 5.5x)",
            "greater", group("HC1", m, "speed"), group("start", measure="speed"), "speed",
            thesis="2000 -> 11000 in simulation (controller units)", thesis_a=11000, thesis_b=2000) for m in MODELS]
    + [Rule(f"The stance widens: Hill Climbing 1's leg width over the start's ({m})", "greater",
            group("HC1", m, "leg_width"), group("start", measure="leg_width"), "leg_width",
            thesis="6 -> 40 (Table 5.2)", thesis_a=40, thesis_b=6) for m in MODELS]
    + [Rule(f"A much longer fore step: Hill Climbing 1's over the start's ({m})", "greater",
            group("HC1", m, "fore_step"), group("start", measure="fore_step"), "fore_step",
            thesis="20 -> 34 (Table 5.2, -20 -> -34)", thesis_a=34, thesis_b=20) for m in MODELS]
    + [Rule(f"A short aft step: Hill Climbing 1's aft step stays the start's ({m}; margin 25%)", "equivalent",
            group("HC1", m, "aft_step"), group("start", measure="aft_step"), "aft_step", margin_share=0.25,
            thesis="4 -> 5 (Table 5.2)", thesis_a=5, thesis_b=4) for m in MODELS]
    + [Rule(f"A higher learning rate does not help policy gradient (eta {k} against 2)", "not greater",
            sweeps.group(f"eta={k}"), sweeps.group("eta=2"), "best", thesis="stated, not measured",
            seeds=sweeps.SWEEP_SEEDS)
       for k in (4, 8)]
    + [Rule(f"{k} evaluation(s) per policy do no better than 3 (policy gradient, equal trials)", "not greater",
            sweeps.group(f"repeats={k}"), sweeps.group("repeats=3"), "best",
            thesis="3 used, after Kohl and Stone", seeds=sweeps.SWEEP_SEEDS) for k in (1, 5)]
    + [Rule("The memo table saves wall time (nondeterministic minus deterministic seconds, Hill Climbing 1)",
            "greater", group("HC1", "nondeterministic", "seconds"), group("HC1", "deterministic", "seconds"), "seconds",
            thesis="stated in trials, not measured in time", paired=True),
       Rule("Where perturbations fall, Hill Climbing 1 beats Policy Gradient 1", "greater", fall_regime.group("HC1"),
            fall_regime.group("PG1"), "best", thesis="the thesis's explanation of policy gradient's lag", paired=True),
       Rule("Fallen perturbations tilt policy gradient's estimate more than as many others left out", "greater",
            fall_regime.group("PG1", "tilt"), fall_regime.group("PG1", "tilt by chance"), "tilt",
            thesis="argued, not measured", paired=True)])


# Chapter 5's rules in the crawl with margin (issue 44; the study's rules under that profile, `Study.under`), each
# checked against the thesis's text: its claims as it makes them (section 5.1.1 unless said), ours labelled as ours.
# Against those above: hill climbing 2 ahead of policy gradient 2 over the iterations is gone (the thesis's
# "consistently outperforms" is said of Figs. 5-1 and 5-2, the first versions, and its own Table 5.1 has HC2 126 <
# PG2 226 mm/s nondeterministic); "stuck after 120 iterations" is decided on the greedy version alone, its re-scored
# curve at the last iteration against at LATE_ITERATION (paired, the usual margin), not against the other version;
# "a short aft step" is the thesis's, beside its much longer fore step, not our "stays the start's" (its own 4 -> 5
# is +25%); the thesis magnitudes our box cannot reach say so.
def _as_said(rule: Rule, thesis: str, **changes) -> Rule:
    return dataclasses.replace(rule, thesis=thesis, **changes)


def _margin_rule(rule: Rule) -> list[Rule]:
    """Return what a rule of CHAPTER5_RULES becomes in the crawl with margin (none, itself, or restated)."""
    claim = rule.claim
    if claim.startswith("Hill climbing stays ahead of policy gradient over the iterations: HC2"):
        return []
    if claim.startswith("Hill climbing stays ahead of policy gradient over the iterations: HC1"):
        return [_as_said(rule, "'consistently outperforms' (Figs. 5-1 and 5-2, the first versions); ours: the "
                               "re-scored curve's mean")]
    model = next((m for m in MODELS if f"({m}" in claim), "")
    if claim.startswith(f"The greedy version is stuck after {LATE_ITERATION} iterations:"):
        v = "HC" if ": HC1 gains" in claim else "PG"
        return [Rule(f"The greedy version is stuck after {LATE_ITERATION} iterations: {v}2's re-scored policy scores "
                     f"at the last iteration what it did at {LATE_ITERATION} ({model})", "equivalent",
                     group(f"{v}2", model, "last score"), group(f"{v}2", model, f"score at {LATE_ITERATION}"),
                     "late score", paired=True,
                     thesis="the completely greedy versions remain stuck in local optima after 120 iterations")]
    if claim.startswith("Policy gradient never finds the optimized region"):
        return [_as_said(rule, "stated: 'The Policy Gradient Algorithm was never able to find the expected "
                               "optimized region'")]
    if claim.startswith("Hill Climbing 1 improves on the start in simulation"):
        return [_as_said(rule, "+297% (67 -> 266 or 267 mm/s)", thesis_a=266)]
    if claim.startswith("On the hardware the optimum walks 0.75 leg lengths/s"):
        return [_as_said(rule, "0.75 leg lengths/s on the Aibo (section 5.1.2); ours in the model's leg length "
                               "(hip to toe, 0.704 m), the 25% margin ours")]
    if claim.startswith("No real-world difference"):
        return [_as_said(rule, "inferred from simulation (sections 5.2, 5.2.2), not measured on the hardware")]
    if claim.startswith("The memo table saves") and "wall time" not in claim:
        return [_as_said(rule, "PEGASUS's memo table answers repeated policies (sections 3.1.1, 5.2.2)")]
    if claim.startswith("The memo table saves wall time"):
        return [_as_said(rule, "stated: it 'speeds up the overall execution time' (sections 5.2.2, 6.3)")]
    if claim.startswith("Leg speed rises"):
        return [_as_said(rule, rule.thesis + "; our box ends at 1.6 Hz, 1.6x the start's 1 Hz, so the thesis's "
                                             "magnitude is out of its reach")]
    if claim.startswith("The stance widens"):
        return [_as_said(rule, rule.thesis + "; our box ends at 0.7 m, 2.3x the start's 0.3 m, so the thesis's "
                                             "magnitude is out of its reach")]
    if claim.startswith("A short aft step"):
        return [Rule(f"A short aft step beside a much longer fore step: Hill Climbing 1's fore step over its aft step "
                     f"({model})", "greater", group("HC1", model, "fore_step"), group("HC1", model, "aft_step"),
                     "step [m]",
                     thesis="'a short aft step distance, and a much longer forward step distance' (Table 5.2: 34 "
                            "against 5)", thesis_a=34, thesis_b=5, paired=True)]
    if claim.startswith("1 evaluation(s) per policy"):
        return [_as_said(rule, "ours: the thesis uses 3, after Kohl and Stone")]
    if claim.startswith("5 evaluation(s) per policy"):
        return [_as_said(rule, "argued in the thesis (section 5.2.1), not measured")]
    return [rule]


_MARGIN_RULES = tuple(restated for rule in CHAPTER5_RULES for restated in _margin_rule(rule))
UNDER_MARGIN = (_MARGIN_RULES, (*definitions.SIMULATION, definitions.HELD_OPTIMUM, definitions.CHAPTER5_OPTIMUM,
                                definitions.PROXY_TRANSFER, definitions.CHAPTER5_MEASURES, definitions.FALL_CLAIMS))

# What the memo table saves in wall time, not only in trials: each of MEMO_LEARNERS run alone on each model, one
# search at a time on one Simulator, the models and learners alternating seed by seed so that the machine's drift
# falls on all. Policy Gradient 1 is the learner whose trials the table answers most (its perturbations repeat
# policies); Hill Climbing 1 is the one CHAPTER5_RULES judges (fixed before the rerun).
MEMO_LEARNERS = ("HC1", "PG1")


@dataclass(frozen=True)
class MemoRun:
    """One timed run of the memo-table timing."""

    learner: str
    model: str
    seed: int
    seconds: float  # wall time
    trials: int  # simulated
    memo_hits: int  # trials the memo table answered


@dataclass(frozen=True)
class MemoWallTime:
    """The memo table's wall time: each learner's first `iterations` iterations run alone on each model."""

    learners: list[str]
    iterations: int
    threads: int  # the simulator's threads
    rows: list[MemoRun]


def memo_wall_time(config: Config, seeds, iterations: int = 50, learners=MEMO_LEARNERS) -> MemoWallTime:
    """Return, per learner, seed and model, the wall time [s], trials simulated and memo hits of the learner's first
    `iterations` iterations run alone (the cell's own seeds, as in the grid)."""
    rows = []
    with Simulator(config.simulator) as sim:
        for seed in seeds:
            for name in learners:
                for kind in MODELS:
                    run = with_cell(config, name, kind)
                    model_seed, search_seed = cell_seeds(seed)
                    model = make_model(sim, run.model, model_seed)
                    began = time.perf_counter()
                    learner(name).run(model, dataclasses.replace(run.search, iterations=iterations), search_seed)
                    rows.append(MemoRun(name, kind, int(seed), time.perf_counter() - began, model.trials_run,
                                        model.cache_hits))
    return MemoWallTime(list(learners), iterations, sim.nthread, rows)


def memo_wall_time_table(data: MemoWallTime) -> pd.DataFrame:
    """Return, per learner and model, the mean wall time, trials simulated and memo hits of the timed runs."""
    frame = pd.DataFrame(data.rows)
    table = frame.groupby(["learner", "model"], sort=False).agg(
        runs=("seed", "size"), seconds=("seconds", "mean"), sd=("seconds", "std"), trials=("trials", "mean"),
        memo_hits=("memo_hits", "mean")).reset_index()
    table["seconds per trial simulated"] = table.seconds / table.trials
    table.insert(1, "iterations", data.iterations)
    return table.rename(columns={"seconds": "wall time, mean [s]", "sd": "wall time sd [s]",
                                 "trials": "trials simulated, mean", "memo_hits": "memo hits, mean"})


def measure_trials(study: Bound, fresh_trials: int, proxy_trials: int, seed: int) -> Chapter5Trials:
    grid = load_grid(study.store(), study.config.search.iterations)
    return fresh_trials_of(study.config, grid, fresh_trials, seed, proxy_trials,
                           by_rescored_mean=study.defines(definitions.CHAPTER5_OPTIMUM))


def measure_any_gait(study: Bound) -> RunTrials:
    """Every run's best held policy, crawl or not, on the fresh trials of its crawl optimum (`trials`): what the
    search found, beside what the chapter calls its optimum, paired trial by trial."""
    grid = load_grid(study.store(), study.config.search.iterations)
    with Simulator(study.config.simulator) as sim:
        return best_held_rescored(sim, grid, study.load("trials").trial_seeds)


def measure_curves(study: Bound, every: int, trials: int, seed: int) -> Curves:
    traces = load_traces(study.store(), study.config.search.iterations)
    return rescore_curves(study.config.simulator, traces, every, trials, seed)


def measure_neighbourhood(study: Bound, learners: list[str], trials: int, seed: int) -> Neighbourhood:
    """Every named learner's optima (as `trials` chose them) scanned SCAN_STEPS epsilons along each parameter."""
    grid = load_grid(study.store(), study.config.search.iterations)
    best = optima(grid, study.load("trials"))
    best = best[best.algorithm.isin(learners)]
    search = study.config.search
    with Simulator(study.config.simulator) as sim:
        return neighbourhood(sim, {run_key(row): row[list(FIELDS)].to_numpy(float) for _, row in best.iterrows()},
                             np.array(search.epsilon), np.array(search.lower), np.array(search.upper), trials,
                             np.random.default_rng(seed))


def measure_memo_wall_time(study: Bound, learners: list[str], seeds: int, iterations: int) -> MemoWallTime:
    return memo_wall_time(study.config, range(seeds), iterations, learners)
