"""The tables of chapters 1-4, each computed from the measurements a notebook saved (`figures/notebook_data/`).

A notebook measures (runs Q-learning, draws scenarios, simulates trials), saves the raw numbers and makes the
table from them with one of these functions, through `Artifacts.derived_table`; the manifest names the function,
so a test recomputes every table from the saved data alone. Each function takes that data (JSON: dicts, lists,
numbers) and returns the table.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def robot_facts(data: dict) -> pd.DataFrame:
    """Notebook 01: the robot's facts, as measured on the model."""
    return pd.DataFrame([{"quantity": quantity, "value": value} for quantity, value in data["facts"]])


def q_learning_convergence(data: dict) -> pd.DataFrame:
    """Notebook 02: per random MDP, Q-learning's final largest error against value iteration's Q*."""
    return pd.DataFrame([{"states": p["states"], "actions": p["actions"], "steps": data["steps"],
                          "max |Q*|": p["max_abs_q_star"], "final max |Q - Q*|": p["errors"][-1],
                          "greedy policy = optimal": p["greedy_optimal"]} for p in data["problems"]])


def russell_example(data: dict) -> pd.DataFrame:
    """Notebook 02: Q*/10 keeps the greedy policy while its values are off by 90%."""
    return pd.DataFrame([{"states": p["states"], "actions": p["actions"],
                          "max |Q*/10 - Q*|": p["max_abs_difference"],
                          "relative error": p["max_abs_difference"] / p["max_abs_q_star"],
                          "same greedy policy": p["same_greedy_policy"]} for p in data["problems"]])


def belief_update_check(data: dict) -> pd.DataFrame:
    """Notebook 02: the largest difference between the recursive belief update and brute-force Bayes."""
    return pd.DataFrame([{"histories": len(data["differences"]), "length": data["length"],
                          "largest difference": max(data["differences"])}])


def state_space_size(data: dict) -> pd.DataFrame:
    """Notebook 02: table sizes of a grid over the 12 joint angles (and 4 more state dimensions)."""
    degrees = np.array(data["joint_range_degrees"])
    rows = []
    for resolution in data["resolutions"]:
        joint_cells = np.prod(np.ceil(degrees / resolution)) ** 4
        rows.append({"grid [deg]": resolution, "joint-angle cells (12-D)": f"{joint_cells:.2e}",
                     "with 4 more dims at 10 bins": f"{joint_cells * 1e4:.2e}",
                     "actions (12-D, same grid)": f"{joint_cells:.2e}"})
    return pd.DataFrame(rows)


def pegasus_error_vs_m(data: dict) -> pd.DataFrame:
    """Notebook 03: the RMS error of the PEGASUS estimate for each number of scenarios m."""
    return pd.DataFrame({"m": data["ms"], "rms error": [np.sqrt(np.mean(np.square(e))) for e in data["errors"]]})


def pegasus_horizon_check(data: dict) -> pd.DataFrame:
    """Notebook 03: the worst truncation error at horizon H against eps/2."""
    rows = [{**row, "eps/2": row["eps"] / 2, "holds": row["worst truncation error"] <= row["eps"] / 2}
            for row in data["rows"]]
    return pd.DataFrame(rows)


def psdp_bound_check(data: dict) -> pd.DataFrame:
    """Notebook 03: eq. 3.4's smallest slack per MDP, for random and for a class policy's own baselines."""
    slacks, tight, gaps = np.array(data["slacks"]), np.array(data["tight"]), np.array(data["gaps"])
    return pd.DataFrame([{"baseline mu": name, "MDPs": int(mask.sum()), "violations": int((slacks[mask] < -1e-12).sum()),
                          "smallest slack": slacks[mask].min(), "median slack": np.median(slacks[mask]),
                          "largest eps": gaps[mask].max()}
                         for name, mask in [("random", ~tight), ("a class policy's own", tight)]])


def eq3_8_check(data: dict) -> pd.DataFrame:
    """Notebook 03: eq. 3.8's slack over random distributions and functions."""
    slacks = np.array(data["slacks"])
    return pd.DataFrame([{"checks": len(slacks), "violations": int((slacks < -1e-12).sum()),
                          "smallest slack": slacks.min()}])


def table3_1_abstraction(data: dict) -> pd.DataFrame:
    """Notebook 03: Table 3.1's abstraction: d_var is 0 for every reference and eq. 3.7 holds."""
    distances = np.array(data["distances"])
    chosen = data["chosen"]
    eps = distances.max() - distances[chosen]
    return pd.DataFrame([{"T": 1, "max d_var over references": max(data["d_vars"]), "eps (realised)": eps,
                          "eq. 3.7 holds for every reference": bool((distances[chosen] >= distances - eps - 1e-12).all())}])


def eps_and_crn_quadruped(data: dict) -> pd.DataFrame:
    """Notebook 03: the simulation's error eps on the quadruped, and the variance that common noise removes."""
    errors = np.abs(np.array(data["fresh"]) - data["deterministic"])
    crn_toy = np.var(data["toy_fresh"], ddof=1) / np.var(data["toy_shared"], ddof=1)
    a, a_other, b = (np.array(data[k]) for k in ("a", "a_other", "b"))
    crn_quadruped = np.var(a_other - b, ddof=1) / np.var(a - b, ddof=1)
    return pd.DataFrame([
        {"quantity": "deterministic score (m = 1) [mm/s]", "value": data["deterministic"]},
        {"quantity": "eps: median |nondeterministic - deterministic| [mm/s]", "value": np.median(errors)},
        {"quantity": "eps: 95th percentile [mm/s]", "value": np.percentile(errors, 95)},
        {"quantity": "eps: 95th percentile / score", "value": np.percentile(errors, 95) / data["deterministic"]},
        {"quantity": "CRN on the toy: var(diff) fresh / fixed", "value": crn_toy},
        {"quantity": "CRN on the quadruped: var(diff) fresh / fixed", "value": crn_quadruped},
    ])


def ik_check(data: dict) -> pd.DataFrame:
    """Notebook 04: the IK's round trip on reachable targets, and how often gaits ask for unreachable ones."""
    table = pd.DataFrame([{"check": row["check"], "samples": row["samples"],
                           "largest error [mm]": 1000 * row["largest_error_m"], "clipped": row["clipped"]}
                          for row in data["checks"]])
    table["policies that clip somewhere"] = ["", "", f"{data['box_policies_clipping_share']:.0%}"]
    return table


def initial_gait_score(data) -> pd.DataFrame:
    """Notebook 04: the initial gait's speed, in both units, and heading drift over its trials (an `InitialGait`
    record, quadlearn.analysis.controller); the falls; where it was measured, the same trials run whole and the
    trials that kept the crawl (to their end or their fall)."""
    columns = {"speed [mm/s]": data.speed_mm_s, "speed [leg lengths/s]": data.leg_lengths_per_s,
               "heading drift [deg]": data.heading_drift}
    if data.whole_speed_mm_s is not None:
        columns["speed, the trials run whole [mm/s]"] = data.whole_speed_mm_s
    rows = [{"quantity": name, "mean": np.mean(values), "sd": np.std(values, ddof=1), "min": np.min(values),
             "max": np.max(values)} for name, values in columns.items()]
    counts = {"falls": data.fell}
    if data.crawled is not None:
        counts["kept the crawl (to its end or its fall)"] = data.crawled
    rows += [{"quantity": name, "mean": int(np.sum(values)), "sd": np.nan, "min": np.nan, "max": np.nan}
             for name, values in counts.items()]
    return pd.DataFrame(rows)


def noise_spread(data) -> pd.DataFrame:
    """Notebook 04: the spread of one nondeterministic trial against deterministic estimates with m scenarios (a
    `NoiseSpread` record, quadlearn.analysis.controller)."""
    fresh = np.array(data.fresh)
    rows = [{"model": "nondeterministic", "scenarios m": 1, "estimates": len(fresh), "mean [mm/s]": fresh.mean(),
             "sd [mm/s]": fresh.std(ddof=1)}]
    for m, estimates in data.deterministic.items():
        estimates = np.array(estimates)
        rows.append({"model": "deterministic", "scenarios m": int(m), "estimates": len(estimates),
                     "mean [mm/s]": estimates.mean(), "sd [mm/s]": estimates.std(ddof=1)})
    table = pd.DataFrame(rows)
    table["sd expected from 1/sqrt(m)"] = fresh.std(ddof=1) / np.sqrt(table["scenarios m"])
    return table
