import pytest

import quadlearn as ql
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override


@pytest.fixture(scope="session")
def sim():
    with ql.Simulator(duration=10.0, noise=0.03) as simulator:
        yield simulator


@pytest.fixture(scope="session")
def short_sim():
    with ql.Simulator(duration=2.0, noise=0.03) as simulator:
        yield simulator


@pytest.fixture(scope="session")
def short_uncompensated_sim():
    """2 s trials of the uncompensated controller (config.UNCOMPENSATED): no command lead, swings that fill their quarter
    of the cycle, no load fed forward, every trial run whole."""
    config = override(default_config(), UNCOMPENSATED | {"simulator.duration": 2.0, "simulator.noise": 0.03})
    with ql.Simulator(config.simulator) as simulator:
        yield simulator
