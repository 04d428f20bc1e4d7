"""CMA-ES (pycma, with and without its noise handling), TPE (optuna) and the Gaussian process (TuRBO on
scikit-learn), the black-box learners of the registry: the same tests."""

import dataclasses
import json

import numpy as np
import optuna
import pytest

import quadlearn as ql
from quadlearn.experiments.config import default_config, override
from quadlearn.learning.cma import REEVALUATIONS, cma_es
from quadlearn.learning.gp import gp_turbo
from quadlearn.learning.learners import learner
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import SearchTrace
from quadlearn.learning.tpe import tpe
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.reach import Demands

EPS = GaitParams.EPSILON.to_array()
START = GaitParams.initial().to_array()
# A concave function of six parameters with its peak at a known point inside the box, none of the tests' others.
PEAK = START + EPS * np.array([3, -4, 2, 5, -3, 2])
WEIGHTS = np.array([1.0, 0.5, 2.0, 1.0, 0.7, 1.5])


def bowl():
    return FunctionModel(lambda x: 900 - (WEIGHTS * ((x - PEAK) / EPS) ** 2).sum(axis=1))


def cma(model, trials, size=None, seed=0, **more):
    return cma_es(model, START, trials, size, seed, **more)


def cma_noise_handling(model, trials, size=None, seed=0, **more):
    """CMA-ES with noise handling, `size` trials a generation (as the registry runs it): re-evaluations included."""
    popsize = None if size is None else size - REEVALUATIONS
    return cma_es(model, START, trials, popsize, seed, noise_handling=True, **more)


def parzen(model, trials, size=None, seed=0, **more):
    return tpe(model, START, trials, 10 if size is None else size, seed, **more)


def gaussian(model, trials, size=None, seed=0, **more):
    return gp_turbo(model, START, trials, 10 if size is None else size, seed, **more)


LEARNERS = {"CMA": cma, "CMA-NH": cma_noise_handling, "TPE": parzen, "GP": gaussian}


@pytest.mark.parametrize("name, seed", [("CMA", 3), ("CMA-NH", 0), pytest.param("TPE", 0, marks=pytest.mark.slow)])
def test_each_gets_within_two_epsilon_of_a_known_optimum_in_400_evaluations(name, seed):
    trace = LEARNERS[name](bowl(), 400, seed=seed)
    assert (np.abs(trace.best_policy.to_array() - PEAK) <= 2 * EPS).all()
    assert sum(trace.new_trials) <= 400


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_one_generation_is_one_evaluate_call_of_the_whole_population(name):
    calls = []
    model = bowl()
    evaluate = model.evaluate
    model.evaluate = lambda policies: calls.append(len(policies)) or evaluate(policies)
    trace = LEARNERS[name](model, 30, 10)
    assert calls == [1, 10, 10, 10] and trace.iterations == 3


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_the_same_seed_gives_the_same_trace_and_another_seed_another(name):
    first, again, other = (LEARNERS[name](bowl(), 90, seed=s) for s in (1, 1, 2))
    assert dataclasses.replace(first, seconds=[]) == dataclasses.replace(again, seconds=[])
    assert first.policies != other.policies


def resumed_after(run, iteration: int):
    """Return the trace of `run(**options)` interrupted after `iteration` and resumed from its records."""
    records = []

    def stop(trace, record):
        records.append(json.loads(json.dumps(record)))
        if record["iteration"] == iteration:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(on_iteration=stop)
    return run(resume=records)


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_a_resumed_run_equals_the_uninterrupted_run_bit_for_bit(name, short_sim):
    def run(**options):
        return LEARNERS[name](ql.NondeterministicModel(short_sim, seed=4), 27, 9, seed=5, **options)

    assert dataclasses.replace(resumed_after(run, 2), seconds=[]) == dataclasses.replace(run(), seconds=[])


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_cells_batched_together_in_a_grid_give_the_traces_they_give_alone(name, tmp_path):
    config = override(default_config(), {"grid.learners": [name], "grid.seeds": [0, 1], "search.iterations": 2,
                                         "search.perturbations": 4, "simulator.duration": 1.0})
    together = ql.run_grid(config, tmp_path / "together", progress=False)
    for seed in (0, 1):
        alone = ql.run_grid(override(config, {"grid.seeds": [seed]}), tmp_path / f"alone{seed}", progress=False)
        for cell, trace in alone.items():
            assert trace.scores == together[cell].scores and trace.policies == together[cell].policies
    assert (ql.load_grid(tmp_path / "together").algorithm == name).all()


@pytest.mark.slow
def test_the_parzen_estimator_models_the_points_it_evaluated_where_most_of_the_box_is_out_of_reach():
    def ball(policies):  # reachable within 10 epsilons of the start; the peak lies inside, the box far outside
        return Demands(np.maximum(np.linalg.norm((policies - START) / EPS, axis=1) - 10, 0) * 0.01,
                       np.zeros(len(policies)))

    model = FunctionModel(bowl().function, demands=ball)
    trace = parzen(model, 400, seed=0)
    assert np.abs((trace.best_policy.to_array() - PEAK) / EPS).max() <= 2.5


def test_the_parzen_estimators_held_policy_is_the_best_so_far_and_never_gets_worse():
    trace = parzen(bowl(), 100, seed=3)
    assert all(b >= a for a, b in zip(trace.scores, trace.scores[1:]))
    assert trace.scores[-1] == max(max(s) for s in trace.perturbation_scores if s)


def test_noise_handling_widens_the_step_where_scores_are_only_noise():
    noise = np.random.default_rng(0)
    model = FunctionModel(lambda x: noise.normal(size=len(x)))
    spread = {handling: np.std(np.array(cma_es(model, START, 300, 8, 1, noise_handling=handling).policies[-20:])
                               / EPS, axis=0).mean() for handling in (False, True)}
    assert spread[True] > 1.5 * spread[False]


def test_noise_handling_re_evaluates_the_first_candidates_and_tells_their_first_scores():
    trace = cma_noise_handling(bowl(), 50, 10, seed=2)
    for scores in trace.perturbation_scores[1:]:
        assert len(scores) == 10 and scores[8:] == scores[:REEVALUATIONS]  # a deterministic bowl scores the same


@pytest.mark.parametrize("learner, arguments, message", [
    (cma_es, {"trials": 5, "popsize": 9}, "trials = 5 is less than one generation"),
    (cma_es, {"trials": 10, "popsize": 1}, "popsize must be at least 2"),
    (cma_es, {"trials": 10, "start": START * 10}, "start must lie inside the bounds"),
    (cma_es, {"trials": 10, "popsize": 9, "noise_handling": True}, "one generation of 11 trials"),
    (tpe, {"trials": 5, "batch": 9}, "trials = 5 is less than one generation"),
    (tpe, {"trials": 10, "batch": 0}, "batch must be a positive integer"),
    (tpe, {"trials": 10, "start": START * 10}, "start must lie inside the bounds")])
def test_bad_settings_name_the_value(learner, arguments, message):
    with pytest.raises(ValueError, match=message):
        learner(bowl(), **{"start": START, **arguments})


def test_the_registry_refuses_a_noise_handled_population_below_two():
    with pytest.raises(ValueError, match="perturbations = 3 leaves a population of 1"):
        learner("CMA-NH").run(bowl(), dataclasses.replace(ql.SearchConfig(), perturbations=3), 0)


def ball(policies):
    """Reachable within 10 epsilons of the start (a curved boundary); the bowl's peak lies inside, the box outside."""
    return Demands(np.maximum(np.linalg.norm((policies - START) / EPS, axis=1) - 10, 0) * 0.01,
                   np.zeros(len(policies)))


def test_the_gaussian_process_climbs_a_noisy_bowl_inside_a_curved_space_in_200_trials():
    noise = np.random.default_rng(7)
    asked = []

    def score(x):
        asked.append(x.copy())
        return bowl().function(x) + 5.0 * noise.standard_normal(len(x))

    trace = gaussian(FunctionModel(score, demands=ball), 200, seed=0)
    held = np.array(trace.policies[-1])[None]  # the policy its model believes best
    assert bowl().function(held)[0] >= 875  # the start is at 838, the peak at 900; noise sd 5
    assert ball(np.concatenate(asked)).reachable.all()  # nothing outside the space was simulated
    assert sum(trace.new_trials) <= 200


def test_a_windowed_parzen_estimator_still_climbs_and_resumes_bit_for_bit(short_sim):
    trace = parzen(bowl(), 200, seed=3, window=40)
    assert trace.settings["window"] == 40 and trace.best_score > bowl().function(START[None])[0] + 25

    def run(**options):
        return parzen(ql.NondeterministicModel(short_sim, seed=4), 36, 6, seed=5, window=8, **options)

    assert dataclasses.replace(resumed_after(run, 3), seconds=[]) == dataclasses.replace(run(), seconds=[])


def test_a_windowed_parzen_estimator_resumed_past_its_window_asks_only_for_the_generations_left(monkeypatch):
    asks = []
    ask = optuna.study.Study.ask
    monkeypatch.setattr(optuna.study.Study, "ask", lambda self, *args, **kwargs: asks.append(1) or ask(self, *args, **kwargs))

    def run(**options):  # a window of 5 and the 25 best: every generation after the third fits a fresh study
        return parzen(bowl(), 80, 10, seed=2, window=5, **options)

    whole = run()
    asked_by_the_whole_run = len(asks)
    asks.clear()
    resumed = resumed_after(run, 5)  # the interrupted run asks for generations 1-5, the resumed one for 6-8 alone
    assert dataclasses.replace(resumed, seconds=[]) == dataclasses.replace(whole, seconds=[])
    assert len(asks) == asked_by_the_whole_run


def test_cma_es_reports_its_distributions_mean_rebuilt_from_its_trace(monkeypatch):
    """Issue 44: CMA-ES's reported policy is its distribution's mean, rebuilt from a run's trace (as a store gives it
    back) as a resumed run rebuilds its state: after every generation the mean the live run had (in the box, as pycma
    takes it), with noise handling too; and inside the box where the peak lies beyond it."""
    from quadlearn.learning import cma as cma_module
    from quadlearn.learning.cma import distribution_mean

    live, tell = [], cma_module.Evolution.tell

    def telling(self, candidates, scores):
        tell(self, candidates, scores)
        es = self.es
        live.append(np.asarray(es.gp.pheno(es.mean, into_bounds=es.boundary_handler.repair)) * self.search.epsilon)

    monkeypatch.setattr(cma_module.Evolution, "tell", telling)
    for run in (cma, cma_noise_handling):
        live.clear()
        trace = SearchTrace.from_json(run(bowl(), 240, seed=3).to_json())
        means = list(live)
        assert len(means) == trace.iterations > 10
        np.testing.assert_allclose(distribution_mean(trace, bowl(), 0), START)
        for k in (1, 7, trace.iterations):
            np.testing.assert_array_equal(distribution_mean(trace, bowl(), k), means[k - 1])
    far = FunctionModel(lambda x: 900 - (((x - (START + 40 * EPS)) / EPS) ** 2).sum(axis=1))  # beyond the box
    beyond = cma(far, 240, seed=3)
    mean = distribution_mean(beyond, far)
    lower, upper = np.array(beyond.settings["lower"]), np.array(beyond.settings["upper"])
    assert (mean >= lower).all() and (mean <= upper).all() and (upper - mean < 0.1 * (upper - lower)).all()
    with pytest.raises(ValueError, match="generations = 999"):
        distribution_mean(trace, bowl(), 999)
    with pytest.raises(ValueError, match="tpe"):
        distribution_mean(parzen(bowl(), 20), bowl())


def test_each_learner_reports_the_policy_its_method_prescribes_for_a_noisy_objective():
    """Issue 44 (definitions.LEARNER_OPTIMA): hill climbing and TPE their best held policy within the iterations
    given, the Gaussian process the incumbent it chose from the points evaluated in them (held at the next
    iteration), CMA-ES its distribution's mean after them."""
    from quadlearn.learning.cma import distribution_mean

    model = bowl()
    for name, run in (("HC1", None), ("TPE", parzen), ("GP", gaussian), ("CMA", cma)):
        trace = (ql.hill_climbing(model, START, 12, 4, seed=2) if run is None else run(model, 60, 5, seed=2))
        upto = trace.iterations - 4
        iteration, policy = learner(name).reports(trace, model, upto)
        if name in ("HC1", "TPE"):
            assert iteration == trace.scores.index(max(trace.scores[:upto + 1]))
        elif name == "GP":
            evaluated = [trace.scores[0]] + [s for scores in trace.perturbation_scores[1:upto + 1] for s in scores]
            later = [s for scores in trace.perturbation_scores[upto + 1:] for s in scores]
            assert iteration == upto + 1 and trace.scores[iteration] in evaluated
            assert learner(name).reports(trace, model, trace.iterations)[0] == trace.iterations
            assert set(later) - set(evaluated)  # later points exist that the choice could not see
        else:
            np.testing.assert_array_equal(policy, distribution_mean(trace, model, upto))
        if name != "CMA":
            np.testing.assert_array_equal(policy, trace.policies[iteration])
