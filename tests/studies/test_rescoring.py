import numpy as np
import pandas as pd

import quadlearn as ql
from quadlearn.learning.models import FunctionModel
from quadlearn.reporting.curves import curve_table, on_common_trials
from quadlearn.simulation.trial import fresh_seeds
from quadlearn.studies.rescoring import rescore_curves, sampled_iterations


def test_sampled_iterations_include_the_start_and_the_last():
    assert sampled_iterations(25, 10) == [0, 10, 20, 25] and sampled_iterations(3, 1) == [0, 1, 2, 3]


def test_a_curve_rescores_the_policy_held_at_each_sampled_iteration_against_the_search_trials(short_sim):
    trace = ql.policy_gradient(FunctionModel(lambda x: -np.abs(x - 0.1).sum(axis=1)), ql.GaitParams.initial(),
                               iterations=3, repeats=1, seed=0)
    data = rescore_curves(short_sim.config, {("PG1", "deterministic", 0): trace}, every=2, trials=3, seed=5)
    curve = data["curves"]["PG1/deterministic/0"]
    assert curve["iterations"] == [0, 2, 3]
    assert curve["trials_simulated"] == np.cumsum(trace.new_trials)[[0, 2, 3]].tolist() == [0, 20, 30]
    seeds = np.tile(fresh_seeds(np.random.default_rng(5), 3), 3)  # every sampled policy on the same 3 seeds
    policies = np.repeat([trace.policies[i] for i in (0, 2, 3)], 3, axis=0)
    np.testing.assert_array_equal(np.array(curve["scores"]).ravel(), short_sim.run(policies, seeds).speed_mm_s)
    table = curve_table(data)
    assert table["re-scored [mm/s]"].tolist() == [float(np.mean(s)) for s in curve["scores"]]


def test_on_a_common_trial_axis_a_run_holds_its_last_policy_until_its_next_point():
    table = pd.DataFrame({"seed": [0, 0, 0, 1, 1, 1], "trials simulated": [0, 10, 20, 0, 15, 30],
                          "re-scored [mm/s]": [1.0, 2.0, 3.0, 5.0, 6.0, 7.0]})
    axis, held = on_common_trials(table, points=3)  # up to the shortest run's trials
    assert axis.tolist() == [0, 10, 20] and held[0].tolist() == [1, 2, 3] and held[1].tolist() == [5, 5, 6]
