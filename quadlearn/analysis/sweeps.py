"""Chapter 5's sweeps around the grid (issue 10): Policy Gradient 1's learning rate and its evaluations per
policy, each a small grid of its own in a store of its own (so it resumes and is committed like the grid).

Each sweep is a set of overrides of the chapter-5 config, on SWEEP_SEEDS seeds of one model. The learning rate
runs on the deterministic model (its memo table makes a run cheap). The evaluations per policy run on the
nondeterministic model, where repeats are fresh trials, at an equal trial budget: 6000 search trials, so 1, 3
and 5 evaluations run 600, 200 and 120 iterations. A sweep's setting that equals the grid's (eta 2, repeats 3)
is not run again: its runs are the grid's cells with the same seeds.

    python -m quadlearn run sweeps      # run (or resume) every sweep into figures/studies/sweeps, then re-score them
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.analysis import definitions
from quadlearn.analysis.registry import Bound
from quadlearn.analysis.rescoring import StoreTrials, store_trials
from quadlearn.experiments.config import Config, override
from quadlearn.reporting.decisions import Group, mean_interval

SWEEP_SEEDS = 5  # seeds per setting of a sweep (5 on one model, as the issue sizes it)
_BASE = {"grid.learners": ["PG1"], "grid.seeds": list(range(SWEEP_SEEDS))}
SWEEPS = {  # in the order they run: the learning rates the rules judge first
    "eta=4": _BASE | {"grid.models": ["deterministic"], "search.eta": 4.0},
    "eta=8": _BASE | {"grid.models": ["deterministic"], "search.eta": 8.0},
    "eta=1": _BASE | {"grid.models": ["deterministic"], "search.eta": 1.0},
    "repeats=1": _BASE | {"grid.models": ["nondeterministic"], "search.repeats": 1, "search.iterations": 600},
    "repeats=5": _BASE | {"grid.models": ["nondeterministic"], "search.repeats": 5, "search.iterations": 120},
}
# The grid's own cells that stand for a sweep's reference setting: (learner, model, seeds).
GRID_REFERENCES = {"eta=2": ("PG1", "deterministic", tuple(range(SWEEP_SEEDS))),
                   "repeats=3": ("PG1", "nondeterministic", tuple(range(SWEEP_SEEDS)))}


def group(setting: str) -> Group:
    """Return the claim group of Policy Gradient 1's runs at a sweep's setting (e.g. "eta=4"; "eta=2" and
    "repeats=3" are the grid's own runs, GRID_REFERENCES)."""
    if setting not in SWEEPS and setting not in GRID_REFERENCES:
        raise ValueError(f"unknown sweep setting {setting!r}; the settings are {[*SWEEPS, *GRID_REFERENCES]}")
    models = SWEEPS[setting]["grid.models"] if setting in SWEEPS else [GRID_REFERENCES[setting][1]]
    return Group("sweeps", "PG1", models[0], variant=setting, label=f"PG1/{setting}")


# In the crawl with margin (issue 44): chapter 5's rules judge these runs.
UNDER_MARGIN = ((), (*definitions.SIMULATION, definitions.HELD_OPTIMUM))


def grids(config: Config) -> dict[str, tuple[Config, ...]]:
    return {name: (override(config, changes),) for name, changes in SWEEPS.items()}


def measure_trials(study: Bound, trials: int, seed: int) -> StoreTrials:
    """Fresh trials of every finished sweep run's optimum (`store_trials`), by sweep, learner and seed."""
    return store_trials(study.stores(), trials, seed)


def claim_groups(trials: StoreTrials) -> dict[Group, np.ndarray]:
    """Return each sweep setting's per-seed re-scored best (its runs' mean over fresh trials), by group."""
    return {group(name): np.array([np.mean(per_seed[seed]) for seed in sorted(per_seed, key=int)])
            for name, learners in trials.scores.items() for per_seed in learners.values()}


def sweep_table(groups: dict[Group, np.ndarray]) -> pd.DataFrame:
    """Return Policy Gradient 1's re-scored best per sweep setting (learning rate, evaluations per policy), with
    95% bootstrap intervals over seeds; the reference settings are the grid's own runs on the same seeds."""
    rows = []
    for setting in (*SWEEPS, *GRID_REFERENCES):
        values = groups.get(group(setting))
        if values is None:
            continue
        low, high = mean_interval(values) if len(values) > 1 else (np.nan, np.nan)
        name, _, value = setting.partition("=")
        rows.append({"setting": name, "value": float(value), "seeds": len(values),
                     "best policy re-scored, mean [mm/s]": values.mean(), "95% interval, low": low,
                     "95% interval, high": high})
    return pd.DataFrame(rows).sort_values(["setting", "value"]).reset_index(drop=True) if rows else pd.DataFrame()
