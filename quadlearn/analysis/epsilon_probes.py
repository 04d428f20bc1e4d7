"""How small a change of each gait parameter still changes the score measurably: our Table 4.1's epsilons.

The thesis chose each epsilon "through experimentation to give the smallest possible delta ... while still
showing a measurable change in results". We make that a measurement: from a start policy, step one parameter
by each size on a ladder, up and down, and score the neighbours and the start with fresh noise (independent
trials, as the nondeterministic model sees them). A step is measurable when the mean size of the two score
changes is at least `threshold` standard deviations of a single trial at the start, so that one trial of each
policy orders them correctly most of the time (92% for threshold 2 and Gaussian noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from quadlearn.simulation.gait import FIELDS, UNITS, GaitParams
from quadlearn.simulation.trial import Simulator, fresh_seeds

THRESHOLD = 2.0  # single-trial sds of the start a measurable step changes the score by
# Step sizes tried per parameter, smallest first [m, Hz].
_LENGTHS = (0.002, 0.005, 0.01, 0.02, 0.04, 0.08)
LADDERS = {"shoulder_height": _LENGTHS, "speed": (0.01, 0.025, 0.05, 0.1, 0.2), "lift_height": _LENGTHS,
           "fore_step": _LENGTHS, "aft_step": _LENGTHS, "leg_width": _LENGTHS}


@dataclass(frozen=True)
class EpsilonProbes:
    """The raw probe scores of `measure_epsilons` [mm/s]."""

    start: list[float]  # the probed start (FIELDS' order)
    epsilon: list[float]  # the searches' steps (the config's search.epsilon), beside the measured ones
    probes: list[tuple[str, float, int]]  # (parameter, step [m or Hz], sign) of every probed neighbour
    threshold: float  # single-trial sds a measurable step changes the score by
    base: list[float]  # the start's fresh trials
    probed: list[list[float]]  # per probe, its fresh trials
    # The same probes on the same seeds run whole (no crawl rule), where these were scored as the searches score
    # (the crawl kept): whether the crawl rule changes the epsilons (definitions.EPSILONS).
    whole_trials: EpsilonProbes | None = None


def measure_epsilons(sim: Simulator, start: GaitParams, epsilon, trials: int = 8, start_trials: int = 16,
                     ladders: dict[str, tuple[float, ...]] = LADDERS, threshold: float = THRESHOLD,
                     seed: int = 0) -> EpsilonProbes:
    """Return the raw probe scores: fresh trials of the start, and of every step on every ladder, up and down.

    All probes run in one batched call; a step that would leave the bounds is probed in one direction only.
    `epsilon_probes` and `table_4_1` turn the result into tables.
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
    seeds = fresh_seeds(np.random.default_rng(seed), len(policies))
    scores = sim.run(np.array(policies), seeds).speed_mm_s
    return EpsilonProbes(x0.tolist(), [float(e) for e in epsilon], probes, threshold, scores[:start_trials].tolist(),
                         scores[start_trials:].reshape(len(probes), trials).tolist())


def epsilon_probes(data: EpsilonProbes) -> pd.DataFrame:
    """Return the mean score change of every probed step, in mm/s and in single-trial sds, and if measurable."""
    base, probed = np.array(data.base), np.array(data.probed).mean(axis=1)
    rows = pd.DataFrame(data.probes, columns=["parameter", "step", "sign"]).assign(change=probed - base.mean())
    table = rows.pivot_table(index=["parameter", "step"], columns="sign", values="change", sort=False)
    table = table.rename(columns={1: "change_up_mm_s", -1: "change_down_mm_s"}).reset_index()
    table.columns.name = None
    table["mean_size_mm_s"] = table[["change_up_mm_s", "change_down_mm_s"]].abs().mean(axis=1)
    table["in_noise_sd"] = table.mean_size_mm_s / base.std(ddof=1)
    table["measurable"] = table.in_noise_sd >= data.threshold
    return table


def smallest_measurable(data: EpsilonProbes) -> pd.Series:
    """Return the smallest measurable step per parameter (NaN where no step on its ladder is)."""
    table = epsilon_probes(data)
    return table[table.measurable].groupby("parameter", sort=False).step.min().reindex(FIELDS).rename("epsilon")


def table_4_1(data: EpsilonProbes) -> pd.DataFrame:
    """Return our Table 4.1: per parameter its unit, initial value, the searches' epsilon and the smallest measurable
    step, and that step with the trials run whole where the probes were scored as the searches score (the bounds
    and their reasons are `quadlearn.analysis.space.bounds_table`)."""
    table = pd.DataFrame({"parameter": FIELDS, "unit": [UNITS[f] for f in FIELDS], "initial": data.start,
                          "epsilon": data.epsilon, "smallest measurable step": smallest_measurable(data).to_numpy()})
    if data.whole_trials is not None:
        table["smallest measurable step, trials run whole"] = smallest_measurable(data.whole_trials).to_numpy()
    return table
