"""Table 4.1's epsilons from probe scores: the smallest measurable step, scored as the searches score and run whole."""

import dataclasses

import numpy as np

from quadlearn.analysis.epsilon_probes import EpsilonProbes, table_4_1
from quadlearn.experiments.store import record_from
from quadlearn.simulation.gait import FIELDS


def _probes(changes: dict[str, tuple[float, float]]) -> EpsilonProbes:
    """Probes of two steps per parameter whose score changes (up and down, mm/s) are `changes` per parameter, on a
    start whose single trials spread by 10 mm/s (sd)."""
    probes, probed = [], []
    for name in FIELDS:
        for step, change in zip((0.01, 0.02), changes.get(name, (0.0, 0.0))):
            for sign in (1, -1):
                probes.append((name, step, sign))
                probed.append([300.0 + sign * change] * 2)
    return EpsilonProbes([0.6] * 6, [0.02] * 6, probes, 2.0, [290.0, 310.0, 290.0, 310.0], probed)


def test_table_4_1_gives_the_smallest_measurable_step_and_beside_it_the_one_of_trials_run_whole():
    sd = np.std([290.0, 310.0, 290.0, 310.0], ddof=1)
    kept = _probes({"speed": (3 * sd, 4 * sd), "lift_height": (0.5 * sd, 3 * sd)})
    whole = _probes({"speed": (0.5 * sd, 4 * sd), "lift_height": (0.5 * sd, 3 * sd)})
    table = table_4_1(kept).set_index("parameter")
    assert table.loc["speed", "smallest measurable step"] == 0.01
    assert table.loc["lift_height", "smallest measurable step"] == 0.02
    assert np.isnan(table.loc["fore_step", "smallest measurable step"])
    assert "smallest measurable step, trials run whole" not in table
    both = table_4_1(dataclasses.replace(kept, whole_trials=whole)).set_index("parameter")
    assert both.loc["speed", "smallest measurable step, trials run whole"] == 0.02
    assert both.loc["lift_height", "smallest measurable step, trials run whole"] == 0.02
    saved = record_from(EpsilonProbes, dataclasses.asdict(dataclasses.replace(kept, whole_trials=whole)))
    assert saved.whole_trials.probed == whole.probed and record_from(EpsilonProbes, dataclasses.asdict(kept)) == kept
