"""What the rough-ground grids learned (issue 12, notebook 08): each run's optimum, those optima walked on flat
ground and on held-out bumps (`rough_terrain.transfer`) with the claims of decisions.TERRAIN_RULES, and the falls
of the searches' own perturbations on the training ground."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments.rough_terrain import BUMP_LEARNERS, ITERATIONS
from quadlearn.experiments.store import CONFIG_FILE, load_grid, store_config
from quadlearn.reporting.analysis import falls_during_search
from quadlearn.reporting.decisions import TERRAIN_RULES, mean_interval
from quadlearn.reporting.results import CRAWL_LIMIT, claims, finished_runs, finished_traces, optima, rescored_optima
from quadlearn.simulation.gait import FIELDS
from quadlearn.simulation.trial import Simulator


def learned_optima(flat_stores: list[str | Path], stores: dict[str, Path], fresh_trials: int, seed: int = 0
                   ) -> dict[str, dict[str, list[float]]]:
    """Return each finished run's optimum by group ("<gait> on <ground>, <learner>") and seed: chapter 5's rule
    (its best held crawl, re-scored on its own training ground; a trot's best held policy, as a trot has two
    feet up by design). "crawl on flat, <learner>" is that learner's nondeterministic runs from the first of
    `flat_stores` (the chapter-5 grid, then the learners' store; a missing one is skipped) that has them, for each
    of rough_terrain.BUMP_LEARNERS, read to the rough-ground grids' iteration count (rough_terrain.ITERATIONS
    where none exists yet)."""
    rng = np.random.default_rng(seed)
    budget = min((store_config(path).search.iterations for path in stores.values()), default=ITERATIONS)
    sources, taken = [], set()
    for path in flat_stores:
        if not (Path(path) / CONFIG_FILE).exists():
            continue
        flat = load_grid(path, budget)
        flat = flat[(flat.model == "nondeterministic") & flat.algorithm.isin(set(BUMP_LEARNERS) - taken)]
        flat = flat[flat.groupby(["algorithm", "seed"]).iteration.transform("max") == budget]  # got that far
        taken |= set(flat.algorithm)
        sources.append(("crawl on flat", store_config(path), flat))
    sources += [(name, store_config(path), finished_runs(path)) for name, path in stores.items()]
    learned = {}
    for name, config, grid in sources:
        if grid.empty:
            continue
        with Simulator(config.simulator) as sim:
            chosen = rescored_optima(sim, grid, fresh_trials, rng, np.inf if name.startswith("trot") else CRAWL_LIMIT)
        for row in optima(grid, chosen).itertuples():
            learned.setdefault(f"{name}, {row.algorithm}", {})[str(row.seed)] = [getattr(row, f) for f in FIELDS]
    return learned


def best_run(data: dict, group: str, ground: str) -> np.ndarray:
    """Return the optimum of `group` whose mean speed on `ground` ("flat" or "bumps") was highest in `transfer`."""
    rows = [row for row in data["rows"] if row["group"] == group and row["ground"] == ground]
    if not rows:
        raise ValueError(f"no runs of {group!r} on {ground!r}; the groups are {sorted(data['policies'])}")
    best = max(rows, key=lambda row: np.mean(row["speed"]))
    return np.array(data["policies"][group][str(best["seed"])])


def learned_parameters_table(data: dict) -> pd.DataFrame:
    """Return, per group, the mean and sd over runs of each optimum parameter: what learning on bumps changes."""
    rows = []
    for group, runs in data["policies"].items():
        policies = np.array(list(runs.values()))
        rows.append({"group": group, "runs": len(policies), **dict(zip(FIELDS, policies.mean(axis=0))),
                     **{f"{name} sd": value for name, value in zip(FIELDS, policies.std(axis=0, ddof=1))}})
    return pd.DataFrame(rows)


def transfer_table(data: dict) -> pd.DataFrame:
    """Return, per group, each run's optimum on flat ground and on held-out bumps: speeds (mean over runs of the
    mean over trials, with 95% bootstrap intervals), the share kept on bumps, and the falls."""
    frame = pd.DataFrame(data["rows"])
    frame["mean speed"] = frame.speed.map(np.mean)
    frame["fell share"] = frame.fell.map(np.mean)
    rows = []
    for group, runs in frame.groupby("group", sort=False):
        row = {"group": group, "runs": runs.seed.nunique()}
        for ground in ("flat", "bumps"):
            speeds = runs[runs.ground == ground].sort_values("seed")["mean speed"].to_numpy()
            low, high = mean_interval(speeds)
            row |= {f"{ground}, mean [mm/s]": speeds.mean(), f"{ground}, low": low, f"{ground}, high": high,
                    f"{ground}: fell (share)": runs[runs.ground == ground]["fell share"].mean()}
        row["kept on bumps (share of flat)"] = row["bumps, mean [mm/s]"] / row["flat, mean [mm/s]"]
        rows.append(row)
    return pd.DataFrame(rows)


def transfer_groups(data: dict) -> dict[str, np.ndarray]:
    """Return per-seed values of `transfer`'s runs as decisions.TERRAIN_RULES name them: "<group>/<ground>" the
    mean speed, "<group>/<ground> falls" the share of trials that fell."""
    frame = pd.DataFrame(data["rows"]).sort_values("seed")
    groups = {}
    for (group, ground), runs in frame.groupby(["group", "ground"], sort=False):
        groups[f"{group}/{ground}"] = runs.speed.map(np.mean).to_numpy()
        groups[f"{group}/{ground} falls"] = runs.fell.map(np.mean).to_numpy()
    return groups


def terrain_claims(data: dict) -> pd.DataFrame:
    """Return the claims of decisions.TERRAIN_RULES (fixed before the runs) decided on `transfer`'s runs."""
    return claims(transfer_groups(data), TERRAIN_RULES)


def search_falls(stores: dict[str, Path]) -> dict:
    """Return, per finished run of the rough-ground grids, its perturbations scored, the share that fell and the
    iterations with a fall (`analysis.falls_during_search` of that run)."""
    rows = []
    for name, path in stores.items():
        for cell, trace in finished_traces(path).items():
            row = falls_during_search({cell: trace}).iloc[0].to_dict()
            rows.append({"grid": name, "seed": int(cell[2]), **row})
    return {"rows": rows}


def search_falls_table(data: dict) -> pd.DataFrame:
    """Return, per rough-ground grid and learner, the perturbations its runs scored and the share that fell."""
    frame = pd.DataFrame(data["rows"])
    if frame.empty:
        return pd.DataFrame(columns=["grid", "algorithm", "runs", "perturbations", "fell (share)"])
    frame["fell"] = frame["fell (share)"] * frame.perturbations
    table = frame.groupby(["grid", "algorithm"], sort=False).agg(
        runs=("seed", "size"), perturbations=("perturbations", "sum"), fell=("fell", "sum"),
        iterations_with_a_fall=("iterations with a fall", "sum")).reset_index()
    table["fell (share)"] = table.fell / table.perturbations
    return table.drop(columns="fell").rename(columns={"iterations_with_a_fall": "iterations with a fall"})
