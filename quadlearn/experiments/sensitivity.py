"""How small a change of each gait parameter still changes the score measurably: our Table 4.1's epsilons.

The thesis chose each epsilon "through experimentation to give the smallest possible delta ... while still
showing a measurable change in results". We make that a measurement: from a start policy, step one parameter
by each size on a ladder, up and down, and score the neighbours and the start with fresh noise (independent
trials, as the nondeterministic model sees them). A step is measurable when the mean size of the two score
changes is at least `threshold` standard deviations of a single trial at the start, so that one trial of each
policy orders them correctly most of the time (92% for threshold 2 and Gaussian noise).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.trial import Simulator

# Step sizes tried per parameter, smallest first [m, Hz].
_LENGTHS = (0.002, 0.005, 0.01, 0.02, 0.04, 0.08)
LADDERS = {"shoulder_height": _LENGTHS, "speed": (0.01, 0.025, 0.05, 0.1, 0.2), "lift_height": _LENGTHS,
           "fore_step": _LENGTHS, "aft_step": _LENGTHS, "leg_width": _LENGTHS}


def measure_epsilons(sim: Simulator, start: GaitParams, trials: int = 8, start_trials: int = 16,
                     ladders: dict[str, tuple[float, ...]] = LADDERS, threshold: float = 2.0,
                     seed: int = 0) -> tuple[pd.DataFrame, pd.Series]:
    """Return the score change of every probed step (a table) and the smallest measurable step per parameter.

    All probes run in one batched call; a step that would leave the bounds is probed in one direction only.
    A parameter with no measurable step on its ladder gets NaN.
    """
    x0 = start.to_array()
    low, high = GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array()
    probes = []  # (parameter, step, sign)
    for j, name in enumerate(FIELDS):
        for step in ladders[name]:
            probes += [(name, step, sign) for sign in (1, -1) if low[j] <= x0[j] + sign * step <= high[j]]
    policies = [x0] * start_trials
    for name, step, sign in probes:
        x = x0.copy()
        x[FIELDS.index(name)] += sign * step
        policies += [x] * trials
    seeds = np.random.default_rng(seed).integers(0, 2**63, size=len(policies))
    scores = sim.run(np.array(policies), seeds).speed_mm_s
    base, probed = scores[:start_trials], scores[start_trials:].reshape(len(probes), trials).mean(axis=1)
    noise = base.std(ddof=1)
    rows = pd.DataFrame(probes, columns=["parameter", "step", "sign"]).assign(change=probed - base.mean())
    table = rows.pivot_table(index=["parameter", "step"], columns="sign", values="change", sort=False)
    table = table.rename(columns={1: "change_up_mm_s", -1: "change_down_mm_s"}).reset_index()
    table.columns.name = None
    table["mean_size_mm_s"] = table[["change_up_mm_s", "change_down_mm_s"]].abs().mean(axis=1)
    table["in_noise_sd"] = table.mean_size_mm_s / noise
    table["measurable"] = table.in_noise_sd >= threshold
    smallest = table[table.measurable].groupby("parameter", sort=False).step.min()
    epsilons = smallest.reindex(FIELDS).rename("epsilon")
    epsilons.attrs = {"trial_sd_mm_s": float(noise), "start_mm_s": float(base.mean()), "threshold": threshold}
    return table, epsilons
