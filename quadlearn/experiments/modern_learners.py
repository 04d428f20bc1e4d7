"""The learners past the thesis (issue 11) on chapter 5's grid: CMA-ES and TPE on both models, CMA-ES with
pycma's noise handling on the nondeterministic model only (on the deterministic model a re-evaluation is the
memo table's answer, so there is no noise to measure). Each runs chapter 5's config (200 iterations of 10 trials,
the same start, box and seeds) into a store of its own beside the grid, so the thesis's four come from the grid
and all six compare at equal trial budgets.

    python -m quadlearn.experiments.modern_learners [store]   # run (or resume) into figures/data/learners
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments.config import PROFILES, Config, override, with_cell
from quadlearn.experiments.grid import cell_seeds, run_grid
from quadlearn.learning.learners import learner
from quadlearn.learning.models import FunctionModel, make_model
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.trial import Simulator

ON_BOTH_MODELS = ("CMA", "TPE")
NONDETERMINISTIC_ONLY = ("CMA-NH",)
MODERN_LEARNERS = ON_BOTH_MODELS + NONDETERMINISTIC_ONLY


def modern_configs(config: Config, profile: str = "full") -> list[Config]:
    """Return the configs of the learners past the thesis: the chapter-5 `config` with their learners and
    models, then the profile's overrides."""
    parts = [{"grid.learners": list(ON_BOTH_MODELS)},
             {"grid.learners": list(NONDETERMINISTIC_ONLY), "grid.models": ["nondeterministic"]}]
    return [override(override(config, part), PROFILES[profile]) for part in parts]


def run_modern_learners(config: Config, store: str | Path, profile: str = "full", progress: bool = True) -> Path:
    """Run (or resume) every learner past the thesis into `store` (one store; cells differ by learner)."""
    for part in modern_configs(config, profile):
        run_grid(part, store, progress=progress)
    return Path(store)


def learner_rates(config: Config, learners, seeds, iterations: int = 10) -> dict:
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
                learner(name).run(model, dataclasses.replace(run.search, iterations=iterations), search_seed)
                rows.append({"learner": name, "seed": int(seed), "seconds": time.perf_counter() - began,
                             "trials": model.trials_run})
    return {"iterations": iterations, "threads": sim.nthread, "rows": rows}


def learner_rates_table(data: dict) -> pd.DataFrame:
    """Return, per learner, trials per second run alone (total trials over total seconds) and the ratio to
    Hill Climbing 1's in the same run."""
    frame = pd.DataFrame(data["rows"]).groupby("learner", sort=False)[["seconds", "trials"]].sum().reset_index()
    frame["trials/s"] = frame.trials / frame.seconds
    frame["of HC1's trials/s"] = frame["trials/s"] / frame.set_index("learner").loc["HC1", "trials/s"]
    return frame


def proposal_cost(config: Config, learners, iterations: int, seed: int = 0) -> dict:
    """Return, per learner, the wall time [ms] of each of `iterations` iterations spent in the learner's own
    Python (on an analytic bowl that costs next to nothing to score), and the proposals it made: what a learner
    adds to the physics per trial, as its history grows."""
    peak = GaitParams.initial().to_array() + config.search.epsilon * np.array([2, -3, 1, 4, -2, 1])
    eps = np.array(config.search.epsilon)
    rows = {}
    for name in learners:
        model = FunctionModel(lambda x: -(((x - peak) / eps) ** 2).sum(axis=1))
        trace = learner(name).run(model, dataclasses.replace(config.search, iterations=iterations), seed)
        rows[name] = {"milliseconds": (1000 * np.diff(trace.seconds)).tolist(), "proposals": trace.new_trials[1:]}
    return {"iterations": iterations, "learners": rows}


def proposal_cost_table(data: dict) -> pd.DataFrame:
    """Return, per learner, its own time per proposal [ms] over the first and the last tenth of the iterations."""
    rows = []
    for name, run in data["learners"].items():
        ms, proposals = np.array(run["milliseconds"]), np.array(run["proposals"])
        tenth = max(1, len(ms) // 10)
        rows.append({"learner": name, "iterations": len(ms),
                     "ms per proposal, first tenth": ms[:tenth].sum() / proposals[:tenth].sum(),
                     "ms per proposal, last tenth": ms[-tenth:].sum() / proposals[-tenth:].sum()})
    return pd.DataFrame(rows)


if __name__ == "__main__":
    import sys

    from quadlearn.experiments.config import default_config

    run_modern_learners(default_config(), sys.argv[1] if len(sys.argv) > 1 else "figures/data/learners")
