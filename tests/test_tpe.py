"""TPE (optuna, ask/tell) as a learner of the registry."""

import dataclasses
import json

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.experiments.config import default_config, override
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.tpe import tpe
from quadlearn.simulation.gait import GaitParams

EPS = GaitParams.EPSILON.to_array()
START = GaitParams.initial().to_array()
# A concave function of six parameters with its peak at a known point, none of the tests' others.
PEAK = START + EPS * np.array([-4, 3, 3, -2, 4, -3])
WEIGHTS = np.array([0.8, 1.2, 1.0, 2.0, 0.6, 1.0])


def dome():
    return FunctionModel(lambda x: 600 - (WEIGHTS * ((x - PEAK) / EPS) ** 2).sum(axis=1))


def test_tpe_gets_within_two_epsilon_of_a_known_optimum_in_400_evaluations():
    trace = tpe(dome(), START, trials=400, seed=0)
    assert (np.abs(trace.best_policy.to_array() - PEAK) <= 2 * EPS).all()
    assert sum(trace.new_trials) <= 400


def test_one_generation_is_one_evaluate_call_of_the_whole_batch():
    calls = []
    model = dome()
    evaluate = model.evaluate
    model.evaluate = lambda policies: calls.append(len(policies)) or evaluate(policies)
    trace = tpe(model, START, trials=30, batch=10, seed=0)
    assert calls == [1, 10, 10, 10] and trace.iterations == 3


def test_the_same_seed_gives_the_same_trace_and_another_seed_another():
    first, again, other = (tpe(dome(), START, trials=60, seed=s) for s in (1, 1, 2))
    assert dataclasses.replace(first, seconds=[]) == dataclasses.replace(again, seconds=[])
    assert first.policies != other.policies


def test_the_held_policy_is_the_best_so_far_and_never_gets_worse():
    trace = tpe(dome(), START, trials=100, seed=3)
    assert all(b >= a for a, b in zip(trace.scores, trace.scores[1:]))
    assert trace.scores[-1] == max(max(s) for s in trace.perturbation_scores if s)


def test_a_resumed_run_equals_the_uninterrupted_run_bit_for_bit(short_sim):
    whole = tpe(ql.NondeterministicModel(short_sim, seed=4), START, trials=24, batch=8, seed=5)
    records = []

    def stop_after_two(trace, record):
        records.append(json.loads(json.dumps(record)))
        if record["iteration"] == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tpe(ql.NondeterministicModel(short_sim, seed=4), START, trials=24, batch=8, seed=5, on_iteration=stop_after_two)
    resumed = tpe(ql.NondeterministicModel(short_sim, seed=4), START, trials=24, batch=8, seed=5, resume=records)
    assert dataclasses.replace(resumed, seconds=[]) == dataclasses.replace(whole, seconds=[])


def test_tpe_runs_in_a_grid_from_the_registry(tmp_path):
    config = override(default_config(), {"grid.learners": ["TPE"], "grid.models": ["deterministic"],
                                         "grid.seeds": [0], "search.iterations": 2, "search.perturbations": 3,
                                         "simulator.duration": 1.0})
    traces = ql.run_grid(config, tmp_path, progress=False)
    assert [trace.iterations for trace in traces.values()] == [2]
    assert (ql.load_grid(tmp_path).algorithm == "TPE").all()


@pytest.mark.parametrize("arguments, message", [({"trials": 5, "batch": 9}, "trials = 5 is less than one generation"),
                                                ({"trials": 10, "batch": 0}, "batch must be a positive integer"),
                                                ({"trials": 10, "start": START * 10}, "start must lie inside the bounds")])
def test_bad_tpe_settings_name_the_value(arguments, message):
    with pytest.raises(ValueError, match=message):
        tpe(dome(), **{"start": START, **arguments})
