"""Past the thesis: CMA-ES (with and without noise handling), TPE and a Gaussian process at chapter 5's trial budgets
(notebook 07).

The study "learners", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.learner_comparison.

    python -m quadlearn run learners      # run (or resume) into figures/studies/learners, then measure
"""

from quadlearn.analysis.learner_comparison import (
    MODERN_RULES,
    UNDER_MARGIN,
    grids,
    measure_comparison,
    measure_proposal_cost,
    measure_rates,
)
from quadlearn.analysis.registry import Measurement, Study, register

LEARNERS_STUDY = register(Study(
    "learners", "Past the thesis: every learner at equal trial budgets", "learners", grids,
    (Measurement("comparison", measure_comparison,
                 {"fresh_trials": 8, "curve_every": 5, "curve_trials": 4, "seed": 0}, reads=("chapter5",)),
     Measurement("rates", measure_rates, {"seeds": 3, "iterations": 10}, timing=True),
     Measurement("proposal_cost", measure_proposal_cost, {"iterations": 200, "seed": 0}, timing=True)),
    rules=MODERN_RULES, under={"margin": UNDER_MARGIN}, notebooks=("07_beyond_learners", "08_rough_terrain")))
