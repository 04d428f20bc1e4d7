import dataclasses

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.simulation.gait import GaitParams


def neighbours():
    base = GaitParams.initial().to_array()
    return [base, base + GaitParams.EPSILON.to_array() * [1, 0, 0, 0, 0, 0]]


def test_deterministic_model_is_a_fixed_function_of_its_seed(short_sim):
    a = ql.DeterministicModel(short_sim, seed=7, scenarios=2).evaluate(neighbours())
    b = ql.DeterministicModel(short_sim, seed=7, scenarios=2).evaluate(neighbours())
    c = ql.DeterministicModel(short_sim, seed=8, scenarios=2).evaluate(neighbours())
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_deterministic_score_is_the_mean_over_its_scenarios(short_sim):
    model = ql.DeterministicModel(short_sim, seed=1, scenarios=3)
    score = model.evaluate([GaitParams.initial()])[0]
    direct = short_sim.run([GaitParams.initial()] * 3, seeds=model.scenario_seeds).speed_mm_s.mean()
    assert score == direct
    assert model.trials_run == 3


def test_memo_table_returns_the_stored_score_without_simulating(short_sim):
    model = ql.DeterministicModel(short_sim, seed=0, scenarios=2)
    first = model.evaluate(neighbours())
    assert (model.trials_run, model.cache_hits) == (4, 0)

    class Broken:
        def run(self, *args, **kwargs):
            raise AssertionError("the memo table should have answered")

    model.sim = Broken()
    again = model.evaluate(neighbours()[::-1] + neighbours())
    assert np.array_equal(again, np.concatenate([first[::-1], first]))
    assert (model.trials_run, model.cache_hits) == (4, 4)


def test_duplicates_within_one_call_are_simulated_once(short_sim):
    model = ql.DeterministicModel(short_sim, seed=0, scenarios=1)
    scores = model.evaluate([GaitParams.initial()] * 3)
    assert len(set(scores.tolist())) == 1
    assert (model.trials_run, model.cache_hits) == (1, 2)


def test_nondeterministic_model_draws_fresh_noise_but_repeats_from_its_seed(short_sim):
    policies = [GaitParams.initial()] * 3
    a = ql.NondeterministicModel(short_sim, seed=0)
    first, second = a.evaluate(policies), a.evaluate(policies)
    assert len(set(first.tolist())) == 3
    assert not np.array_equal(first, second)
    b = ql.NondeterministicModel(short_sim, seed=0)
    assert np.array_equal(b.evaluate(policies), first)
    assert a.trials_run == 6 and a.cache_hits == 0


@pytest.mark.parametrize("scenarios", [0, -1, 1.5, True])
def test_scenarios_must_be_a_positive_integer(short_sim, scenarios):
    with pytest.raises(ValueError, match="scenarios must be a positive integer"):
        ql.DeterministicModel(short_sim, scenarios=scenarios)


def test_models_report_which_policies_fell_and_the_memo_table_remembers_it(sim):
    from tests.test_trial import UNSTABLE
    sim = ql.Simulator(dataclasses.replace(sim.config, crawl_limit=None))  # whole trials: the limit ends them first
    model = ql.DeterministicModel(sim, seed=0, scenarios=6)
    model.evaluate([UNSTABLE, GaitParams.initial()])
    fraction = model.last_falls[0]
    assert 0 < fraction <= 1 and model.last_falls[1] == 0
    model.evaluate([GaitParams.initial(), UNSTABLE])
    assert model.last_falls.tolist() == [0.0, fraction] and model.trials_run == 12
    restored = ql.DeterministicModel(sim, seed=0, scenarios=6)
    restored.restore([model.checkpoint()])
    restored.evaluate([UNSTABLE])
    assert restored.last_falls.tolist() == [fraction] and restored.cache_hits == model.cache_hits + 1
    ndet = ql.NondeterministicModel(sim, seed=0)
    ndet.evaluate([UNSTABLE] * 6)
    assert set(ndet.last_falls.tolist()) <= {0.0, 1.0} and ndet.falls == int(ndet.last_falls.sum())


def test_models_report_the_trials_the_crawl_limit_cut_short_and_the_memo_table_remembers_it(short_sim):
    overlapping = ql.GaitDesign(swing_pause=0.0)  # two feet up too long: cut short
    limited = ql.Simulator(dataclasses.replace(short_sim.config, gait=overlapping, crawl_limit=0.05))
    start = GaitParams.initial()
    model = ql.DeterministicModel(limited, seed=0, scenarios=2)
    for _ in range(2):
        model.evaluate([start])
        assert model.last_cut_short.tolist() == [1.0] and model.last_falls.tolist() == [0.0]
    assert model.cache_hits == 1
    state = model.checkpoint()
    saved_before = {**state, "table": [row[:3] for row in state["table"]]}  # (policy, score, fell): no cut share
    restored = ql.DeterministicModel(limited, seed=0, scenarios=2)
    restored.restore([saved_before])
    assert restored.evaluate([start]).tolist() == model.evaluate([start]).tolist()
    assert np.isnan(restored.last_cut_short).all() and restored.trials_run == model.trials_run == 2
    ndet = ql.NondeterministicModel(limited, seed=0)
    ndet.evaluate([start] * 2)
    assert ndet.last_cut_short.tolist() == [1.0, 1.0]
    whole = ql.DeterministicModel(short_sim, seed=0, scenarios=2)
    whole.evaluate([start])
    assert whole.last_cut_short.tolist() == [0.0]


def test_checkpoints_hold_only_what_changed_and_replay_to_the_same_table(short_sim):
    model = ql.DeterministicModel(short_sim, seed=0)
    model.evaluate(neighbours()[:1])
    first = model.checkpoint()
    model.evaluate(neighbours())
    second = model.checkpoint()
    assert len(first["table"]) == 1 and len(second["table"]) == 1 and model.checkpoint()["table"] == []
    replayed = ql.DeterministicModel(short_sim, seed=0)
    replayed.restore([first, second])
    assert replayed.table == model.table and replayed.cache_hits == model.cache_hits == 1
