"""Section 5.2's analyses of a stored grid: falls during the search, how far they tilt policy gradient's step,
how often the reachable space cut a move back, how fast each learner gets near its best, and what the memo
table saves. Each is a function of the stored traces or the `load_grid` table, so a test can recompute its table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.experiments.store import Cell
from quadlearn.learning.search import SearchTrace, gradient_step
from quadlearn.simulation.gait import FIELDS


def _per_iteration(trace: SearchTrace, field: str) -> list[np.ndarray]:
    """Return per iteration after the start, per perturbation, a trace's share of its trials that fell ("falls") or
    that the crawl limit cut short ("cut_short"; NaN where not recorded)."""
    values = getattr(trace, f"perturbation_{field}")[1:]
    return [np.full(len(scores), np.nan) if v is None else np.array(v, dtype=float)
            for v, scores in zip(values, trace.perturbation_scores[1:])]


def _flat(rows: list[np.ndarray]) -> np.ndarray:
    return np.concatenate(rows) if rows else np.zeros(0)


def perturbation_falls(trace: SearchTrace) -> np.ndarray:
    """Return whether each perturbation trial a search scored fell (1) or not (0), over all its iterations."""
    return _flat(_per_iteration(trace, "falls"))


def perturbation_stops(trace: SearchTrace) -> list[np.ndarray]:
    """Return per iteration after the start, per perturbation, the share of its trials that stopped before their
    end: fell, or were cut short by the crawl limit, which scores a trial as a fall is scored, by the distance it
    made (thesis section 4.3); NaN where the cut-short share was not recorded (a store run under the crawl limit
    before it was kept)."""
    return [falls + cut for falls, cut in zip(_per_iteration(trace, "falls"), _per_iteration(trace, "cut_short"))]


def falls_during_search(traces: dict[Cell, SearchTrace]) -> pd.DataFrame:
    """Return, per algorithm and model, the perturbations scored, the shares that fell and that the crawl limit
    cut short (the mean over the runs that recorded it, and how many did: a run begun before the share was kept has
    none), and the iterations with a fall."""
    rows = []
    for (algorithm, model, seed), trace in traces.items():
        fell, cut = perturbation_falls(trace), _flat(_per_iteration(trace, "cut_short"))
        rows.append({"algorithm": algorithm, "model": model, "seed": seed, "perturbations": len(fell),
                     "fell (share)": fell.mean() if len(fell) else np.nan,
                     "cut short (share)": cut.mean() if len(cut) else np.nan,
                     "iterations with a fall": sum(np.any(f > 0) for f in _per_iteration(trace, "falls"))})
    table = pd.DataFrame(rows).groupby(["algorithm", "model"]).agg(**{
        "perturbations": ("perturbations", "sum"), "fell (share)": ("fell (share)", "mean"),
        "cut short (share)": ("cut short (share)", "mean"), "runs recording cuts": ("cut short (share)", "count"),
        "iterations with a fall": ("iterations with a fall", "sum")})
    return table.reset_index()


def _direction(scores: np.ndarray, signs: np.ndarray, epsilon: np.ndarray) -> np.ndarray:
    """Return policy gradient's step direction in epsilon units (unit length, or zero)."""
    return gradient_step(scores, signs, epsilon, 1.0) / epsilon


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    norms = np.linalg.norm(u) * np.linalg.norm(v)
    return float(np.degrees(np.arccos(np.clip(u @ v / norms, -1, 1)))) if norms > 0 else np.nan


def gradient_tilt(trace: SearchTrace, epsilon: np.ndarray, seed: int = 0, falls_only: bool = False
                  ) -> tuple[float, float, int]:
    """Return, over a policy-gradient run's iterations where some perturbations fell (not all; a fall here is any
    stop before the trial's end, `perturbation_stops`, or where `falls_only` a fall alone, definitions.FALL), the
    mean angle [deg] between the step from all perturbations and the step without the fallen ones; the same with as
    many perturbations left out at random from those that did not fall (the tilt by chance); and the iterations.
    NaN, NaN, 0 where the stops were not recorded."""
    rng = np.random.default_rng(seed)
    tilts, chance = [], []
    stops = _per_iteration(trace, "falls") if falls_only else perturbation_stops(trace)
    if any(np.isnan(stopped).any() for stopped in stops):
        return np.nan, np.nan, 0
    for signs, scores, fell in zip(trace.perturbation_signs[1:], trace.perturbation_scores[1:], stops):
        fell, signs, scores = fell > 0, np.array(signs), np.array(scores)
        standing = np.flatnonzero(~fell)
        if not fell.any() or fell.sum() >= len(standing):
            continue
        taken = _direction(scores, signs, epsilon)
        tilts.append(_angle(taken, _direction(scores[~fell], signs[~fell], epsilon)))
        kept = np.setdiff1d(np.arange(len(scores)), rng.choice(standing, size=int(fell.sum()), replace=False))
        chance.append(_angle(taken, _direction(scores[kept], signs[kept], epsilon)))
    return float(np.nanmean(tilts)) if tilts else np.nan, float(np.nanmean(chance)) if chance else np.nan, len(tilts)


def gradient_tilt_from_falls(traces: dict[Cell, SearchTrace], epsilon: np.ndarray, falls_only: bool = False
                             ) -> pd.DataFrame:
    """Return, per policy-gradient algorithm and model, the runs and iterations with a fallen perturbation (or,
    unless `falls_only`, one the crawl limit cut short) and the mean tilt of the step by those against the tilt by
    as many others (`gradient_tilt`)."""
    rows = []
    for (algorithm, model, seed), trace in traces.items():
        if algorithm.startswith("PG"):
            tilt, chance, iterations = gradient_tilt(trace, epsilon, seed, falls_only)
            rows.append({"algorithm": algorithm, "model": model, "seed": seed, "iterations": iterations,
                         "tilt [deg]": tilt, "tilt by chance [deg]": chance})
    frame = pd.DataFrame(rows)
    return frame.groupby(["algorithm", "model"]).agg(
        runs=("seed", "size"), **{"iterations with a fallen perturbation": ("iterations", "sum"),
                                  "mean tilt [deg]": ("tilt [deg]", "mean"),
                                  "mean tilt by chance [deg]": ("tilt by chance [deg]", "mean")}).reset_index()


def space_boundary(traces: dict[Cell, SearchTrace]) -> pd.DataFrame:
    """Return, per algorithm and model, how the reachable space met the moves: the share of perturbations drawn
    again (the thesis's moves) and how often, those left out after every redraw, the share cut back (and cut to
    nothing), how far those asked beyond the legs' reach and the controls' range, and for policy gradient the
    share of its steps cut and the mean share of a step kept."""
    rows = []
    for (algorithm, model, seed), trace in traces.items():
        kept = np.concatenate([np.array(k, dtype=float) for k in trace.perturbation_kept[1:]])
        reach = np.concatenate([np.array(r, dtype=float) for r in trace.perturbation_reach_asked[1:]])
        control = np.concatenate([np.array(c, dtype=float) for c in trace.perturbation_control_asked[1:]])
        redraws = np.concatenate([np.zeros(0)] + [np.array(r, dtype=float) for r in trace.perturbation_redraws[1:]])
        left_out = float(np.sum(trace.perturbations_left_out[1:]))
        drawn = redraws > 0
        steps = np.array(trace.step_kept[1:])
        cut = kept < 1
        rows.append({"algorithm": algorithm, "model": model, "perturbations": len(kept),
                     "drawn again": drawn.mean() if len(redraws) else 0.0,
                     "redraws when drawn again, mean": redraws[drawn].mean() if drawn.any() else np.nan,
                     "left out after every redraw": left_out / (len(kept) + left_out) if len(kept) else np.nan,
                     "cut back": cut.mean(), "cut to nothing": (kept == 0).mean(),
                     "asked beyond reach when cut, mean [mm]": 1000 * reach[cut].mean() if cut.any() else np.nan,
                     "asked beyond reach, most [mm]": 1000 * reach.max(initial=0.0),
                     "asked beyond the control range, most [share]": control.max(initial=0.0),
                     "steps cut back": (steps < 1).mean() if algorithm.startswith("PG") else np.nan,
                     "share of a step kept, mean": steps.mean() if algorithm.startswith("PG") else np.nan})
    frame = pd.DataFrame(rows)
    return frame.groupby(["algorithm", "model"]).agg(
        runs=("perturbations", "size"), perturbations=("perturbations", "sum"),
        **{name: (name, "max" if "most" in name else "mean") for name in frame.columns[3:]}).reset_index()


def hill_climbing_versions(grid: pd.DataFrame) -> pd.DataFrame:
    """Return, per model, how Hill Climbing 1 (it moves to the best perturbation even when that scores below the
    current policy) and Hill Climbing 2 (only when it scores above) differ run by run on the same seeds: the seeds
    whose traces are identical, the iteration where they first part (median over the seeds that part), the seeds
    whose best held policies (the first held at the highest score: a run's optimum where its trials keep the crawl)
    are the same, and the iterations where Hill Climbing 1's held score fell."""
    rows = []
    for model, runs in grid[grid.algorithm.isin(["HC1", "HC2"])].groupby("model"):
        parted, identical, same_best, fell, iterations = [], 0, 0, 0, 0
        for seed, run in runs.groupby("seed"):
            first = run[run.algorithm == "HC1"].sort_values("iteration")
            second = run[run.algorithm == "HC2"].sort_values("iteration")
            held = ["score", *FIELDS]  # the policy held and its score
            differs = np.flatnonzero((first[held].to_numpy() != second[held].to_numpy()).any(axis=1))
            identical += not len(differs)
            same_best += bool((first.loc[first.score.idxmax(), list(FIELDS)].to_numpy()
                               == second.loc[second.score.idxmax(), list(FIELDS)].to_numpy()).all())
            if len(differs):
                parted.append(int(first.iteration.iloc[differs[0]]))
            fell += int((np.diff(first.score.to_numpy()) < 0).sum())
            iterations += len(first) - 1
        rows.append({"model": model, "seeds": runs.seed.nunique(), "identical traces": identical,
                     "first differ, median iteration": float(np.median(parted)) if parted else np.nan,
                     "same best held policy (seeds)": same_best,
                     "HC1's held score fell (iterations)": fell, "HC1 iterations": iterations})
    return pd.DataFrame(rows)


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
