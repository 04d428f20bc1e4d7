"""Every learner of the registry at equal trial budgets (issue 11, notebook 07): final scores, the trials each
needs to reach Hill Climbing 1's score, where their optima lie, and the claims decided by MODERN_RULES.

Everything here is computed from one JSON-able record (`comparison_data`): every run's optimum re-scored on
fresh trials (chapter 5's estimator, `results.rescored_optima`), its trials simulated, and the learning curves
(the current policy re-scored against trials simulated, `curves.rescore_curves`), so a test can recompute each
table from the committed record.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.experiments.config import Config
from quadlearn.learning.learners import LEARNERS
from quadlearn.learning.models import MODEL_KINDS as MODELS
from quadlearn.reporting import curves, results
from quadlearn.reporting.decisions import BUDGET_SHARE, MODERN_RULES, SHARES, mean_interval, median_within
from quadlearn.simulation.gait import FIELDS
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.trial import Simulator

REFERENCE = "HC1"  # the learner every other is measured against


def comparison_data(config: Config, grid: pd.DataFrame, traces: dict, fresh_trials: int, curve_every: int,
                    curve_trials: int, seed: int = 0) -> dict:
    """Return the record the tables are made of, from the finished runs of every learner (`grid`, `traces`)."""
    with Simulator(config.simulator) as sim:
        chosen = results.rescored_optima(sim, grid, fresh_trials, np.random.default_rng(seed))
    best = results.optima(grid, chosen)
    keys = best.algorithm + "/" + best.model + "/" + best.seed.astype(str)
    spent = grid.groupby(["algorithm", "model", "seed"]).new_trials.sum()
    return {"optima": chosen, "policies": dict(zip(keys, best[list(FIELDS)].to_numpy().tolist())),
            "trials_simulated": {f"{a}/{m}/{s}": int(n) for (a, m, s), n in spent.items()},
            "curves": curves.rescore_curves(config.simulator, traces, curve_every, curve_trials, seed + 1),
            "epsilon": list(config.search.epsilon), "fresh_trials": fresh_trials, "seed": seed}


def _runs(data: dict) -> pd.DataFrame:
    """Return one row per run: learner, model, seed, its optimum re-scored [mm/s], trials simulated, policy."""
    rows = []
    for key, scores in data["optima"]["reevaluated"].items():
        learner, model, seed = key.split("/")
        rows.append({"learner": learner, "model": model, "seed": int(seed), "re-scored": float(np.mean(scores)),
                     "two feet up": float(np.mean(data["optima"]["two_feet_up"][key])),
                     "trials": data["trials_simulated"][key], **dict(zip(FIELDS, data["policies"][key]))})
    order = {name: k for k, name in enumerate(LEARNERS)}
    frame = pd.DataFrame(rows)
    return frame.sort_values(["model", "learner", "seed"], key=lambda c: c.map(order) if c.name == "learner" else c)


def groups(data: dict) -> dict[str, np.ndarray]:
    """Return the per-seed re-scored optima by "<learner>/<model>", as MODERN_RULES name them."""
    return {f"{learner}/{model}": runs.sort_values("seed")["re-scored"].to_numpy()
            for (learner, model), runs in _runs(data).groupby(["learner", "model"])}


def final_scores(data: dict) -> pd.DataFrame:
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


def trials_to_reach(data: dict) -> pd.DataFrame:
    """Return, per learner, model and share of Hill Climbing 1's final re-scored score (decisions.SHARES): the
    median over seeds of the trials a run had simulated when its current policy first re-scored there, its 95%
    bootstrap interval, the runs that never did, and the verdict of "at most BUDGET_SHARE of Hill Climbing 1's
    trials" (the median of its runs' trials simulated)."""
    runs, table = _runs(data), curves.curve_table(data["curves"])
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
    order = {name: k for k, name in enumerate(LEARNERS)}
    return pd.DataFrame(rows).sort_values(["model", "learner", "share of HC1's score"], kind="stable",
                                          key=lambda c: c.map(order) if c.name == "learner" else c).reset_index(drop=True)


def optimum_regions(data: dict) -> pd.DataFrame:
    """Return, per learner and model, the mean optimum per parameter and the distance in epsilons (our Table
    4.1) from each run's optimum to the mean of Hill Climbing 1's on the same model (a Hill Climbing 1 run's own
    left out), mean over seeds with its 95% interval: the same region or not."""
    runs, eps = _runs(data), np.asarray(data["epsilon"], dtype=float)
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


def modern_claims(data: dict) -> pd.DataFrame:
    """Return the claims of MODERN_RULES (fixed before the run) decided on the re-scored optima."""
    return results.claims(groups(data), MODERN_RULES)


def recommendations(data: dict) -> pd.DataFrame:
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
