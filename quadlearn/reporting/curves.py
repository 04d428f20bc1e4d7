"""Learning curves by one estimator for every learner: the search's current policy, re-scored on fresh trials
outside the search's budget, against the trials the search itself simulated.

A search's own held score is not comparable across learners (hill climbing holds the maximum of noisy scores,
policy gradient a mean of repeats, the deterministic model a fixed scenario). Here every sampled iteration's
current policy gets `trials` fresh nondeterministic trials, and the x axis is the cumulative count of
simulations the search ran (memo-table answers and record-only measurements excluded).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.experiments.keys import RunKey


def curve_table(data) -> pd.DataFrame:
    """Return re-scored curves (a `Curves` record, quadlearn.analysis.rescoring) as a tidy table: algorithm, model,
    seed, iteration, trials simulated, re-scored speed."""
    rows = []
    for key, curve in data.curves.items():
        run = RunKey.parse(key)
        for iteration, spent, scores in zip(curve.iterations, curve.trials_simulated, curve.scores):
            rows.append({"algorithm": run.learner, "model": run.model, "seed": run.seed, "iteration": iteration,
                         "trials simulated": spent, "re-scored [mm/s]": float(np.mean(scores))})
    return pd.DataFrame(rows)


def on_common_trials(table: pd.DataFrame, points: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Return a common trial axis (points,) and each seed's re-scored speed held there (seeds, points): the policy
    a run held after that many of its own trials (a step function), up to the shortest run's last trial."""
    limit = table.groupby("seed")["trials simulated"].max().min()
    axis = np.linspace(0, limit, points)
    held = []
    for _, run in table.groupby("seed"):
        index = np.searchsorted(run["trials simulated"].to_numpy(), axis, side="right") - 1
        held.append(run["re-scored [mm/s]"].to_numpy()[np.clip(index, 0, None)])
    return axis, np.array(held)
