"""Policy Gradient 1's learning rate and evaluations per policy around the chapter-5 grid (section 5.2.1).

The study "sweeps", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.sweeps.

    python -m quadlearn run sweeps      # run (or resume) every sweep into figures/studies/sweeps, then re-score them
"""

from quadlearn.analysis.registry import Measurement, Study, register
from quadlearn.analysis.sweeps import UNDER_MARGIN, grids, measure_trials

SWEEPS_STUDY = register(Study(
    "sweeps", "Policy Gradient 1's learning rate and evaluations per policy (section 5.2.1)", "sweeps", grids,
    (Measurement("trials", measure_trials, {"trials": 8, "seed": 0}),), under={"margin": UNDER_MARGIN},
    notebooks=("06_analysis",)))
