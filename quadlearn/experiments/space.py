"""Where the gait's parameters stop meaning what they say (issue 10): the legs' reach and the actuators' control
range. For a policy, each parameter is scanned across the box with the others held, and the interval around the
policy's own value is found where the policy stays reachable (quadlearn.simulation.reach: every foot target
reached over the whole cycle, the feed-forward controls inside their range); each end says which limit ends it."""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.simulation.gait import FIELDS, UNITS, GaitParams
from quadlearn.simulation.reach import CONTROL_TOLERANCE, REACH_TOLERANCE
from quadlearn.simulation.trial import Simulator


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
    return {"rows": rows, "reach_tolerance": REACH_TOLERANCE, "control_tolerance": CONTROL_TOLERANCE}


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
                                      ("control range", control[beyond] > data["control_tolerance"])) if bad]
    return values[k], " and ".join(reasons)


def limits_table(data: dict) -> pd.DataFrame:
    """Return, per policy and parameter, the interval around its own value that keeps every target reachable and
    every control in range, and what ends it on each side; NaN where its own value already does not."""
    rows = []
    for row in data["rows"]:
        values, reach, control = (np.array(row[k]) for k in ("values", "reach_excess", "control_excess"))
        fine = (reach <= data["reach_tolerance"]) & (control <= data["control_tolerance"])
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
