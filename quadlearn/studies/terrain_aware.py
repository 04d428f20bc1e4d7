"""The terrain-aware crawl against the blind one at a step and in the fall regime (notebook 08).

The study "terrain_aware", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.terrain_aware.

    python -m quadlearn run terrain_aware      # run (or resume) into figures/studies/terrain_aware, then measure
"""

from quadlearn.analysis.registry import Measurement, Study, register
from quadlearn.analysis.rough_ground import LONGEST_TRIAL
from quadlearn.analysis.terrain_aware import (
    FALL_REGIME_RULES,
    TERRAIN_AWARE_RULES,
    UNDER_MARGIN,
    grids,
    measure_climb,
    measure_fall_regime,
    measure_obstacles,
    measure_optima,
)

TERRAIN_AWARE_STUDY = register(Study(
    "terrain_aware", "The terrain-aware crawl against the blind one at a step and in the fall regime (issue 21)",
    "terrain_aware", grids,
    (Measurement("optima", measure_optima, {"fresh_trials": 8, "seed": 0}, reads=("fall_regime",)),
     Measurement("obstacles", measure_obstacles, {"trials": 8, "seed": 0, "longest": LONGEST_TRIAL},
                 reads=("terrain", "chapter5", "learners"), uses=("optima",)),
     Measurement("fall_regime", measure_fall_regime, {"trials": 8, "seed": 0}, reads=("fall_regime",),
                 uses=("optima",)),
     Measurement("climb", measure_climb, {"seconds": 20.0, "frame_rate": 25.0, "trials": 3, "seed": 0},
                 uses=("optima", "obstacles"))),
    rules=TERRAIN_AWARE_RULES + FALL_REGIME_RULES, under={"margin": UNDER_MARGIN},
    notebooks=("08_rough_terrain",)))
