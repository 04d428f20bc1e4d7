"""Chapter 5: the thesis's four learners on both models, 20 seeds of 200 iterations, in one store
(figures/studies/grid).

The study "chapter5", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.chapter5.

    python -m quadlearn run chapter5      # run (or resume) the grid, then make its missing measurements
"""

from quadlearn.analysis.chapter5 import (
    CHAPTER5_RULES,
    MEMO_LEARNERS,
    SEEDS,
    UNDER_MARGIN,
    measure_any_gait,
    measure_curves,
    measure_memo_wall_time,
    measure_neighbourhood,
    measure_trials,
)
from quadlearn.analysis.registry import Measurement, Study, register

CHAPTER5 = register(Study(
    "chapter5", "Chapter 5: the thesis's four learners on both models", "grid", lambda config: {"": (config,)},
    (Measurement("trials", measure_trials, {"fresh_trials": 8, "proxy_trials": 16, "seed": 0}),
     Measurement("any_gait", measure_any_gait, uses=("trials",)),
     Measurement("curves", measure_curves, {"every": 10, "trials": 4, "seed": 0}),
     Measurement("neighbourhood", measure_neighbourhood, {"learners": ["HC1"], "trials": 8, "seed": 0},
                 uses=("trials",)),
     Measurement("memo_wall_time", measure_memo_wall_time,
                 {"learners": list(MEMO_LEARNERS), "seeds": 10, "iterations": 50},
                 timing=True)),
    rules=CHAPTER5_RULES, under={"margin": UNDER_MARGIN}, notebooks=("05_results", "06_analysis", "07_beyond_learners", "08_rough_terrain"),
    settings={"grid.seeds": list(range(SEEDS))}))
