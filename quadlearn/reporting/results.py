"""Chapter 5's tables and claims, computed from stored data only (the grid store and the saved trial scores), so
that a test can recompute every committed table; and the fresh trials those tables need (`fresh_trials`).

The thesis's numbers are kept here as constants, beside ours, never mixed into them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments import proxy
from quadlearn.experiments.config import Config
from quadlearn.experiments.store import load_grid, load_traces
from quadlearn.learning.learners import LEARNERS, THESIS_LEARNERS
from quadlearn.learning.models import MODEL_KINDS as MODELS
from quadlearn.reporting import analysis
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.trial import Simulator

MM_PER_INCH = 25.4
THESIS_INITIAL_MM_S = 67.0  # simulated Aibo, hand-tuned gait (section 5.1.1)
THESIS_TABLE_5_1 = {("HC1", "nondeterministic"): 267, ("HC1", "deterministic"): 266,
                    ("PG1", "nondeterministic"): 236, ("PG1", "deterministic"): 236,
                    ("HC2", "nondeterministic"): 126, ("HC2", "deterministic"): 200,
                    ("PG2", "nondeterministic"): 226, ("PG2", "deterministic"): 155}
# Table 5.2 in the thesis's units (Aibo controller units) and the direction our parameter moved if we read it the
# same way: lower body, faster cycle, lower lift, longer fore step, slightly longer aft step, wider stance.
THESIS_TABLE_5_2 = {"shoulder_height": (130, 112, "lower"), "speed": (2000, 11000, "higher"),
                    "lift_height": (57, 33, "lower"), "fore_step": (-20, -34, "longer"),
                    "aft_step": (4, 5, "longer"), "leg_width": (6, 40, "wider")}
THESIS_TABLE_5_3 = {"initial": (41.0, 1.622, 0.26), "optimized": (105.0, 4.138, 0.75)}  # mm/s, inches/s, LL/s
_DIRECTION_WORDS = {"shoulder_height": ("higher", "lower"), "speed": ("higher", "lower"),
                    "lift_height": ("higher", "lower"), "fore_step": ("longer", "shorter"),
                    "aft_step": ("longer", "shorter"), "leg_width": ("wider", "narrower")}


ALGORITHMS = {name: LEARNERS[name].title for name in THESIS_LEARNERS}  # chapter 5's tables and claims


def best_policy(table: pd.DataFrame, **where) -> tuple[GaitParams, pd.Series]:
    """Return the policy with the highest held score in a `load_grid` table (optionally filtered, e.g.
    algorithm="HC1", model="deterministic") and its row."""
    for column, value in where.items():
        table = table[table[column] == value]
    if table.empty:
        raise ValueError(f"no rows match {where}")
    row = table.loc[table.score.idxmax()]
    return GaitParams(*row[list(FIELDS)].astype(float).tolist()), row


def best_per_run(grid: pd.DataFrame) -> pd.DataFrame:
    """Return one row per (algorithm, model, seed): the iteration with the highest held score."""
    rows = grid.loc[grid.groupby(["algorithm", "model", "seed"]).score.idxmax()]
    return rows.reset_index(drop=True)


def table_5_1(grid: pd.DataFrame, initial_scores: list[float], reevaluated: dict[str, list[float]]) -> pd.DataFrame:
    """Return Table 5.1: per algorithm and model, the best score over seeds, beside the thesis.

    `initial_scores`: fresh trials of the initial gait [mm/s] (the reference for improvements);
    `reevaluated`: for "algorithm/model/seed", fresh trials of that run's best policy [mm/s].
    """
    initial = float(np.mean(initial_scores))
    best = best_per_run(grid)
    rows = []
    for algorithm, title in ALGORITHMS.items():
        for model in MODELS:
            runs = best[(best.algorithm == algorithm) & (best.model == model)]
            if runs.empty:
                continue
            fresh = np.array([np.mean(reevaluated[f"{algorithm}/{model}/{seed}"]) for seed in runs.seed])
            thesis = THESIS_TABLE_5_1[(algorithm, model)]
            rows.append({
                "algorithm": title, "model": model, "seeds": len(runs),
                "best held score, mean [mm/s]": runs.score.mean(), "sd": runs.score.std(ddof=1),
                "min": runs.score.min(), "max": runs.score.max(),
                "best policy re-scored, mean [mm/s]": fresh.mean(), "re-scored sd": fresh.std(ddof=1),
                "re-scored [leg lengths/s]": fresh.mean() / 1000 / LEG_LENGTH,
                "improvement over start (re-scored)": fresh.mean() / initial,
                "thesis [mm/s]": thesis, "thesis improvement": thesis / THESIS_INITIAL_MM_S})
    return pd.DataFrame(rows)


def table_5_2(grid: pd.DataFrame, initial: GaitParams) -> pd.DataFrame:
    """Return Table 5.2: the initial and the optimal parameters of Hill Climbing 1 on both models, with the
    direction of each change in every seed beside the thesis's."""
    best = best_per_run(grid[grid.algorithm == "HC1"])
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
        moved = np.sign(np.round((values - initial.to_array()[j]) / GaitParams.EPSILON.to_array()[j], 6))
        row["ours"] = f"{up} in {int((moved > 0).sum())}, {down} in {int((moved < 0).sum())} of {len(values)} runs"
        row["thesis"] = "{} ({} -> {})".format(THESIS_TABLE_5_2[name][2], *THESIS_TABLE_5_2[name][:2])
        rows.append(row)
    return pd.DataFrame(rows)


def table_5_3(trials: dict[str, list[float]]) -> pd.DataFrame:
    """Return Table 5.3 on the simulated hardware proxy: initial vs optimized (speed cut) in three units."""
    rows = []
    for policy in ("initial", "optimized"):
        scores = np.array(trials[policy])
        thesis = THESIS_TABLE_5_3[policy]
        rows.append({"policy (simulated hardware proxy)": policy, "trials": len(scores),
                     "mm/s": scores.mean(), "sd [mm/s]": scores.std(ddof=1), "inches/s": scores.mean() / MM_PER_INCH,
                     "leg lengths/s": scores.mean() / 1000 / LEG_LENGTH, "thesis mm/s (Aibo)": thesis[0],
                     "thesis inches/s": thesis[1], "thesis leg lengths/s": thesis[2]})
    table = pd.DataFrame(rows)
    table["improvement"] = table["mm/s"] / table["mm/s"].iloc[0] - 1
    table["thesis improvement"] = table["thesis mm/s (Aibo)"] / table["thesis mm/s (Aibo)"].iloc[0] - 1
    return table


def _verdict(share: float) -> str:
    return "reproduced" if share == 1 else "partly" if share > 0 else "not reproduced"


def claims(grid: pd.DataFrame, table51: pd.DataFrame, initial: GaitParams) -> pd.DataFrame:
    """Return each claim of the thesis with our verdict and the evidence, by fixed rules stated in the evidence."""
    rescored = table51.set_index(["algorithm", "model"])["best policy re-scored, mean [mm/s]"]
    best = best_per_run(grid)
    rows = []

    def compare(better: str, worse: str) -> tuple[float, str]:
        wins = [rescored[(ALGORITHMS[better], m)] > rescored[(ALGORITHMS[worse], m)] for m in MODELS]
        text = "; ".join(f"{m}: {rescored[(ALGORITHMS[better], m)]:.0f} vs {rescored[(ALGORITHMS[worse], m)]:.0f} mm/s"
                         for m in MODELS)
        return float(np.mean(wins)), text

    share, text = compare("HC1", "PG1")
    rows.append(("Hill Climbing 1 beats Policy Gradient 1", share,
                 f"re-scored best policies, mean over seeds, HC1 vs PG1 on each model: {text}"))
    hc, hc_text = compare("HC1", "HC2")
    pg, pg_text = compare("PG1", "PG2")
    late = grid[grid.iteration > 120]
    moved = late.groupby(["algorithm", "model", "seed"])[list(FIELDS)].nunique().max(axis=1).groupby("algorithm").mean()
    stuck = ", ".join(f"{a} {moved.get(a, np.nan):.0f}" for a in ("HC1", "HC2", "PG1", "PG2"))
    rows.append(("The greedy versions (2) get stuck", (hc + pg) / 2,
                 (f"version 1 vs 2, re-scored: HC {hc_text}; PG {pg_text}. Distinct policies held after iteration "
                 f"120 (mean per run, most-changed parameter): {stuck}")))
    hc1 = best[best.algorithm == "HC1"]
    eps = GaitParams.EPSILON.to_array()
    optima = {m: hc1[hc1.model == m][list(FIELDS)].to_numpy() / eps for m in MODELS}
    start = initial.to_array() / eps
    between = np.linalg.norm(optima[MODELS[0]].mean(axis=0) - optima[MODELS[1]].mean(axis=0))
    travelled = np.mean([np.linalg.norm(o - start, axis=1).mean() for o in optima.values()])
    spread = np.mean([np.linalg.norm(o - o.mean(axis=0), axis=1).mean() for o in optima.values()])
    rows.append(("Deterministic and nondeterministic models reach the same region", float(between <= spread),
                 (f"HC1 optima, in epsilon units: the two models' mean optima lie {between:.1f} apart, runs of one model "
                 f"lie {spread:.1f} from their mean, and the optima {travelled:.1f} from the start (same region: "
                 f"apart no more than the spread within a model)")))
    sims = grid.groupby(["algorithm", "model"])[["new_trials", "measure_trials"]].sum().sum(axis=1)
    faster = [sims[(a, "deterministic")] < sims[(a, "nondeterministic")] for a in ALGORITHMS]
    ratio = ", ".join(f"{a} {sims[(a, 'deterministic')] / sims[(a, 'nondeterministic')]:.2f}" for a in ALGORITHMS)
    rows.append(("The deterministic model with its memo table runs faster", float(np.mean(faster)),
                 f"trials simulated, deterministic / nondeterministic (memo hits are free): {ratio}"))
    x0 = initial.to_array()
    wider = (hc1.leg_width.to_numpy() > x0[FIELDS.index("leg_width")])
    longer = (hc1.fore_step.to_numpy() > x0[FIELDS.index("fore_step")])
    rows.append(("The optimum has a wider stance and a longer fore step", float((wider & longer).mean()),
                 (f"HC1 best policies: wider in {wider.sum()} of {len(hc1)} runs (initial {x0[5]:.2f} m, mean optimum "
                 f"{hc1.leg_width.mean():.3f} m), longer fore step in {longer.sum()} of {len(hc1)} (initial "
                 f"{x0[3]:.2f} m, mean {hc1.fore_step.mean():.3f} m)")))
    return pd.DataFrame([{"claim": c, "verdict": _verdict(s), "evidence": e} for c, s, e in rows])


TRIALS = "chapter5_trials"  # data/chapter5_trials.json beside the tables: the fresh trials they are made from
_SEED_BOUND = 2**63


def fresh_trials(config: Config, grid: pd.DataFrame, trials: int, seed: int, proxy_trials: int | None = None) -> dict:
    """Return fresh trials [mm/s] of the start (4 x `trials`), of every run's best policy (`trials` each) and of
    the start and Hill Climbing 1's optimum (speed cut as the thesis cut it) on the hardware proxy (`proxy_trials`
    each, default 2 x `trials`)."""
    proxy_trials = 2 * trials if proxy_trials is None else proxy_trials
    rng = np.random.default_rng(seed)
    initial = GaitParams(*config.search.start)
    best = best_per_run(grid)
    policies = best[list(FIELDS)].to_numpy()
    with Simulator(config.simulator) as sim:
        start = sim.run([initial] * (4 * trials), rng.integers(0, _SEED_BOUND, size=4 * trials)).speed_mm_s
        rescored = sim.run(np.repeat(policies, trials, axis=0), rng.integers(0, _SEED_BOUND, size=len(policies) * trials))
    rescored = rescored.speed_mm_s.reshape(-1, trials)
    optimum, optimum_row = best_policy(grid, algorithm="HC1")
    on_proxy = proxy.proxy_speed(optimum, initial)
    with Simulator(proxy.hardware_proxy(config).simulator) as proxy_sim:
        transfer = proxy_sim.run([initial] * proxy_trials + [on_proxy] * proxy_trials,
                                 rng.integers(0, _SEED_BOUND, size=2 * proxy_trials))
    return {"start": start.tolist(),
            "reevaluated": {f"{r.algorithm}/{r.model}/{r.seed}": rescored[i].tolist() for i, r in enumerate(best.itertuples())},
            "proxy": {"initial": transfer.speed_mm_s[:proxy_trials].tolist(),
                      "optimized": transfer.speed_mm_s[proxy_trials:].tolist()},
            "proxy_falls": {"initial": int(transfer.fell[:proxy_trials].sum()),
                            "optimized": int(transfer.fell[proxy_trials:].sum())},
            "proxy_policy": on_proxy.to_array().tolist(), "optimum": optimum.to_array().tolist(),
            "optimum_run": f"{optimum_row.algorithm}/{optimum_row.model}/{optimum_row.seed}",
            "fresh_trials": trials, "proxy_trials": proxy_trials, "seed": seed}


def load_trials(output_dir: str | Path) -> dict:
    """Return the fresh trials that notebook 05 saved beside its tables."""
    return json.loads((Path(output_dir) / "data" / f"{TRIALS}.json").read_text())


def chapter5_tables(store: str | Path, trials: dict, initial: GaitParams) -> dict[str, pd.DataFrame]:
    """Return every table of chapter 5 (section 5.1's and 5.2's) by its file name, from a store and fresh trials."""
    grid, traces = load_grid(store), load_traces(store)
    epsilon = np.array(traces[next(iter(traces))].settings["epsilon"])
    table51 = table_5_1(grid, trials["start"], trials["reevaluated"])
    return {"table5-1_best_scores": table51, "table5-2_parameters": table_5_2(grid, initial),
            "table5-3_transfer_to_proxy": table_5_3(trials["proxy"]), "claims": claims(grid, table51, initial),
            "falls_during_search": analysis.falls_during_search(traces),
            "gradient_tilt_from_falls": analysis.gradient_tilt_from_falls(traces, epsilon),
            "policy_gradient_step_lost_to_bounds": analysis.step_lost_to_bounds(traces, epsilon),
            "learning_speed": analysis.learning_speed(grid), "memo_table_savings": analysis.memo_table_savings(grid)}
