import numpy as np
import pandas as pd

from quadlearn.simulation.gait import FIELDS
from quadlearn.studies.search_analysis import hill_climbing_versions


def _run(algorithm: str, seed: int, scores: list[float]) -> pd.DataFrame:
    frame = pd.DataFrame({"algorithm": algorithm, "model": "deterministic", "seed": seed,
                          "iteration": np.arange(len(scores)), "score": scores})
    for k, field in enumerate(FIELDS):
        frame[field] = 0.1 * k + np.array(scores) / 1000
    return frame


def test_hill_climbing_versions_counts_identical_seeds_where_they_part_and_hc1s_falls():
    grid = pd.concat([_run("HC1", 0, [1, 2, 3, 4]), _run("HC2", 0, [1, 2, 3, 4]),  # identical
                      _run("HC1", 1, [1, 2, 1.5, 3]), _run("HC2", 1, [1, 2, 2, 2.5]),  # part at 2, HC1 falls once
                      _run("HC1", 2, [1, 0.5, 0.2, 1]), _run("HC2", 2, [1, 1, 1, 1])])  # part at 1, falls twice
    row = hill_climbing_versions(grid).iloc[0]
    assert row["identical traces"] == 1 and row.seeds == 3
    assert row["same best held policy (seeds)"] == 2  # seed 2 parts after holding its best, the start
    assert row["first differ, median iteration"] == 1.5
    assert row["HC1's held score fell (iterations)"] == 3 and row["HC1 iterations"] == 9
