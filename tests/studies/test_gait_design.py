"""The gait design's measurements (notebook 04)."""


import dataclasses

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.analysis.gait_design import design_variants, sway_lag
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation.gait import FIELDS, SWAY_LAG, GaitDesign, leaning_sway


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


@pytest.mark.parametrize("pressure_lean", [False, True])
def test_the_lean_variants_lean_what_the_design_leans_a_quarter_and_three_quarters_of_the_way(pressure_lean):
    """Below the acceleration cap a quarter of the way sways half of the design's own (half-way) lean and three
    quarters one and a half times it: of the body's lean, or with `pressure_lean` the centre of pressure's (a smaller
    body sway); at 2 Hz the cap binds on the variants as on the design."""
    design = GaitDesign(pressure_lean=pressure_lean)
    for rate, capped in ((0.5, False), (2.0, True)):
        policy = ql.GaitParams.initial().to_array()
        policy[FIELDS.index("speed")] = rate
        ours, body = design.sway_at(policy)[0], leaning_sway(policy[None])[0]
        cap = design.sway_acceleration / (2 * np.pi * rate) ** 2
        variants = {name: v.sway_at(policy)[0] for name, v in design_variants(design, policy).items()}
        if capped:
            assert variants["lean 0.75 of the way"] == pytest.approx(cap)
            continue
        assert ours < cap
        assert (ours == pytest.approx(body)) != pressure_lean
        assert variants["lean 0.25 of the way"] == pytest.approx(ours / 2)
        assert variants["lean 0.75 of the way"] == pytest.approx(1.5 * ours)
