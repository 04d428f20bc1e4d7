"""The gait design's measurements (notebook 04) that need the simulator."""


import dataclasses

import quadlearn as ql
from quadlearn.analysis.gait_design import sway_lag
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation.gait import SWAY_LAG


def test_making_up_the_measured_sway_lag_puts_the_torso_where_the_gait_aims_it():
    """In the uncompensated controller (config.UNCOMPENSATED, no command lead) the sway alone makes up the lag; in the
    walked one (the default) the legs' command lead makes up part of it and the sway the rest."""
    start = ql.GaitParams.initial().to_array()[None]  # 1 Hz
    before = override(default_config(), UNCOMPENSATED | {"simulator.duration": 6.0}).simulator
    lag = {made_up: sway_lag(dataclasses.replace(before, gait=dataclasses.replace(before.gait, sway_lag=made_up)),
                             start)[0][0] for made_up in (0.0, SWAY_LAG)}
    assert lag[0.0] > 0.08  # [cycles]: about a tenth of a second behind
    assert abs(lag[SWAY_LAG]) < 0.04
    assert abs(sway_lag(ql.SimulatorConfig(duration=6.0, crawl_limit=None), start)[0][0]) < 0.04
