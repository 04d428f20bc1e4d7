"""The gait design's measurements (notebook 04) that need the simulator."""


import quadlearn as ql
from quadlearn.simulation.footholds import SWAY_LAG
from quadlearn.studies.gait_design import sway_lag


def test_making_up_the_measured_sway_lag_puts_the_torso_where_the_gait_aims_it():
    start = ql.GaitParams.initial().to_array()[None]  # 1 Hz
    lag = {made_up: sway_lag(ql.SimulatorConfig(gait=ql.GaitDesign(sway_lag=made_up), duration=6.0), start)[0][0]
           for made_up in (0.0, SWAY_LAG)}
    assert lag[0.0] > 0.08  # [cycles]: about a tenth of a second behind
    assert abs(lag[SWAY_LAG]) < 0.04
