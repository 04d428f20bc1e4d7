"""The controller's measurements (chapters 3 and 4): Table 4.1's epsilons, the reachable space, the spread under joint
noise, the swing orders, the sway and the fixed choices; it runs no grid.

The study "controller", declared: its grids, measurements, rules and notebooks. What each measurement
computes, and the tables made of them, are in quadlearn.analysis.controller.

    python -m quadlearn run controller       # make (or remake) the missing measurements in figures/studies/controller
"""

from quadlearn.analysis.controller import (
    UNDER_MARGIN,
    measure_common_noise,
    measure_epsilon_probes,
    measure_fixed_choices,
    measure_initial_gait,
    measure_noise_spread,
    measure_reachable_extent,
    measure_sway,
    measure_swing_orders,
    measure_toe_paths,
    measure_tracking,
)
from quadlearn.analysis.registry import Measurement, Study, register

CONTROLLER_STUDY = register(Study(
    "controller", "The controller's epsilons, reachable space, noise and fixed choices (chapters 3 and 4)",
    "controller", lambda config: {},
    (Measurement("epsilon_probes", measure_epsilon_probes,
                 {"trials": 8, "start_trials": 16, "ladder_steps": None, "seed": 0}),
     Measurement("reachable_extent", measure_reachable_extent, {"steps": 1000, "seed": 0}),
     Measurement("initial_gait", measure_initial_gait, {"trials": 64}),
     Measurement("noise_spread", measure_noise_spread,
                 {"trials": 64, "scenario_counts": [1, 4, 16], "model_seeds": 32, "seed": 0}),
     Measurement("swing_orders", measure_swing_orders, {"rates": [0.5, 1.0, 1.5, 2.0], "trials": 6, "seed": 0}),
     Measurement("sway", measure_sway, {"rates": [0.8, 1.0, 1.2, 1.35],
                                        "sways": [0.0, 0.05, 0.075, 0.10, 0.125, 0.15, 0.20], "trials": 6, "seed": 0},
                 reads=("chapter5",)),
     Measurement("common_noise", measure_common_noise, {"trials": 64, "seed": 0}),
     Measurement("fixed_choices", measure_fixed_choices, {"trials": 8, "seed": 0}, reads=("chapter5",)),
     Measurement("tracking", measure_tracking, {"every": 10, "trials": 2, "seed": 0},
                 uses=("reachable_extent",)),
     Measurement("toe_paths", measure_toe_paths, {"phases": 48, "seed": 0}, reads=("chapter5",))),
    under={"margin": UNDER_MARGIN}, notebooks=("03_policy_search_by_dp", "04_controller")))
