"""What the memo table saves in wall time, not only in trials (issue 10): Hill Climbing 1 run alone on each
model, one search at a time on one Simulator, the two models alternating seed by seed so that the machine's
drift falls on both."""

from __future__ import annotations

import dataclasses
import time

import pandas as pd

from quadlearn.experiments.config import Config, with_cell
from quadlearn.experiments.grid import cell_seeds
from quadlearn.learning.learners import learner
from quadlearn.learning.models import MODEL_KINDS, make_model
from quadlearn.simulation.trial import Simulator

LEARNER = "HC1"


def memo_wall_time(config: Config, seeds, iterations: int = 50) -> dict:
    """Return, per seed and model, the wall time [s], trials simulated and memo hits of Hill Climbing 1's first
    `iterations` iterations run alone (the cell's own seeds, as in the grid)."""
    rows = []
    with Simulator(config.simulator) as sim:
        for seed in seeds:
            for kind in MODEL_KINDS:
                run = with_cell(config, LEARNER, kind)
                model_seed, search_seed = cell_seeds(seed)
                model = make_model(sim, run.model, model_seed)
                began = time.perf_counter()
                learner(LEARNER).run(model, dataclasses.replace(run.search, iterations=iterations), search_seed)
                rows.append({"model": kind, "seed": int(seed), "seconds": time.perf_counter() - began,
                             "trials": model.trials_run, "memo_hits": model.cache_hits})
    return {"learner": LEARNER, "iterations": iterations, "threads": sim.nthread, "rows": rows}


def memo_wall_time_table(data: dict) -> pd.DataFrame:
    """Return, per model, the mean wall time, trials simulated and memo hits of the timed runs."""
    frame = pd.DataFrame(data["rows"])
    table = frame.groupby("model", sort=False).agg(runs=("seed", "size"), seconds=("seconds", "mean"),
                                                   sd=("seconds", "std"), trials=("trials", "mean"),
                                                   memo_hits=("memo_hits", "mean")).reset_index()
    table["seconds per trial simulated"] = table.seconds / table.trials
    table.insert(0, "learner", data["learner"])
    table.insert(1, "iterations", data["iterations"])
    return table.rename(columns={"seconds": "wall time, mean [s]", "sd": "wall time sd [s]",
                                 "trials": "trials simulated, mean", "memo_hits": "memo hits, mean"})
