"""Chapter 5's tables and claims, computed from stored data only (the grid store and the saved trial scores), so
that a test can recompute every committed table; and the fresh trials those tables need (`fresh_trials`).

The thesis's numbers are kept here as constants, beside ours, never mixed into them.
"""

from __future__ import annotations

import json
import zlib
from collections import Counter
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments import proxy, space
from quadlearn.experiments.config import Config
from quadlearn.experiments.store import load_grid, load_traces, store_config
from quadlearn.experiments.sweeps import GRID_REFERENCES
from quadlearn.learning.learners import LEARNERS, THESIS_LEARNERS
from quadlearn.learning.models import MODEL_KINDS as MODELS
from quadlearn.reporting import analysis
from quadlearn.reporting.decisions import CHAPTER5_RULES, compare, mean_interval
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


# A single-step crawl keeps three feet on the ground: a policy the chapter calls a run's optimum must have two or
# more feet up less than this share of the time in its re-scoring trials (`fresh_trials` applies it).
CRAWL_LIMIT = 0.05


def optima(grid: pd.DataFrame, trials: dict) -> pd.DataFrame:
    """Return one row per run: its optimum, the held policy `fresh_trials` chose (the highest held score that is
    a crawl, CRAWL_LIMIT)."""
    chosen = trials["optimum_iteration"]
    keys = grid.algorithm + "/" + grid.model + "/" + grid.seed.astype(str)
    rows = grid[grid.iteration.to_numpy() == keys.map(chosen).to_numpy()]
    return rows.sort_values(["algorithm", "model", "seed"]).reset_index(drop=True)


def table_5_1(grid: pd.DataFrame, trials: dict) -> pd.DataFrame:
    """Return Table 5.1: per algorithm and model, the held score of each run's optimum (`optima`: its best held
    policy that is a crawl) over seeds and those optima re-scored
    on fresh trials (`fresh_trials`), with 95% bootstrap intervals over seeds, beside the thesis."""
    initial = float(np.mean(trials["start"]))
    best = optima(grid, trials)
    rows = []
    for algorithm, title in ALGORITHMS.items():
        for model in MODELS:
            runs = best[(best.algorithm == algorithm) & (best.model == model)]
            if runs.empty:
                continue
            keys = [_key(row) for row in runs.itertuples()]
            fresh = np.array([np.mean(trials["reevaluated"][key]) for key in keys])
            up = np.array([np.mean(trials["two_feet_up"][key]) for key in keys])
            low, high = mean_interval(fresh) if len(fresh) > 1 else (np.nan, np.nan)
            thesis = THESIS_TABLE_5_1[(algorithm, model)]
            rows.append({
                "algorithm": title, "model": model, "seeds": len(runs),
                "held score, mean [mm/s]": runs.score.mean(), "sd": runs.score.std(ddof=1),
                "min": runs.score.min(), "max": runs.score.max(),
                "re-scored, mean [mm/s]": fresh.mean(), "95% interval, low": low, "95% interval, high": high,
                "re-scored sd": fresh.std(ddof=1), "re-scored [leg lengths/s]": fresh.mean() / 1000 / LEG_LENGTH,
                "leg lengths/s, low": low / 1000 / LEG_LENGTH, "leg lengths/s, high": high / 1000 / LEG_LENGTH,
                "improvement over start (re-scored)": fresh.mean() / initial,
                "two or more feet up, worst run": up.max(), "runs whose best held policy is not a crawl":
                    sum(key in trials["not a crawl"] for key in keys), "thesis [mm/s]": thesis,
                "thesis improvement": thesis / THESIS_INITIAL_MM_S})
    return pd.DataFrame(rows)


def table_5_2(grid: pd.DataFrame, trials: dict, initial: GaitParams) -> pd.DataFrame:
    """Return Table 5.2: the initial and the optimal parameters of Hill Climbing 1 on both models, with the
    direction of each change in every seed beside the thesis's."""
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
        moved = np.sign(np.round((values - initial.to_array()[j]) / GaitParams.EPSILON.to_array()[j], 6))
        row["ours"] = f"{up} in {int((moved > 0).sum())}, {down} in {int((moved < 0).sum())} of {len(values)} runs"
        row["thesis"] = "{} ({} -> {})".format(THESIS_TABLE_5_2[name][2], *THESIS_TABLE_5_2[name][:2])
        rows.append(row)
    return pd.DataFrame(rows)


def table_5_3(trials: dict) -> pd.DataFrame:
    """Return Table 5.3 on the simulated hardware proxy: the start against the best Hill Climbing 1 policy (its
    speed cut), in three units."""
    rows = []
    for policy, scores in (("initial", trials["proxy_start"]), ("optimized", trials["proxy_runs"][trials["optimum_run"]])):
        scores = np.array(scores)
        thesis = THESIS_TABLE_5_3[policy]
        rows.append({"policy (simulated hardware proxy)": policy, "trials": len(scores),
                     "mm/s": scores.mean(), "sd [mm/s]": scores.std(ddof=1), "inches/s": scores.mean() / MM_PER_INCH,
                     "leg lengths/s": scores.mean() / 1000 / LEG_LENGTH, "thesis mm/s (Aibo)": thesis[0],
                     "thesis inches/s": thesis[1], "thesis leg lengths/s": thesis[2]})
    table = pd.DataFrame(rows)
    table["improvement"] = table["mm/s"] / table["mm/s"].iloc[0] - 1
    table["thesis improvement"] = table["thesis mm/s (Aibo)"] / table["thesis mm/s (Aibo)"].iloc[0] - 1
    return table


def optima_limits(grid: pd.DataFrame, trials: dict) -> pd.DataFrame:
    """Return, per algorithm, model and parameter, in how many runs the best policy cannot move a quarter
    epsilon down or up without leaving the space, and what stops it (reach, control range, the box)."""
    best = optima(grid, trials)
    rows = []
    for (algorithm, model), runs in best.groupby(["algorithm", "model"], sort=False):
        for field in FIELDS:
            row = {"algorithm": algorithm, "model": model, "parameter": field, "runs": len(runs)}
            for direction in ("down", "up"):
                stops = Counter(trials["limits"][_key(r)][field][direction] for r in runs.itertuples())
                stops.pop("", None)
                row[f"stopped {direction}"] = sum(stops.values())
                row[f"{direction}: by"] = ", ".join(f"{name} ({count})" for name, count in stops.most_common())
            rows.append(row)
    return pd.DataFrame(rows)


def claim_groups(grid: pd.DataFrame, trials: dict, others: dict[str, dict[str, list[float]]] | None = None,
                 memo_time: dict | None = None, fall_traces: dict | None = None) -> dict[str, np.ndarray]:
    """Return the per-seed values each decision rule names (quadlearn.reporting.decisions.CHAPTER5_RULES), from
    the grid and its fresh trials, the other stores' re-scored runs (`store_trials`: the sweeps, the fall
    regime), the memo-table timing, and the fall regime's traces (for the tilt of policy gradient's step)."""
    best = optima(grid, trials)
    eps = GaitParams.EPSILON.to_array()
    groups = {"start": np.array(trials["start"]), "start on the proxy": np.array(trials["proxy_start"])}
    for (algorithm, model), runs in best.groupby(["algorithm", "model"], sort=False):
        runs = runs.sort_values("seed")
        groups[f"{algorithm}/{model}"] = np.array([np.mean(trials["reevaluated"][_key(r)]) for r in runs.itertuples()])
        if algorithm == "HC1":
            groups[f"HC1/{model} on the proxy"] = np.array([np.mean(trials["proxy_runs"][_key(r)])
                                                             for r in runs.itertuples()])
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
            groups[f"{algorithm}/{model} distance"] = np.linalg.norm(points - centres, axis=1)
    for name, (algorithm, model, seeds) in GRID_REFERENCES.items():
        runs = best[(best.algorithm == algorithm) & (best.model == model) & best.seed.isin(seeds)].sort_values("seed")
        if len(runs):
            groups[f"{algorithm}/{name}"] = np.array([np.mean(trials["reevaluated"][_key(r)]) for r in runs.itertuples()])
    for name, per_seed in (others or {}).items():
        groups[name] = np.array([np.mean(per_seed[seed]) for seed in sorted(per_seed, key=int)])
    tilts = [analysis.gradient_tilt(trace, np.array(trace.settings["epsilon"]), seed)
             for (algorithm, _, seed), trace in sorted((fall_traces or {}).items()) if algorithm == "PG1"]
    if tilts:
        groups["PG1/fall regime tilt"] = np.array([tilt for tilt, _, _ in tilts])
        groups["PG1/fall regime tilt by chance"] = np.array([chance for _, chance, _ in tilts])
    if memo_time is not None:
        frame = pd.DataFrame(memo_time["rows"])
        for model, rows in frame.groupby("model"):
            groups[f"{memo_time['learner']}/{model} seconds"] = rows.sort_values("seed").seconds.to_numpy()
    return groups


def claims(groups: dict[str, np.ndarray], rules=CHAPTER5_RULES) -> pd.DataFrame:
    """Return every claim of `rules` (chapter 5's by default) decided by its rule (fixed before the run), with the
    effect, its 95% interval, Hedges' g and the thesis's magnitude; a rule whose groups were not measured says so."""
    rows = []
    for rule in rules:
        row = {"claim": rule.claim, "A": rule.a, "B": rule.b, "measure": rule.measure, "kind": rule.kind}
        missing = [name for name in (rule.a, rule.b) if name not in groups]
        if missing:
            rows.append(row | {"verdict": "not measured", "why": f"no runs of {' and '.join(missing)}",
                               "thesis": rule.thesis})
            continue
        a, b = groups[rule.a], groups[rule.b]
        if min(len(a), len(b)) < rule.seeds:
            rows.append(row | {"verdict": "not measured", "why": f"{len(a)} and {len(b)} values; the rule needs "
                               f"{rule.seeds} each", "thesis": rule.thesis})
            continue
        margin = rule.margin_share * abs(b.mean())
        result = compare(a, b, rule.kind, margin, min_seeds=rule.seeds)
        rows.append(row | {
            "verdict": result.verdict, "why": "", "A mean": a.mean(), "B mean": b.mean(),
            "difference (A - B)": result.difference, "95% interval, low": result.low, "95% interval, high": result.high,
            "relative to B": result.difference / b.mean() if b.mean() else np.nan, "Hedges g": result.hedges_g,
            "margin": margin, "n (A, B)": f"{result.n_a}, {result.n_b}", "thesis": rule.thesis})
    return pd.DataFrame(rows)


TRIALS = "chapter5_trials"  # data/chapter5_trials.json beside the tables: the fresh trials they are made from
_SEED_BOUND = 2**63


def _key(row) -> str:
    return f"{row.algorithm}/{row.model}/{row.seed}"


def _ranked(run: pd.DataFrame) -> list[int]:
    """Return a run's iterations in descending held score, one per distinct policy (the first time it was held)."""
    distinct = run.sort_values("iteration").drop_duplicates(list(FIELDS))
    return distinct.sort_values(["score", "iteration"], ascending=[False, True]).iteration.tolist()


def rescored_optima(sim: Simulator, grid: pd.DataFrame, trials: int, rng: np.random.Generator,
                    crawl_limit: float = CRAWL_LIMIT) -> dict:
    """Return every run's optimum and its `trials` fresh trials: its best held policy that is a crawl, found by
    re-scoring held policies in descending held score until one has two or more feet up less than `crawl_limit`
    of the time (a run with none keeps its last; a limit above 1 takes the best held policy of any gait).
    Keys: "optimum_iteration", "not a crawl" (those passed over), "reevaluated" [mm/s], "two_feet_up" and "fell",
    each by run "<learner>/<model>/<seed>"."""
    runs = {f"{a}/{m}/{s}": run for (a, m, s), run in grid.groupby(["algorithm", "model", "seed"])}
    ranked = {key: _ranked(run) for key, run in runs.items()}
    chosen, passed_over, per_run = {}, {}, {"reevaluated": {}, "two_feet_up": {}, "fell": {}}
    for rank in range(max(map(len, ranked.values()))):
        pending = [key for key in runs if key not in chosen and rank < len(ranked[key])]
        if not pending:
            break
        policies = np.array([runs[key].set_index("iteration").loc[ranked[key][rank], list(FIELDS)].to_numpy(float)
                             for key in pending])
        out = sim.run(np.repeat(policies, trials, axis=0), rng.integers(0, _SEED_BOUND, size=len(pending) * trials))
        for k, key in enumerate(pending):
            part = slice(k * trials, (k + 1) * trials)
            up = out.airborne_fraction[part]
            if up.mean() < crawl_limit or rank == len(ranked[key]) - 1:
                chosen[key] = ranked[key][rank]
                for name, field in (("reevaluated", "speed_mm_s"), ("two_feet_up", "airborne_fraction"),
                                    ("fell", "fell")):
                    per_run[name][key] = getattr(out, field)[part].tolist()
            else:
                passed_over.setdefault(key, []).append({"iteration": ranked[key][rank], "two_feet_up": up.mean()})
    return {"optimum_iteration": chosen, "not a crawl": passed_over, **per_run}


def fresh_trials(config: Config, grid: pd.DataFrame, trials: int, seed: int, proxy_trials: int | None = None) -> dict:
    """Return fresh trials of the start (4 x `trials`) and of every run's optimum (`trials` each): speed, the time
    with two or more feet up, falls; what a small step from each optimum runs into (the limits active there); and
    on the hardware proxy (`proxy_trials` each, default 2 x `trials`) the start and every Hill Climbing 1 run's
    optimum, its speed cut as the thesis cut it. A run's optimum is its best held policy that is a crawl
    (`rescored_optima`)."""
    proxy_trials = 2 * trials if proxy_trials is None else proxy_trials
    rng = np.random.default_rng(seed)
    initial = GaitParams(*config.search.start)
    with Simulator(config.simulator) as sim:
        start = sim.run([initial] * (4 * trials), rng.integers(0, _SEED_BOUND, size=4 * trials)).speed_mm_s
        chosen = rescored_optima(sim, grid, trials, rng)
        best = optima(grid, chosen)
        keys = [_key(row) for row in best.itertuples()]
        limits = {key: space.limits_at(sim, policy) for key, policy in zip(keys, best[list(FIELDS)].to_numpy())}
    hc1 = best[best.algorithm == "HC1"]
    cut = np.array([proxy.proxy_speed(GaitParams(*p), initial).to_array() for p in hc1[list(FIELDS)].to_numpy()])
    with Simulator(proxy.hardware_proxy(config).simulator) as proxy_sim:
        transfer = proxy_sim.run(np.concatenate([np.repeat(initial.to_array()[None], proxy_trials, axis=0),
                                                 np.repeat(cut, proxy_trials, axis=0)]),
                                 rng.integers(0, _SEED_BOUND, size=(1 + len(cut)) * proxy_trials))
    on_proxy = transfer.speed_mm_s.reshape(-1, proxy_trials)
    proxy_falls = transfer.fell.reshape(-1, proxy_trials).sum(axis=1)
    optimum, optimum_row = best_policy(hc1)
    hc1_keys = [_key(row) for row in hc1.itertuples()]
    return {"start": start.tolist(), **chosen, "limits": limits, "proxy_start": on_proxy[0].tolist(),
            "proxy_runs": dict(zip(hc1_keys, on_proxy[1:].tolist())),
            "proxy_falls": {"start": int(proxy_falls[0]), **dict(zip(hc1_keys, proxy_falls[1:].tolist()))},
            "proxy_policies": dict(zip(hc1_keys, cut.tolist())), "optimum": optimum.to_array().tolist(),
            "optimum_run": _key(optimum_row), "fresh_trials": trials, "proxy_trials": proxy_trials, "seed": seed}


def finished_runs(store: str | Path) -> pd.DataFrame:
    """Return the `load_grid` table of the store's runs that reached its config's iteration count."""
    grid = load_grid(store)
    last = grid.groupby(["algorithm", "model", "seed"]).iteration.transform("max")
    return grid[last == store_config(store).search.iterations]


def store_trials(stores: dict[str, str | Path], trials: int, seed: int) -> dict[str, dict[str, list[float]]]:
    """Return, for each store (name -> path) and learner in it, fresh trials [mm/s] of every finished run's best
    policy by the run's seed, on the store's own simulator settings, keyed "<learner>/<name>" (e.g. "PG1/eta=4").
    Each store draws from a stream of its own (`seed` and its name), so adding a store changes no other's trials."""
    result = {}
    for name, store in stores.items():
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        best = best_per_run(finished_runs(store))
        if best.empty:
            continue
        with Simulator(store_config(store).simulator) as sim:
            scores = sim.run(np.repeat(best[list(FIELDS)].to_numpy(), trials, axis=0),
                             rng.integers(0, _SEED_BOUND, size=len(best) * trials)).speed_mm_s.reshape(-1, trials)
        for row, values in zip(best.itertuples(), scores.tolist()):
            result.setdefault(f"{row.algorithm}/{name}", {})[str(row.seed)] = values
    return result


def sweep_table(groups: dict[str, np.ndarray]) -> pd.DataFrame:
    """Return Policy Gradient 1's re-scored best per sweep setting (learning rate, evaluations per policy), with
    95% bootstrap intervals over seeds; the reference settings are the grid's own runs on the same seeds."""
    rows = []
    for name in sorted(name for name in groups if name.startswith(("PG1/eta=", "PG1/repeats="))):
        values = groups[name]
        low, high = mean_interval(values) if len(values) > 1 else (np.nan, np.nan)
        setting, _, value = name.removeprefix("PG1/").partition("=")
        rows.append({"setting": setting, "value": float(value), "seeds": len(values),
                     "best policy re-scored, mean [mm/s]": values.mean(), "95% interval, low": low,
                     "95% interval, high": high})
    return pd.DataFrame(rows).sort_values(["setting", "value"]).reset_index(drop=True) if rows else pd.DataFrame()


def load_trials(output_dir: str | Path, name: str = TRIALS) -> dict:
    """Return fresh trials a notebook saved beside its tables (default: notebook 05's)."""
    return json.loads((Path(output_dir) / "data" / f"{name}.json").read_text())


def chapter5_tables(store: str | Path, trials: dict) -> dict[str, pd.DataFrame]:
    """Return section 5.1's tables (notebook 05) by file name, from the grid store and its fresh trials."""
    grid = load_grid(store)
    return {"table5-1_best_scores": table_5_1(grid, trials),
            "table5-2_parameters": table_5_2(grid, trials, GaitParams(*store_config(store).search.start)),
            "table5-3_transfer_to_proxy": table_5_3(trials), "optima_limits": optima_limits(grid, trials)}


def finished_traces(store: str | Path) -> dict:
    """Return the traces of the store's runs that reached its config's iteration count."""
    iterations = store_config(store).search.iterations
    return {cell: trace for cell, trace in load_traces(store).items() if trace.iterations == iterations}


def analysis_tables(store: str | Path, trials: dict, others: dict | None = None, memo_time: dict | None = None,
                    fall_store: str | Path | None = None) -> dict[str, pd.DataFrame]:
    """Return section 5.2's tables (notebook 06) by file name, from the grid store, its fresh trials, the other
    stores' re-scored runs (`store_trials`), the memo-table timing (whose own table is
    memo_timing.memo_wall_time_table) and the fall regime's store; the claims are decided by CHAPTER5_RULES."""
    grid, traces = load_grid(store), load_traces(store)
    epsilon = np.array(traces[next(iter(traces))].settings["epsilon"])
    fall_traces = {} if fall_store is None else finished_traces(fall_store)
    groups = claim_groups(grid, trials, others, memo_time, fall_traces)
    tables = {"falls_during_search": analysis.falls_during_search(traces),
              "gradient_tilt_from_falls": analysis.gradient_tilt_from_falls(traces, epsilon),
              "space_boundary": analysis.space_boundary(traces), "learning_speed": analysis.learning_speed(grid),
              "memo_table_savings": analysis.memo_table_savings(grid), "policy_gradient_sweeps": sweep_table(groups),
              "claims": claims(groups)}
    if fall_traces:
        tables["fall_regime_falls"] = analysis.falls_during_search(fall_traces)
        tables["fall_regime_tilt"] = analysis.gradient_tilt_from_falls(fall_traces, epsilon)
    return tables
