import dataclasses
import json

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import SearchConfig, SearchTrace, gradient_step, hill_climbing, policy_gradient
from quadlearn.simulation.gait import GaitParams

EPS = np.array(SearchConfig().epsilon)  # the searches' default epsilons (our Table 4.1)
START = GaitParams.initial().to_array()
OPTIMUM = START + 4 * EPS * np.array([-1, 1, -1, -1, 1, 1])  # inside the bounds


def Quadratic(noise=0.0, seed=0):
    """A concave 6-D quadratic with its maximum at OPTIMUM (in units of epsilon), optionally noisy."""
    rng = np.random.default_rng(seed)
    return FunctionModel(lambda x: -(((x - OPTIMUM) / EPS) ** 2).sum(axis=1) + noise * rng.standard_normal(len(x)))


def Flat():
    return FunctionModel(lambda x: np.zeros(len(x)))


def test_hill_climbing_1_gets_within_two_epsilon_of_a_known_optimum():
    assert ((GaitParams.LOWER.to_array() < OPTIMUM) & (OPTIMUM < GaitParams.UPPER.to_array())).all()
    trace = hill_climbing(Quadratic(), START, iterations=60, seed=0)
    assert (np.abs(trace.best_policy.to_array() - OPTIMUM) <= 2 * EPS + 1e-12).all()


def test_hill_climbing_1_moves_even_when_every_perturbation_is_worse_but_version_2_stays():
    def peak():
        return FunctionModel(lambda x: -(((x - START) / EPS) ** 2).sum(axis=1))

    one = hill_climbing(peak(), START, iterations=1, seed=0)
    two = hill_climbing(peak(), START, iterations=1, greedy=True, seed=0)
    assert one.scores[1] < one.scores[0] and not np.array_equal(one.policies[1], START)
    assert two.scores[1] == two.scores[0] and np.array_equal(two.policies[1], START)


def test_gradient_step_matches_a_hand_computed_algorithm_3_step():
    signs = np.array([[1, 0, -1], [1, 1, -1], [-1, 0, 1], [0, -1, 1]])
    scores = np.array([10.0, 8.0, 2.0, 4.0])
    eps, eta = np.array([0.1, 1.0, 0.01]), 2.0
    # dim 0: +: (10+8)/2 = 9, 0: 4, -: 2 -> A0 = 9 - 2 = 7
    # dim 1: +: 8, 0: (10+2)/2 = 6, -: 4 -> A1 = 8 - 4 = 4
    # dim 2: +: (2+4)/2 = 3, 0: none, -: (10+8)/2 = 9 -> A2 = 3 - 9 = -6
    raw = np.array([7.0, 4.0, -6.0])
    np.testing.assert_allclose(gradient_step(scores, signs, eps, eta), raw / np.linalg.norm(raw) * eps * eta)


def test_gradient_step_is_zero_where_no_change_beats_both_sides_and_overall_when_flat():
    signs = np.array([[1, 1], [0, -1], [-1, 0]])
    scores = np.array([1.0, 5.0, 2.0])  # dim 0: the 0 group (5) beats + (1) and - (2)
    A = gradient_step(scores, signs, np.ones(2), 1.0)
    assert A[0] == 0.0 and A[1] != 0.0
    assert (gradient_step(np.zeros(3), signs, np.ones(2), 1.0) == 0).all()


def test_policy_gradient_takes_exactly_the_hand_computed_step():
    model = Quadratic()
    trace = policy_gradient(model, START, iterations=1, repeats=1, seed=7)
    signs = np.random.default_rng(7).integers(-1, 2, size=(10, 6))
    candidates = np.clip(START + signs * EPS, GaitParams.LOWER.to_array(), GaitParams.UPPER.to_array())
    expected = START + gradient_step(model.evaluate(candidates), signs, EPS, 2.0)
    np.testing.assert_allclose(trace.policies[1], expected)


def test_a_zero_gradient_leaves_the_policy_where_it_is():
    trace = policy_gradient(Flat(), START, iterations=3, seed=0)
    assert all(np.array_equal(p, START) for p in trace.policies)


@pytest.mark.parametrize("search", [hill_climbing, policy_gradient])
def test_greedy_versions_never_lower_the_current_score(search):
    trace = search(Quadratic(noise=3.0, seed=1), START, iterations=40, greedy=True, seed=2)
    assert (np.diff(trace.scores) >= 0).all()
    assert trace.scores[-1] > trace.scores[0]


@pytest.mark.parametrize("search", [hill_climbing, policy_gradient])
def test_policies_stay_inside_the_bounds(search):
    corner = GaitParams.UPPER.to_array()
    trace = search(Quadratic(), corner, iterations=5, seed=0)
    policies = np.array(trace.policies)
    assert (policies <= GaitParams.UPPER.to_array()).all() and (policies >= GaitParams.LOWER.to_array()).all()


def test_trial_counts_per_iteration_on_both_models(short_sim):
    ndet = ql.NondeterministicModel(short_sim, seed=0)
    hc = hill_climbing(ndet, START, iterations=2, seed=0)
    assert hc.new_trials[1:] == [10, 10] and hc.measure_trials == [1, 0, 0]
    pg = policy_gradient(ql.NondeterministicModel(short_sim, seed=0), START, iterations=2, seed=0)
    assert pg.new_trials[1:] == [30, 30] and pg.memo_hits[1:] == [0, 0] and pg.measure_trials == [3, 3, 3]
    det = ql.DeterministicModel(short_sim, seed=0)
    pg_det = policy_gradient(det, START, iterations=2, seed=0)
    for new, hits in zip(pg_det.new_trials[1:], pg_det.memo_hits[1:]):
        assert new <= 10 and new + hits == 30
    assert pg_det.new_trials[1] == 10 and pg_det.measure_trials == [1, 1, 1]


def test_trace_round_trips_through_json():
    trace = hill_climbing(Quadratic(), START, iterations=3, seed=0)
    again = SearchTrace.from_json(trace.to_json())
    assert again == trace
    assert again.best_score == trace.best_score and again.best_policy == trace.best_policy
    assert json.loads(trace.to_json())["algorithm"] == "hill_climbing_1"


@pytest.mark.parametrize("make_model", [lambda sim: ql.NondeterministicModel(sim, seed=3),
                                        lambda sim: ql.DeterministicModel(sim, seed=3)])
def test_an_interrupted_search_resumes_to_the_uninterrupted_trace(short_sim, make_model):
    whole = policy_gradient(make_model(short_sim), START, iterations=3, seed=5)
    saved = []

    def stop_after_one(trace, record):
        saved.append(json.loads(json.dumps(record)))  # what a store would hold
        if record["iteration"] == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        policy_gradient(make_model(short_sim), START, iterations=3, seed=5, on_iteration=stop_after_one)
    assert [r["iteration"] for r in saved] == [0, 1]
    resumed = policy_gradient(make_model(short_sim), START, iterations=3, seed=5, resume=saved)
    assert dataclasses.replace(resumed, seconds=[]) == dataclasses.replace(whole, seconds=[])


def test_a_search_resumed_with_more_iterations_extends_the_shorter_run_bit_for_bit(short_sim):
    longer = hill_climbing(ql.DeterministicModel(short_sim, seed=2), START, iterations=4, seed=1)
    records = []
    hill_climbing(ql.DeterministicModel(short_sim, seed=2), START, iterations=2, seed=1,
                  on_iteration=lambda trace, record: records.append(json.loads(json.dumps(record))))
    model = ql.DeterministicModel(short_sim, seed=2)
    extended = hill_climbing(model, START, iterations=4, seed=1, resume=records)
    assert dataclasses.replace(extended, seconds=[]) == dataclasses.replace(longer, seconds=[])
    assert model.cache_hits == sum(longer.memo_hits)


def test_a_plain_object_is_not_taken_for_a_model():
    class OnlyEvaluate:
        def evaluate(self, policies):
            return np.zeros(len(policies))

    with pytest.raises(TypeError, match="wrap a plain function in FunctionModel"):
        hill_climbing(OnlyEvaluate(), START, iterations=1)


@pytest.mark.parametrize("kwargs, message", [({"iterations": 0}, "iterations must be a positive integer"),
                                             ({"perturbations": -1}, "perturbations must be a positive integer"),
                                             ({"eta": 0.0}, "eta must be a positive"),
                                             ({"start": START * 10}, "must lie inside the bounds")])
def test_bad_search_arguments_are_rejected(kwargs, message):
    arguments = {"start": START, **kwargs}
    search = policy_gradient if "eta" in kwargs else hill_climbing
    with pytest.raises(ValueError, match=message):
        search(Quadratic(), **arguments)


def test_recorded_perturbations_reproduce_the_step_taken():
    trace = policy_gradient(Quadratic(), START, iterations=2, repeats=1, seed=4)
    for i in (1, 2):
        signs, scores = np.array(trace.perturbation_signs[i]), np.array(trace.perturbation_scores[i])
        assert signs.shape == (10, 6) and set(np.unique(signs)) <= {-1, 0, 1}
        step = gradient_step(scores, signs, EPS, 2.0)
        np.testing.assert_allclose(np.array(trace.policies[i]) - trace.policies[i - 1], step)
    assert trace.perturbation_scores[0] == [] and trace.perturbation_falls[1] == [0.0] * 10


def test_a_start_outside_the_bounds_names_the_field():
    start = START.copy()
    start[3] = 0.9
    with pytest.raises(ValueError, match=r"fore_step = 0.9 not in \[-0.4, 0.4\]"):
        hill_climbing(Quadratic(), start, iterations=1)


def test_a_dimension_with_one_side_and_no_zero_group_contributes_nothing():
    signs = np.array([[1, 1], [1, -1], [1, 0]])  # dimension 0: every perturbation +eps; dimension 1: all three
    step = gradient_step(np.array([5.0, 1.0, 3.0]), signs, np.ones(2), 1.0)
    assert step[0] == 0 and step[1] > 0


def test_on_a_deterministic_score_hill_climbing_1_and_2_part_ways_once_every_move_is_worse():
    def peak():
        return FunctionModel(lambda x: -(((x - OPTIMUM) / EPS) ** 2).sum(axis=1))

    one = hill_climbing(peak(), START, iterations=40, seed=3, redraws=20)
    two = hill_climbing(peak(), START, iterations=40, greedy=True, seed=3, redraws=20)
    assert one.policies != two.policies  # at the peak every move is worse: 1 takes one, 2 stays
    assert any(b < a for a, b in zip(one.scores, one.scores[1:])) and all(
        b >= a for a, b in zip(two.scores, two.scores[1:]))


def test_a_step_cut_to_the_box_never_rounds_outside_it():
    from quadlearn.learning.search import SearchLoop

    origin = START.copy()
    origin[2] = 0.05149999999999982  # lift: origin + 1 x (0.02 - origin) rounds to 0.019999999999999997
    search = SearchLoop(Flat(), origin, 1, 1, 0, None, None, None)
    moved = search.keep_inside(origin, origin - 0.1 * np.eye(6)[2]).policies[0]
    assert moved[2] == GaitParams.LOWER.lift_height and GaitParams.from_array(moved)


def test_a_move_a_rounding_error_past_a_bound_lies_on_it_so_hill_climbing_reaches_the_box():
    """Issue 44's rerun: from 1.0 Hz in steps of 0.1, five steps give 1.5000000000000004 and the sixth
    1.6000000000000005; the box's 1.6 Hz must still be reachable (it was not, and every optimum stopped at 1.5)."""
    start = GaitParams.initial().to_array()
    start[1] = 1.0
    upper = np.array(SearchConfig().upper, dtype=float)
    upper[1] = 1.6
    others = [0, 2, 3, 4, 5]
    model = FunctionModel(lambda x: 1000 * x[:, 1] - np.abs(x[:, others] - start[others]).sum(axis=1))
    trace = hill_climbing(model, start, 12, 8, seed=0, epsilon=np.array([0.02, 0.1, 0.02, 0.02, 0.02, 0.02]),
                          upper=upper, redraws=20)
    assert 1.0 + 0.1 + 0.1 + 0.1 + 0.1 + 0.1 + 0.1 > 1.6  # the rounding the rule absorbs
    assert max(policy[1] for policy in trace.policies) == 1.6  # on the bound, exactly
    assert all(policy[1] <= 1.6 for policy in trace.policies)
