"""Experiments behind the crawl's fixed choices (issue 10, notebook 04): which swing orders walk at which cycle
rates, and what the body's sway amplitude does at the start and at an optimum. Each study returns its raw
trials; the matching table function turns them into the table a test can recompute."""

from __future__ import annotations

import dataclasses
from itertools import permutations

import numpy as np
import pandas as pd

from quadlearn.simulation.gait import FIELDS, GaitDesign
from quadlearn.simulation.kinematics import LEGS, TOE_RADIUS
from quadlearn.simulation.trial import AIR_GAP, Simulator, SimulatorConfig, fresh_seeds


def alternating_orders() -> list[tuple[str, ...]]:
    """Return every swing order of the four legs in which front and back steps alternate (8 of the 24)."""
    return [order for order in permutations(LEGS)
            if all(order[i].startswith("front") != order[i + 1].startswith("front") for i in range(3))]


def _trials(config: SimulatorConfig, design: GaitDesign, policies: np.ndarray, seeds: np.ndarray) -> dict:
    """Return per trial: speed, fall, heading drift, the least any foot rose above standing in the trial [m], and
    the fraction of time two or more feet were off the ground."""
    with Simulator(dataclasses.replace(config, gait=design)) as sim:
        out = sim.run(policies, seeds, record=True)
    toe_height = out.recording.toe_position[..., 2] - TOE_RADIUS  # (P, T, 4) above resting on flat ground
    return {"speed_mm_s": out.speed_mm_s.tolist(), "fell": out.fell.tolist(), "heading_drift": out.heading_drift.tolist(),
            "least_foot_rise": toe_height.max(axis=1).min(axis=1).tolist(),
            "two_feet_up": out.airborne_fraction.tolist()}


def order_study(config: SimulatorConfig, start: np.ndarray, rates: list[float], seeds: int, seed: int = 0) -> dict:
    """Return raw trials of `start` walked in every alternating swing order at each cycle rate [Hz]."""
    rng = np.random.default_rng(seed)
    rows = []
    for order in alternating_orders():
        policies = np.repeat(start[None], len(rates) * seeds, axis=0)
        policies[:, FIELDS.index("speed")] = np.repeat(rates, seeds)
        trials = _trials(config, dataclasses.replace(config.gait, swing_order=order), policies,
                         fresh_seeds(rng, len(policies)))
        rows.append({"order": list(order), "rates": np.repeat(rates, seeds).tolist(), **trials})
    return {"rows": rows, "chosen": list(config.gait.swing_order)}


def order_table(data: dict) -> pd.DataFrame:
    """Return, per swing order and cycle rate, the mean speed, the falls and whether every foot left the ground."""
    rows = []
    for row in data["rows"]:
        frame = pd.DataFrame({k: row[k] for k in ("rates", "speed_mm_s", "fell", "least_foot_rise")})
        for rate, group in frame.groupby("rates"):
            rows.append({"swing order": " > ".join(leg.replace("_", " ") for leg in row["order"]),
                         "ours": row["order"] == data["chosen"], "cycle rate [Hz]": rate, "trials": len(group),
                         "speed [mm/s]": group.speed_mm_s.mean(), "falls": int(group.fell.sum()),
                         "least foot rise [m]": group.least_foot_rise.min(),
                         "every foot steps": bool((group.least_foot_rise > AIR_GAP).all())})
    return pd.DataFrame(rows)


def sway_study(config: SimulatorConfig, policies: dict[str, np.ndarray], sways: list[float], seeds: int,
               seed: int = 0) -> dict:
    """Return raw trials of each named policy at each fixed sway amplitude [m] (no acceleration cap), and the
    amplitude our design gives each policy."""
    rng = np.random.default_rng(seed)
    rows = []
    for name, policy in policies.items():
        for sway in sways:
            fixed = dataclasses.replace(config.gait, sway=sway, sway_acceleration=None)
            trials = _trials(config, fixed, np.repeat(policy[None], seeds, axis=0),
                             fresh_seeds(rng, seeds))
            rows.append({"policy": name, "sway": sway, "speed_hz": float(policy[FIELDS.index("speed")]), **trials})
    ours = {name: float(config.gait.sway_at(policy[None])[0]) for name, policy in policies.items()}
    return {"rows": rows, "ours": ours, "cap": config.gait.sway_acceleration}


def sway_table(data: dict) -> pd.DataFrame:
    """Return, per policy and sway amplitude, speed, falls, the time with two or more feet up, heading drift, foot
    rise, the commanded sideways acceleration of the sway (amplitude x (2 pi f)^2) and our design's amplitude."""
    return pd.DataFrame([{
        "policy": row["policy"], "cycle rate [Hz]": row["speed_hz"], "sway [m]": row["sway"],
        "our sway here [m]": data["ours"][row["policy"]],
        "sway acceleration [m/s^2]": row["sway"] * (2 * np.pi * row["speed_hz"]) ** 2, "trials": len(row["fell"]),
        "speed [mm/s]": np.mean(row["speed_mm_s"]), "sd [mm/s]": np.std(row["speed_mm_s"], ddof=1),
        "two or more feet up": np.mean(row["two_feet_up"]), "falls": int(np.sum(row["fell"])),
        "|heading drift| [deg]": np.mean(np.abs(row["heading_drift"])),
        "least foot rise [m]": min(row["least_foot_rise"])} for row in data["rows"]])
