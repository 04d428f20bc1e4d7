"""Where the gait's parameters stop meaning what they say (issue 10): the legs' reach, and the actuators' control
range where the simulator makes it a limit (`SimulatorConfig.control_limit`; by default it is physics, and only
recorded). For a policy, each parameter is scanned across the box with the others held, and the interval around
the policy's own value is found where the policy stays reachable (quadlearn.simulation.reach); each end says which
limit ends it, and the scan keeps how far the feed-forward asks beyond the control range at every value."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd

from quadlearn.simulation.gait import BOUND_REASONS, ENCLOSES, FIELDS, UNCOMPENSATED_EPSILON, UNITS, GaitParams
from quadlearn.simulation.reach import REACH_TOLERANCE
from quadlearn.simulation.trial import Simulator, SimulatorConfig, fresh_seeds

# The small step per parameter [m, Hz] with which `limits_at` asks what lies just past a policy: a quarter of the
# uncompensated controller's epsilons (the searches stepped by them when the reachable space was first mapped).
PROBE_STEP = np.asarray(UNCOMPENSATED_EPSILON) / 4
SHOULDER_STEP = 0.01  # [m]: a start that the space does not reach has its shoulder height moved in these steps


def limits_study(sim: Simulator, policies: dict[str, np.ndarray], points: int = 81) -> dict:
    """Return, per named policy and parameter, the scanned values across the box and their reach and control
    excess (one batch, no physics)."""
    low, high = GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array()
    rows, batch = [], []
    for name, policy in policies.items():
        for j, field in enumerate(FIELDS):
            values = np.unique(np.append(np.linspace(low[j], high[j], points), policy[j]))
            scanned = np.repeat(policy[None], len(values), axis=0)
            scanned[:, j] = values
            batch.append(scanned)
            rows.append({"policy": name, "parameter": field, "own": float(policy[j]), "values": values.tolist()})
    demands = sim.demands(np.concatenate(batch))
    start = 0
    for row in rows:
        n = len(row["values"])
        row["reach_excess"] = demands.reach_excess[start:start + n].tolist()
        row["control_excess"] = demands.control_excess[start:start + n].tolist()
        start += n
    return {"rows": rows, "reach_tolerance": REACH_TOLERANCE, "control_tolerance": sim.config.control_limit}


def _beyond(control_excess, limit: float | None):
    """Return where a control excess breaks the control limit (nowhere if there is none)."""
    return np.asarray(control_excess) > (np.inf if limit is None else limit)


def _end(values, fine, own: int, step: int, reach, control, data) -> tuple[float, str]:
    """Walk from the policy's own value in one direction; return the last value that keeps its meaning and why
    the walk stops there (the box, reach or control range)."""
    k = own
    while 0 <= k + step < len(values) and fine[k + step]:
        k += step
    if not 0 <= k + step < len(values):
        return values[k], "box"
    beyond = k + step
    reasons = [name for name, bad in (("reach", reach[beyond] > data["reach_tolerance"]),
                                      ("control range", _beyond(control[beyond], data["control_tolerance"]))) if bad]
    return values[k], " and ".join(reasons)


def limits_table(data: dict) -> pd.DataFrame:
    """Return, per policy and parameter, the interval around its own value that keeps every target reachable and
    every control in range, and what ends it on each side; NaN where its own value already does not."""
    rows = []
    for row in data["rows"]:
        values, reach, control = (np.array(row[k]) for k in ("values", "reach_excess", "control_excess"))
        fine = (reach <= data["reach_tolerance"]) & ~_beyond(control, data["control_tolerance"])
        own = int(np.flatnonzero(values == row["own"])[0])
        entry = {"policy": row["policy"], "parameter": row["parameter"], "unit": UNITS[row["parameter"]],
                 "own value": row["own"], "own value reachable and in range": bool(fine[own])}
        if fine[own]:
            (lowest, low_reason), (highest, high_reason) = (_end(values, fine, own, s, reach, control, data)
                                                            for s in (-1, 1))
            entry |= {"lowest": lowest, "ended below by": low_reason, "highest": highest, "ended above by": high_reason}
        else:
            entry |= {"lowest": np.nan, "ended below by": "", "highest": np.nan, "ended above by": ""}
        rows.append(entry)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class Extreme:
    """The reachable walk's lowest or highest policy along one parameter."""

    parameter: str
    side: str  # "lowest" or "highest"
    policy: list[float]  # FIELDS' order
    past_it: str  # what a small step further out asks (`limits_at`; "" nothing)


@dataclass(frozen=True)
class ReachableExtent:
    """A hit-and-run walk through the reachable part of the box (`reachable_extent`)."""

    start: list[float]
    steps: int
    walk: list[list[float]]  # the walk's policies, one per step (FIELDS' order)
    extremes: list[Extreme]


def reachable_extent(sim: Simulator, start: np.ndarray, steps: int = 1000, points: int = 41,
                     seed: int = 0) -> ReachableExtent:
    """Return a hit-and-run walk through the reachable part of the box from `start`, and, per parameter, the
    walk's lowest and highest policies with what a small step further out asks (reach, control range, box).

    Each step draws a direction (scaled by the box), finds the run of reachable points around the current policy
    on that line (`points` across half the box each way) and moves to one of them at random."""
    rng = np.random.default_rng(seed)
    low, high = GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array()
    shares = np.linspace(-0.5, 0.5, points)
    centre = points // 2
    policy, walk = np.asarray(start, dtype=float), []
    for _ in range(steps):
        direction = rng.standard_normal(len(FIELDS)) * (high - low)
        direction /= np.linalg.norm(direction / (high - low))
        line = policy + shares[:, None] * direction * np.linalg.norm(high - low) / np.sqrt(len(FIELDS))
        inside = ((line >= low) & (line <= high)).all(axis=1)
        inside[inside] = sim.demands(line[inside]).reachable
        first, last = centre, centre
        while first > 0 and inside[first - 1]:
            first -= 1
        while last < points - 1 and inside[last + 1]:
            last += 1
        policy = line[rng.integers(first, last + 1)]
        walk.append(policy)
    walk = np.array(walk)
    extremes = []
    for j, field in enumerate(FIELDS):
        for side, index in (("lowest", walk[:, j].argmin()), ("highest", walk[:, j].argmax())):
            direction = "down" if side == "lowest" else "up"
            extremes.append(Extreme(field, side, walk[index].tolist(), limits_at(sim, walk[index])[field][direction]))
    return ReachableExtent(list(map(float, start)), steps, walk.tolist(), extremes)


def limits_at(sim: Simulator, policy: np.ndarray) -> dict[str, dict[str, str]]:
    """Return, per parameter and direction ("down", "up"), what a step of PROBE_STEP from `policy` runs into:
    "" (nothing: it stays reachable), "the box", "reach", "control range" or "reach and control range"."""
    low, high = GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array()
    steps = np.diag(PROBE_STEP)
    moved = np.concatenate([policy - steps, policy + steps])  # (12, 6): every parameter down, then up
    demands = sim.demands(moved)
    limits = {}
    for k, point in enumerate(moved):
        j, direction = k % len(FIELDS), ("down", "up")[k // len(FIELDS)]
        if not (low[j] <= point[j] <= high[j]):
            reason = "the box"
        else:
            reason = " and ".join(name for name, bad in (
                ("reach", demands.reach_excess[k] > REACH_TOLERANCE),
                ("control range", _beyond(demands.control_excess[k], sim.config.control_limit))) if bad)
        limits.setdefault(FIELDS[j], {})[direction] = reason
    return limits


def bounds_table(data: ReachableExtent) -> pd.DataFrame:
    """Return, per parameter, the box's bounds and their reasons beside the reachable space's sampled extent and
    what a step past each end of it asks (our Table 4.1's bounds)."""
    rows = []
    extremes = {(e.parameter, e.side): e for e in data.extremes}
    for j, field in enumerate(FIELDS):
        row = {"parameter": field, "unit": UNITS[field]}
        for side, bound, box in (("lowest", "lower", GaitParams.LOWER), ("highest", "upper", GaitParams.UPPER)):
            extreme = extremes[field, side]
            row |= {f"{bound} (box)": getattr(box, field), f"why {bound}": BOUND_REASONS.get((field, bound), ENCLOSES),
                    f"reachable {side}": extreme.policy[j],
                    f"past the {side} asks": extreme.past_it or "nothing (the walk stopped short)"}
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class Tracking:
    """Policies walked across the reachable space: per policy, means over its fresh trials."""

    policies: list[list[float]]  # FIELDS' order
    trials: int  # per policy
    speed_mm_s: list[float]
    saturated: list[float]  # share of control samples clipped
    tracking_rms_mm: list[float]  # the toes' RMS distance from their targets
    tracking_max_mm: list[float]
    control_excess: list[float]  # how far the feed-forward asks beyond the control range
    crawled: list[float]  # share of trials that kept the crawl (`Outcome.crawled`)
    missed_steps: list[float]  # share of swings that dragged
    airborne_fraction: list[float]  # share of time with two or more feet up


def tracking_study(sim: Simulator, policies: np.ndarray, trials: int, seed: int = 0) -> Tracking:
    """Return `trials` fresh trials of each policy (P, 6), means over them: speed, the saturated share of its controls,
    the toes' tracking error, what its feed-forward asks beyond the control range, and the share of trials that kept
    the crawl (`Outcome.crawled`), with the missed steps and two or more feet up that decide it."""
    out = sim.run(np.repeat(policies, trials, axis=0), fresh_seeds(np.random.default_rng(seed), len(policies) * trials))
    per = {name: np.asarray(getattr(out, name), dtype=float).reshape(len(policies), trials).mean(axis=1).tolist()
           for name in ("speed_mm_s", "saturated", "tracking_rms_mm", "tracking_max_mm", "control_excess", "crawled",
                        "missed_steps", "airborne_fraction")}
    return Tracking(policies.tolist(), trials, **per)


def tracking_table(data: Tracking, bins: int = 5) -> pd.DataFrame:
    """Return, per cycle-rate band of the policies walked, their count, mean speed, the median and 95th percentile of
    the saturated share of controls and of the toes' RMS tracking error, and where the crawl holds: the share of
    policies whose every trial kept it (`Outcome.crawled`) and of those with a dragged foot's missed step."""
    frame = pd.DataFrame({k: getattr(data, k) for k in ("speed_mm_s", "saturated", "tracking_rms_mm",
                                                        "control_excess", "crawled", "missed_steps")})
    frame["rate"] = np.array(data.policies)[:, FIELDS.index("speed")]
    frame["band"] = pd.cut(frame.rate, bins)
    rows = []
    for band, part in frame.groupby("band", observed=True):
        rows.append({"cycle rate [Hz]": f"{band.left:.2f} to {band.right:.2f}", "policies": len(part),
                     "speed, mean [mm/s]": part.speed_mm_s.mean(),
                     "asks beyond the control range (share of policies)": (part.control_excess > 0).mean(),
                     "saturated controls, median": part.saturated.median(),
                     "saturated controls, 95th percentile": part.saturated.quantile(0.95),
                     "tracking RMS, median [mm]": part.tracking_rms_mm.median(),
                     "tracking RMS, 95th percentile [mm]": part.tracking_rms_mm.quantile(0.95),
                     "crawls in every trial (share of policies)": (part.crawled == 1).mean(),
                     "a foot drags (share of policies)": (part.missed_steps > 0).mean()})
    return pd.DataFrame(rows)


@lru_cache(maxsize=128)
def reachable_start(simulator: SimulatorConfig, start: tuple[float, ...]) -> tuple[float, ...]:
    """Return `start` if its targets are reachable under `simulator`, else with its shoulder height moved in
    SHOULDER_STEP steps, the way whose first step asks less beyond the legs' reach, until they are (the other
    parameters stay); raise ValueError if the box's shoulder range ends first."""
    policy = np.array(start, dtype=float)
    low, high = GaitParams.LOWER.shoulder_height, GaitParams.UPPER.shoulder_height
    shoulder = FIELDS.index("shoulder_height")
    with Simulator(simulator) as sim:
        moved = policy + np.outer([0, -SHOULDER_STEP, SHOULDER_STEP], np.eye(len(policy))[shoulder])
        demands = sim.demands(moved)  # the start, one step down and one step up
        step = SHOULDER_STEP if demands.reach_excess[2] < demands.reach_excess[1] else -SHOULDER_STEP
        reachable = demands.reachable[0]
        while not reachable:
            policy[shoulder] = round(policy[shoulder] + step, 6)
            if not low <= policy[shoulder] <= high:
                raise ValueError(f"no shoulder height in [{low}, {high}] makes the start {list(start)} reachable "
                                 f"in this space")
            reachable = sim.demands(policy[None]).reachable[0]
    return tuple(policy.tolist())
