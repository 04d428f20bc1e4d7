"""Section 5.2's analyses of a stored grid: falls during the search, how far they tilt policy gradient's step,
the part of its step the bounds take away, how fast each learner gets near its best, and what the memo table
saves. Each is a function of the stored traces or the `load_grid` table, so a test can recompute its table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.experiments.store import Cell
from quadlearn.learning.search import SearchTrace, gradient_step


def falls_during_search(traces: dict[Cell, SearchTrace]) -> pd.DataFrame:
    """Return, per algorithm and model, the perturbations scored, the share that fell, iterations with a fall."""
    rows = []
    for (algorithm, model, seed), trace in traces.items():
        falls = trace.perturbation_falls[1:]
        flat = np.concatenate([np.array(f, dtype=float) for f in falls]) if falls else np.zeros(0)
        rows.append({"algorithm": algorithm, "model": model, "seed": seed, "perturbations": len(flat),
                     "fell (share)": flat.mean() if len(flat) else np.nan,
                     "iterations with a fall": sum(np.any(np.array(f) > 0) for f in falls)})
    table = pd.DataFrame(rows).groupby(["algorithm", "model"])[["perturbations", "fell (share)",
                                                                 "iterations with a fall"]]
    return table.agg({"perturbations": "sum", "fell (share)": "mean", "iterations with a fall": "sum"}).reset_index()


def gradient_tilt_from_falls(traces: dict[Cell, SearchTrace], epsilon: np.ndarray) -> pd.DataFrame:
    """Return the angle between policy gradient's step with and without its fallen perturbations, where some fell."""
    angles = []
    for (algorithm, _, _), trace in traces.items():
        if not algorithm.startswith("PG"):
            continue
        for signs, scores, fell in zip(trace.perturbation_signs[1:], trace.perturbation_scores[1:],
                                       trace.perturbation_falls[1:]):
            fell, signs, scores = np.array(fell), np.array(signs), np.array(scores)
            if fell.any() and not fell.all():
                taken = gradient_step(scores, signs, epsilon, 1.0) / epsilon
                without = gradient_step(scores[fell == 0], signs[fell == 0], epsilon, 1.0) / epsilon
                norms = np.linalg.norm(taken) * np.linalg.norm(without)
                if norms > 0:
                    angles.append(np.degrees(np.arccos(np.clip(taken @ without / norms, -1, 1))))
    return pd.DataFrame([{"policy-gradient iterations with a fallen perturbation": len(angles),
                          "median tilt [deg]": np.median(angles) if angles else np.nan,
                          "largest tilt [deg]": max(angles) if angles else np.nan}])


def step_lost_to_bounds(traces: dict[Cell, SearchTrace], epsilon: np.ndarray) -> pd.DataFrame:
    """Return, per model, the mean and median share of Policy Gradient 1's step (in epsilon units) that clipping
    to the bounds took away."""
    lost = []
    for (algorithm, model, seed), trace in traces.items():
        if algorithm != "PG1":
            continue
        eta = trace.settings["eta"]
        for i in range(1, len(trace.policies)):
            intended = gradient_step(np.array(trace.perturbation_scores[i]), np.array(trace.perturbation_signs[i]),
                                     epsilon, eta) / epsilon
            actual = (np.array(trace.policies[i]) - np.array(trace.policies[i - 1])) / epsilon
            if np.linalg.norm(intended) > 0:
                lost.append({"model": model, "share of the step lost to the bounds":
                             1 - np.linalg.norm(actual) / np.linalg.norm(intended)})
    lost = pd.DataFrame(lost)
    return lost.groupby("model")["share of the step lost to the bounds"].agg(["mean", "median"]).reset_index()


def learning_speed(grid: pd.DataFrame, share: float = 0.9) -> pd.DataFrame:
    """Return, per algorithm and model (mean over seeds), the iterations and trials simulated until a run first
    held `share` of its final best score."""
    rows = []
    for (algorithm, model, seed), run in grid.groupby(["algorithm", "model", "seed"]):
        reached = run[run.best_score >= share * run.best_score.iloc[-1]].iteration.min()
        spent = (run.new_trials + run.measure_trials)[run.iteration <= reached].sum()
        rows.append({"algorithm": algorithm, "model": model, f"iterations to {share:.0%} of final best": reached,
                     "trials simulated to get there": spent})
    return pd.DataFrame(rows).groupby(["algorithm", "model"]).mean().reset_index()


def memo_table_savings(grid: pd.DataFrame) -> pd.DataFrame:
    """Return, per algorithm and model, trials simulated, memo hits and the share the memo table answered."""
    work = grid.groupby(["algorithm", "model"])[["new_trials", "memo_hits", "measure_trials"]].sum().reset_index()
    work["trials simulated"] = work.new_trials + work.measure_trials
    work["share answered by the memo table"] = work.memo_hits / (work.memo_hits + work.new_trials)
    return work
