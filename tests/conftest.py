import pytest

import quadlearn as ql
from quadlearn.experiments.config import BEFORE, default_config, override


@pytest.fixture(scope="session")
def sim():
    with ql.Simulator(duration=10.0, noise=0.03) as simulator:
        yield simulator


@pytest.fixture(scope="session")
def short_sim():
    with ql.Simulator(duration=2.0, noise=0.03) as simulator:
        yield simulator


@pytest.fixture(scope="session")
def short_before_sim():
    """2 s trials of the controller before issue 34 (config.BEFORE): no command lead, swings that fill their quarter
    of the cycle, no load fed forward, every trial run whole."""
    config = override(default_config(), BEFORE | {"simulator.duration": 2.0, "simulator.noise": 0.03})
    with ql.Simulator(config.simulator) as simulator:
        yield simulator
