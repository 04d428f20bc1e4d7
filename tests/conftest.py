import pytest

import quadlearn as ql


@pytest.fixture(scope="session")
def sim():
    with ql.Simulator(duration=10.0, noise=0.03) as simulator:
        yield simulator


@pytest.fixture(scope="session")
def short_sim():
    with ql.Simulator(duration=2.0, noise=0.03) as simulator:
        yield simulator
