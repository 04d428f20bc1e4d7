"""The reachable gait space and the one rule every search keeps to it (issue 10)."""

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.learning.cma import cma_es
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import hill_climbing, policy_gradient
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.reach import REACH_TOLERANCE, Demands, project_along

EPS = GaitParams.EPSILON.to_array()
START = GaitParams.initial().to_array()
# A half-space through the start's neighbourhood: x . NORMAL <= LIMIT, in epsilon units; outside it a policy
# "asks" its distance beyond the plane (in metres of reach, for the test).
NORMAL = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 0.0]) / 2.0
LIMIT = float((START / EPS) @ NORMAL) + 3.0


def plane_demands(policies: np.ndarray) -> Demands:
    beyond = np.maximum((policies / EPS) @ NORMAL - LIMIT, 0.0)
    return Demands(beyond * 0.01, np.zeros(len(policies)))


class Recorder:
    """A FunctionModel whose score rises straight out through the plane, and which keeps what it was asked."""

    def __init__(self):
        self.evaluated = []
        self.model = FunctionModel(self.score, demands=plane_demands)

    def score(self, policies: np.ndarray) -> np.ndarray:
        self.evaluated.append(policies.copy())
        return (policies / EPS) @ NORMAL

    def all_evaluated(self) -> np.ndarray:
        return np.concatenate(self.evaluated)


@pytest.mark.parametrize("search", [  # the earlier rule, which cuts a move back to the boundary (redraws 0)
    lambda m: hill_climbing(m, START, iterations=30, seed=0, redraws=0),
    lambda m: hill_climbing(m, START, iterations=30, greedy=True, seed=0, redraws=0),
    lambda m: policy_gradient(m, START, iterations=30, seed=0, redraws=0),
    lambda m: policy_gradient(m, START, iterations=30, greedy=True, seed=0, redraws=0),
    lambda m: cma_es(m, START, trials=300, popsize=10, seed=0)])
def test_no_search_evaluates_or_holds_a_policy_outside_the_space(search):
    recorder = Recorder()
    trace = search(recorder.model)
    assert plane_demands(recorder.all_evaluated()).reachable.all()
    assert plane_demands(np.array(trace.policies)).reachable.all()
    # the searches press against the plane: moves were cut back, and the asked excess was recorded
    kept = np.concatenate([k for k in trace.perturbation_kept if k])
    asked = np.concatenate([a for a in trace.perturbation_reach_asked if a])
    assert (kept < 1).any() and (asked[kept < 1] > REACH_TOLERANCE).all()
    assert (asked[kept == 1] <= REACH_TOLERANCE).all()
    assert (np.array(trace.policies[-1]) / EPS) @ NORMAL > LIMIT - 1.0  # it reached the boundary


def test_policy_gradient_at_the_boundary_steps_along_it_not_out_of_it():
    recorder = Recorder()
    trace = policy_gradient(recorder.model, START, iterations=40, seed=1)
    kept = np.array(trace.step_kept[1:])
    assert (kept < 1).any()  # some steps pointed out of the space and were cut back
    assert plane_demands(np.array(trace.policies)).reachable.all()
    assert ((np.array(trace.policies) / EPS) @ NORMAL > LIMIT - 0.5).sum() > 10  # it walks along the boundary


def test_policy_gradient_groups_perturbations_by_their_signs_as_evaluated():
    recorder = Recorder()
    trace = policy_gradient(recorder.model, START, iterations=20, seed=0)
    for i in range(1, trace.iterations + 1):
        held = np.array(trace.policies[i - 1])
        evaluated = recorder.evaluated[2 * i - 1][::3]  # each perturbation is asked `repeats` = 3 times
        assert np.array_equal(np.sign(evaluated - held).astype(int), trace.perturbation_signs[i])


def test_projection_stops_on_the_last_sixteenth_inside_a_convex_space():
    origin = START
    candidates = START + np.array([[6.0, 6, 0, 6, 6, 0], [1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]) * EPS
    projected, kept, asked = project_along(origin, candidates, plane_demands)
    assert kept[1] == 1 and kept[2] == 1 and asked.reachable[1:].all() and not asked.reachable[0]
    assert kept[0] * 16 == int(kept[0] * 16) and 0 < kept[0] < 1
    assert plane_demands(projected).reachable.all()
    assert not plane_demands(origin + (kept[0] + 1 / 16) * (candidates[:1] - origin)).reachable[0]


def test_a_start_outside_the_space_names_how_far_out_it_asks():
    start = START + 10 * EPS * np.array([1.0, 1, 0, 1, 1, 0])
    start = np.clip(start, GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array())
    with pytest.raises(ValueError, match=r"start must be reachable .* mm beyond the legs' reach"):
        hill_climbing(FunctionModel(lambda x: np.zeros(len(x)), demands=plane_demands), start, iterations=1)


def test_the_start_is_reachable_and_a_wide_stride_is_not(short_sim):
    wide = START.copy()
    wide[3:5] = 0.30  # fore and aft steps of 30 cm: the front feet would reach 0.6 m ahead of the hips
    demands = short_sim.demands(np.array([START, wide]))
    assert demands.reachable.tolist() == [True, False]
    assert demands.reach_excess[1] > 10 * REACH_TOLERANCE


def test_the_quick_reach_check_decides_as_the_whole_cycle_does_and_solves_fewer_cycles(short_sim, monkeypatch):
    rng = np.random.default_rng(5)
    policies = np.clip(START + rng.integers(-8, 9, size=(200, 6)) * EPS * 0.3, GaitParams.LOWER.to_array(),
                       GaitParams.UPPER.to_array())
    whole = ql.Simulator(short_sim.config).demands(policies).reachable  # a fresh simulator: nothing remembered
    assert 20 < whole.sum() < 180  # both kinds are there
    solved = []
    path = short_sim._path
    monkeypatch.setattr(short_sim, "_path", lambda params, grounds: solved.append(len(params)) or path(params, grounds))
    assert short_sim.reachable(policies).tolist() == whole.tolist()
    assert sum(solved) < len(policies) - 0.9 * (~whole).sum()  # most of those out of reach were never solved whole


def test_a_simulated_search_stays_reachable_and_records_what_its_perturbations_asked(short_sim):
    model = ql.DeterministicModel(short_sim, seed=0)
    trace = hill_climbing(model, START, iterations=4, seed=0)
    perturbations = np.array(trace.policies)
    assert short_sim.demands(perturbations).reachable.all()
    asked = np.concatenate(trace.perturbation_reach_asked[1:])
    kept = np.concatenate(trace.perturbation_kept[1:])
    assert len(asked) == 40 and (kept[asked > REACH_TOLERANCE] < 1).all()


def test_the_cycle_demands_bound_the_controls_a_trial_commands(short_sim):
    rng = np.random.default_rng(3)
    policies = START + rng.integers(-6, 7, size=(12, 6)) * EPS
    plan = short_sim.plan(policies)
    low, high = short_sim.model.actuator_ctrlrange.T
    inside = (plan.controls >= low - 1e-12).all(axis=(1, 2)) & (plan.controls <= high + 1e-12).all(axis=(1, 2))
    # a policy the cycle check passes never commands a control outside its range over the whole trial
    assert inside[plan.demands.control_excess == 0].all()
    assert (~inside).any() and (plan.demands.control_excess[~inside] > 0).all()


def test_the_thesis_moves_are_whole_epsilon_steps_never_all_zero_and_redrawn_until_they_are_reachable():
    recorder = Recorder()
    trace = hill_climbing(recorder.model, START, iterations=30, perturbations=10, seed=1, redraws=20)
    for policy, signs, redraws in zip(trace.policies[:-1], trace.perturbation_signs[1:], trace.perturbation_redraws[1:]):
        signs = np.array(signs)
        assert len(signs) and np.abs(signs).sum(axis=1).min() >= 1  # the all-zero move is never offered
        assert len(redraws) == len(signs)
    evaluated = recorder.all_evaluated()[1:]  # after the start: only perturbations
    assert plane_demands(evaluated).reachable.all()  # none evaluated outside the space
    moves = (evaluated - np.repeat(np.array(trace.policies[:-1]), 10, axis=0)[:len(evaluated)]) / EPS
    np.testing.assert_allclose(moves, np.round(moves), atol=1e-9)  # every parameter +eps, 0 or -eps: no cut-back
    assert sum(map(sum, trace.perturbation_redraws)) > 0  # the plane was met and moves drawn again
    assert trace.perturbation_kept[1:] == [[1.0] * len(k) for k in trace.perturbation_kept[1:]]


def test_a_perturbation_still_outside_after_its_redraws_is_left_out_and_counted():
    nowhere = FunctionModel(lambda x: np.zeros(len(x)),
                            demands=lambda p: Demands(np.where((np.abs(p - START) > 1e-9).any(axis=1), 1.0, 0.0),
                                                      np.zeros(len(p))))
    trace = hill_climbing(nowhere, START, iterations=2, perturbations=4, seed=0, redraws=3)
    assert trace.perturbations_left_out[1:] == [4, 4] and trace.perturbation_scores[1:] == [[], []]
    np.testing.assert_array_equal(trace.policies[-1], START)  # nothing to move to: it stays


@pytest.mark.parametrize("learner", ["cma", "tpe", "gp"])
def test_with_redraws_a_proposing_learner_draws_again_where_it_leaves_the_space_and_does_not_pile_on_its_origin(
        learner):
    from quadlearn.learning.gp import gp_turbo
    from quadlearn.learning.tpe import tpe

    run = {"cma": lambda m, r: cma_es(m, START, trials=300, popsize=10, seed=0, redraws=r),
           "tpe": lambda m, r: tpe(m, START, trials=300, seed=0, redraws=r),
           "gp": lambda m, r: gp_turbo(m, START, trials=300, seed=0, redraws=r)}[learner]
    piled = {}
    for redraws in (0, 20):
        recorder = Recorder()
        trace = run(recorder.model, redraws)
        assert plane_demands(recorder.all_evaluated()).reachable.all()
        kept = np.concatenate([k for k in trace.perturbation_kept if k])
        piled[redraws] = (kept == 0).mean()  # proposals moved all the way back onto their origin
        assert (np.array(trace.policies[-1]) / EPS) @ NORMAL > LIMIT - 1.0  # it found the boundary
    assert piled[20] < 0.05 < piled[0] and piled[20] < piled[0] / 3


def test_the_gps_reach_checks_a_few_ranks_at_a_time_choose_as_checking_every_candidate(monkeypatch):
    from quadlearn.learning import gp

    traces = []
    for checked in (gp.CHECKED, gp.CANDIDATES):
        monkeypatch.setattr(gp, "CHECKED", checked)
        traces.append(gp.gp_turbo(Recorder().model, START, trials=150, seed=1, redraws=20))
    assert traces[0].policies == traces[1].policies
    assert traces[0].perturbation_scores == traces[1].perturbation_scores
