"""Where perturbations fall: Hill Climbing 1 and Policy Gradient 1 in the fall regime, a narrow track on 30 cm bumps
(section 5.2.1).

The study "fall_regime", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.fall_regime.

    python -m quadlearn run fall_regime      # run (or resume) into figures/studies/fall_regime, then measure
"""

from quadlearn.analysis.fall_regime import (
    UNDER_MARGIN,
    fall_regime,
    measure_curves,
    measure_probe,
    measure_trials,
    narrow_start,
)
from quadlearn.analysis.registry import Measurement, Study, register
from quadlearn.experiments.config import override

FALL_REGIME_STUDY = register(Study(
    "fall_regime", "Where perturbations fall: a narrow track on 30 cm bumps (section 5.2.1)", "fall_regime",
    lambda config: {"": (override(config, fall_regime(config) | {"search.start": narrow_start(config)}),)},
    (Measurement("trials", measure_trials, {"trials": 8, "seed": 0}),
     Measurement("curves", measure_curves, {"every": 10, "trials": 4, "seed": 0}),
     Measurement("probe", measure_probe, {"perturbations": 32, "seed": 0}, reads=("chapter5",))),
    under={"margin": UNDER_MARGIN}, notebooks=("06_analysis",)))
