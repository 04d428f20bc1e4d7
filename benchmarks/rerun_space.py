"""The settings of the rerun in the space where the dynamics set the optimum (runs/README.md), for the benchmarks
that measure there: the actuators' range as physics, the derived sway, lead and neutral point, the thesis's moves."""

RERUN_SPACE = {"simulator.control_limit": None, "simulator.gait.sway": None, "simulator.gait.sway_lead": None,
               "simulator.gait.neutral_reach": None, "search.redraws": 20}
