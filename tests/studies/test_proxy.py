import numpy as np

import quadlearn as ql
from quadlearn.analysis import proxy
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override, settings
from quadlearn.simulation import robot
from quadlearn.simulation.kinematics import LEGS


def test_the_proxy_changes_exactly_the_documented_physics():
    config = proxy.hardware_proxy(default_config())
    changed_settings = {k for k, v in settings(config).items() if settings(default_config())[k] != v}
    assert changed_settings == set(proxy.PROXY)  # the crawl limit cleared: a proxy trial runs to its end
    before = override(default_config(), UNCOMPENSATED)
    assert {k for k, v in settings(proxy.hardware_proxy(before)).items() if settings(before)[k] != v} == \
        set(proxy.PROXY) - {"simulator.crawl_limit"}  # the uncompensated controller has none to clear
    base, changed = robot.make_model(), robot.make_model(config.simulator.robot)
    toes = [base.geom(f"toe_{leg}").id for leg in LEGS]
    assert (changed.geom_friction[toes, 0] == 1.0).all() and (base.geom_friction[toes, 0] == 1.5).all()
    torso = base.body("torso").id
    assert changed.body_mass[torso] == base.body_mass[torso] * 1.15
    np.testing.assert_allclose(changed.actuator_gainprm[:, 0], 0.8 * base.actuator_gainprm[:, 0])
    np.testing.assert_allclose(changed.actuator_biasprm[:, 1], 0.8 * base.actuator_biasprm[:, 1])
    assert (robot.activation_time_constant(changed), robot.activation_time_constant(base)) == (0.15, 0.1)
    others = [i for i in range(base.ngeom) if i not in toes]
    np.testing.assert_array_equal(changed.geom_friction[others], base.geom_friction[others])
    assert config.simulator.noise == 0.05


def test_the_speed_cut_keeps_a_third_of_the_increase():
    initial = ql.GaitParams.initial()
    fast = ql.GaitParams(*initial.to_array()[:1], 2.5, *initial.to_array()[2:])
    cut = proxy.proxy_speed(fast, initial)
    assert cut.speed == initial.speed + (2.5 - initial.speed) / 3
    assert cut.fore_step == fast.fore_step and cut.leg_width == fast.leg_width


def test_the_speed_cut_stops_where_a_foot_target_would_leave_the_legs_reach():
    """Chapter 5's walked optimum cut by a third asks beyond the legs' reach; the cut then stops short of it, on the
    last sixteenth of the way that reaches."""
    initial = ql.GaitParams.initial()
    optimum = ql.GaitParams(0.59, 1.2, 0.11, 0.20, 0.27, 0.38)
    with ql.Simulator(proxy.hardware_proxy(default_config()).simulator) as sim:
        plain = proxy.proxy_speed(optimum, initial)
        kept = proxy.proxy_speed(optimum, initial, sim.demands)
        further = kept.speed - (optimum.speed - plain.speed) / 16
        reached = sim.reachable(np.array([plain.to_array(), kept.to_array(),
                                          ql.GaitParams(**{**vars(kept), "speed": further}).to_array()]))
    assert plain.speed < kept.speed < optimum.speed
    assert reached.tolist() == [False, True, False]
    assert (kept.lift_height, kept.leg_width) == (optimum.lift_height, optimum.leg_width)


def test_the_initial_gait_walks_on_the_proxy():
    with ql.Simulator(proxy.hardware_proxy(default_config()).simulator, duration=3.0) as sim:
        out = sim.run([ql.GaitParams.initial()] * 2, seeds=[0, 1])
    assert not out.fell.any() and (out.speed_mm_s > 0).all()
