"""Learning on the hardware proxy with a robot's budget of 50 to 200 trials, from the start and from the simulation's
optimum (notebook 07).

The study "robot_budget", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.robot_budget.

    python -m quadlearn run robot_budget     # runs from the start, then (after chapter 5) the fine-tuning runs
"""

from quadlearn.analysis.registry import Measurement, Study, register
from quadlearn.analysis.robot_budget import (
    BUDGET_RULES,
    BUDGETS,
    UNDER_MARGIN,
    grids,
    measure_budgets,
    measure_fine_tuning,
)

ROBOT_BUDGET = register(Study(
    "robot_budget", "Learning on the hardware proxy with a robot's budget", "robot_budget", grids,
    (Measurement("fine_tuning", measure_fine_tuning, reads=("chapter5",)),
     Measurement("budgets", measure_budgets, {"budgets": list(BUDGETS), "trials": 8, "seed": 0},
                 uses=("fine_tuning",))),
    rules=BUDGET_RULES, under={"margin": UNDER_MARGIN}, notebooks=("07_beyond_learners",)))
