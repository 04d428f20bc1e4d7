"""Rough ground and obstacles, chapter 6's future work: learning on bumps, the trot beside the crawl, and the steps and
bars each gait crosses (notebook 08).

The study "terrain", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.rough_ground.

    python -m quadlearn run terrain      # run (or resume) into figures/studies/terrain, then measure
"""

from quadlearn.analysis.registry import Measurement, Study, register
from quadlearn.analysis.rough_ground import (
    COARSE_FIELD_RULES,
    LONGEST_TRIAL,
    TERRAIN_RULES,
    UNDER_MARGIN,
    grids,
    measure_bump_sweep,
    measure_coarse_field,
    measure_obstacles,
    measure_optima,
    measure_transfer,
)

TERRAIN_STUDY = register(Study(
    "terrain", "Rough ground and obstacles (chapter 6's future work)", "terrain", grids,
    (Measurement("optima", measure_optima, {"fresh_trials": 8, "seed": 0}, reads=("chapter5", "learners")),
     Measurement("transfer", measure_transfer, {"fields": 16, "trials": 8, "seed": 0},
                 reads=("chapter5", "learners"), uses=("optima",)),
     Measurement("bump_sweep", measure_bump_sweep, {"fields": 8, "trials": 16, "seed": 0},
                 reads=("chapter5", "learners"), uses=("transfer",)),
     Measurement("obstacles", measure_obstacles, {"trials": 8, "seed": 0, "longest": LONGEST_TRIAL},
                 reads=("chapter5", "learners"),
                 uses=("optima", "transfer")),
     Measurement("coarse_field", measure_coarse_field, {"fields": 16, "trials": 8, "seed": 0},
                 reads=("chapter5", "learners"), uses=("optima",))),
    rules=TERRAIN_RULES + COARSE_FIELD_RULES, under={"margin": UNDER_MARGIN}, notebooks=("08_rough_terrain",)))
