import zlib
from types import SimpleNamespace

import numpy as np
import pandas as pd

import quadlearn as ql
from quadlearn.analysis.chapter5 import optimum_neighbourhood
from quadlearn.analysis.rescoring import (
    Neighbourhood,
    Scan,
    best_held_rescored,
    neighbourhood,
    rescore_curves,
    rescored_optima,
    rescored_policies,
    sampled_iterations,
)
from quadlearn.learning.models import FunctionModel
from quadlearn.reporting.curves import curve_table, on_common_trials
from quadlearn.simulation.gait import FIELDS
from quadlearn.simulation.trial import fresh_seeds


def test_sampled_iterations_include_the_start_and_the_last():
    assert sampled_iterations(25, 10) == [0, 10, 20, 25] and sampled_iterations(3, 1) == [0, 1, 2, 3]


def test_a_curve_rescores_the_policy_held_at_each_sampled_iteration_against_the_search_trials(short_sim):
    trace = ql.policy_gradient(FunctionModel(lambda x: -np.abs(x - 0.1).sum(axis=1)), ql.GaitParams.initial(),
                               iterations=3, repeats=1, seed=0)
    data = rescore_curves(short_sim.config, {("PG1", "deterministic", 0): trace}, every=2, trials=3, seed=5)
    curve = data.curves["PG1/deterministic/0"]
    assert curve.iterations == [0, 2, 3]
    assert curve.trials_simulated == np.cumsum(trace.new_trials)[[0, 2, 3]].tolist() == [0, 20, 30]
    seeds = np.tile(fresh_seeds(np.random.default_rng(5), 3), 3)  # every sampled policy on the same 3 seeds
    policies = np.repeat([trace.policies[i] for i in (0, 2, 3)], 3, axis=0)
    np.testing.assert_array_equal(np.array(curve.scores).ravel(), short_sim.run(policies, seeds).speed_mm_s)
    table = curve_table(data)
    assert table["re-scored [mm/s]"].tolist() == [float(np.mean(s)) for s in curve.scores]


def test_a_reported_curve_rescores_the_policy_the_learner_reports_from_the_iterations_up_to_each_sample(short_sim):
    """definitions.LEARNER_OPTIMA at each sampled iteration (TRIALS_TO_REACH): hill climbing 1's best held policy so
    far, not the policy it holds (it moves to its best perturbation whether or not that is better)."""
    model = FunctionModel(lambda x: -np.abs(x - 0.1).sum(axis=1) + np.random.default_rng(len(x)).normal(0, 0.2))
    trace = ql.hill_climbing(model, ql.GaitParams.initial(), 6, 4, seed=1)
    held = rescore_curves(short_sim.config, {("HC1", "nondeterministic", 0): trace}, every=2, trials=2, seed=5)
    data = rescore_curves(short_sim.config, {("HC1", "nondeterministic", 0): trace}, every=2, trials=2, seed=5,
                          reported=True)
    curve = data.curves["HC1/nondeterministic/0"]
    best = [int(np.argmax(trace.scores[:i + 1])) for i in curve.iterations]
    seeds = np.tile(fresh_seeds(np.random.default_rng(5), 2), len(best))
    np.testing.assert_array_equal(np.array(curve.scores).ravel(), short_sim.run(
        np.repeat([trace.policies[i] for i in best], 2, axis=0), seeds).speed_mm_s)
    assert best != curve.iterations and curve.scores != held.curves["HC1/nondeterministic/0"].scores
    assert curve.trials_simulated == held.curves["HC1/nondeterministic/0"].trials_simulated


def test_on_a_common_trial_axis_a_run_holds_its_last_policy_until_its_next_point():
    table = pd.DataFrame({"seed": [0, 0, 0, 1, 1, 1], "trials simulated": [0, 10, 20, 0, 15, 30],
                          "re-scored [mm/s]": [1.0, 2.0, 3.0, 5.0, 6.0, 7.0]})
    axis, held = on_common_trials(table, points=3)  # up to the shortest run's trials
    assert axis.tolist() == [0, 10, 20] and held[0].tolist() == [1, 2, 3] and held[1].tolist() == [5, 5, 6]


def test_a_neighbourhood_scan_walks_each_step_on_the_optimums_own_trial_seeds_and_names_what_refuses_one(short_sim):
    start = ql.GaitParams.initial().to_array()
    eps, low, high = (getattr(ql.GaitParams, k).to_array() for k in ("EPSILON", "LOWER", "UPPER"))
    at_floor = start.copy()
    at_floor[2] = low[2]  # lift height at its bound: a step down leaves the box
    data = neighbourhood(short_sim, {"a": start, "b": at_floor}, eps, low, high, 2, np.random.default_rng(1))
    assert data.runs["b"].steps["lift_height"]["-1"] == "the box"
    moved = start.copy()
    moved[1] += eps[1]
    again = short_sim.run(np.array([start, start, moved, moved]), np.tile(data.trial_seeds, 2)).speed_mm_s
    assert data.runs["a"].own == again[:2].tolist()
    assert data.runs["a"].steps["speed"]["1"] == again[2:].tolist()
    up = short_sim.run(np.array([moved, moved]), np.array(data.trial_seeds)).airborne_fraction
    assert data.runs["a"].two_feet_up["speed"]["1"] == up.mean()
    assert "-1" not in data.runs["b"].two_feet_up["lift_height"]  # a refused step walked nothing


def test_an_optimum_is_interior_where_the_score_falls_on_both_sides_and_a_refused_step_names_its_limit():
    own = [500.0, 502.0, 498.0]
    steps = {"speed": {"-2": [480, 481, 479], "-1": [490, 492, 488], "1": [495, 497, 493], "2": [470, 471, 469]},
             "fore_step": {"-2": [480, 481, 479], "-1": [490, 491, 489], "1": "reach", "2": "reach"},
             "leg_width": {"-2": [520, 522, 518], "-1": [510, 512, 508], "1": [499, 503, 497], "2": [497, 500, 496]}}

    def scanned(two_feet_up: dict) -> Neighbourhood:
        return Neighbourhood({"HC1/deterministic/0": Scan(own, steps, two_feet_up)}, 3, [0, 1, 2], [-2, -1, 1, 2])

    table = optimum_neighbourhood(scanned({})).set_index("parameter")
    assert table.loc["speed", "interior"] and table.loc["speed", "down"] == table.loc["speed", "up"] == "falls"
    assert table.loc["fore_step", "up"] == "reach" and not table.loc["fore_step", "interior"]
    assert table.loc["leg_width", "down"] == "rises" and not table.loc["leg_width", "interior"]
    table = optimum_neighbourhood(scanned({"leg_width": {"-1": 0.2}})).set_index("parameter")  # the rise: no crawl
    assert table.loc["leg_width", "down"] == "rises, not a crawl" and table.loc["speed", "up"] == "falls"


class _LiftSim:
    """A stand-in simulator: two feet are up half the time when the lift is 0.2 m or more; counts its calls."""

    calls = 0
    config = ql.SimulatorConfig(crawl_limit=None)  # the searches before the crawl was kept inside them: the best held crawl

    def run(self, policies, seeds):
        self.calls += 1
        policies = np.asarray(policies)
        up = np.where(policies[:, 2] >= 0.2, 0.5, 0.0)
        zeros = np.zeros(len(policies))
        return SimpleNamespace(speed_mm_s=1000 * policies[:, 2] + seeds % 7, airborne_fraction=up, fell=zeros,
                               saturated=zeros, tracking_rms_mm=zeros, tracking_max_mm=zeros, least_foot_rise=zeros,
                               crawled=up < 0.15)


def test_a_policy_held_again_with_a_higher_score_is_the_runs_best_held_policy_at_that_score():
    """On the nondeterministic model a search may come back to a policy and hold it with a new score: the run's
    optimum is the policy behind its best held score, at the first iteration it held that score."""
    lifts, scores = [0.10, 0.12, 0.10, 0.14, 0.10], [500.0, 520.0, 540.0, 530.0, 540.0]
    rows = [{"algorithm": "HC1", "model": "nondeterministic", "seed": 0, "iteration": i, "score": score,
             **dict(zip(FIELDS, [0.6, 1.0, lift, 0.1, 0.1, 0.3]))} for i, (lift, score) in enumerate(zip(lifts, scores))]
    sim = _LiftSim()
    sim.config = ql.SimulatorConfig()  # the trials keep the crawl: the best held policy, crawl or not
    chosen = rescored_optima(sim, pd.DataFrame(rows), fresh_seeds(np.random.default_rng(0), 2))
    assert chosen.optimum_iteration == {"HC1/nondeterministic/0": 2}  # first held at 500, again at 540
    best = best_held_rescored(sim, pd.DataFrame(rows), chosen.trial_seeds)
    assert best.optimum_iteration == chosen.optimum_iteration


def test_a_runs_optimum_is_its_best_held_crawl_and_a_run_without_one_keeps_its_last_policy():
    lifts = {0: [0.30, 0.29, 0.28, 0.27, 0.26, 0.25, 0.24, 0.15, 0.14], 1: [0.10, 0.05], 2: [0.25, 0.24, 0.23]}
    rows = [{"algorithm": "HC1", "model": "deterministic", "seed": seed, "iteration": i, "score": 100.0 - i,
             **dict(zip(FIELDS, [0.6, 1.0, lift, 0.1, 0.1, 0.3]))}
            for seed, run in lifts.items() for i, lift in enumerate(run)]
    sim = _LiftSim()
    chosen = rescored_optima(sim, pd.DataFrame(rows), fresh_seeds(np.random.default_rng(0), 3))
    assert chosen.optimum_iteration == {"HC1/deterministic/0": 7, "HC1/deterministic/1": 0,
                                           "HC1/deterministic/2": 2}  # seed 2 has no crawl: its last policy
    assert [p.iteration for p in chosen.not_a_crawl["HC1/deterministic/0"]] == list(range(7))
    assert "HC1/deterministic/1" not in chosen.not_a_crawl
    seeds = chosen.trial_seeds["HC1/deterministic/0"]
    assert chosen.reevaluated["HC1/deterministic/0"] == (150 + np.array(seeds) % 7).tolist()
    assert seeds == chosen.trial_seeds["HC1/deterministic/1"]  # every optimum on the same fresh trials
    assert sim.calls == 4  # ranks 1, 2-3, 4-7 and 8-15 in batches, not 8 calls rank by rank
    own = {key: [k + 10 * i for i in range(3)] for k, key in enumerate(chosen.trial_seeds)}
    best = best_held_rescored(sim, pd.DataFrame(rows), own)  # each run's best held policy on its own seeds
    assert set(best.optimum_iteration.values()) == {0} and best.trial_seeds == own
    assert best.reevaluated["HC1/deterministic/1"] == (100 + np.array(own["HC1/deterministic/1"]) % 7).tolist()


def test_a_stores_runs_are_rescored_at_their_optimum_by_chapter_5s_rule(tmp_path, monkeypatch):
    from functools import partial

    from quadlearn.analysis import rescoring
    from quadlearn.experiments.config import default_config, override
    from quadlearn.experiments.grid import run_grid

    config = override(default_config(), {"grid.learners": ["HC1"], "grid.models": ["deterministic"],
                                         "grid.seeds": [0], "search.iterations": 3, "simulator.duration": 0.5})
    run_grid(config, tmp_path / "store", progress=False)
    grid = ql.load_grid(tmp_path / "store")
    assert grid.drop_duplicates(list(FIELDS)).score.nunique() > 1  # the run held more than one policy
    # a rule under which no policy is a crawl takes each run's last ranked policy, not its best held one
    nothing_crawls = partial(rescored_optima, crawl_limit=-1.0)
    monkeypatch.setattr(rescoring, "rescored_optima", nothing_crawls)
    scores = rescoring.store_trials({"s": tmp_path / "store"}, trials=2, seed=3).scores["s"]["HC1"]["0"]
    seeds = fresh_seeds(np.random.default_rng([3, zlib.crc32(b"s")]), 2)
    with ql.Simulator(config.simulator) as sim:
        chosen = nothing_crawls(sim, grid, seeds)
        best = rescoring.best_held_rescored(sim, grid, chosen.trial_seeds)
    assert scores == chosen.reevaluated["HC1/deterministic/0"] != best.reevaluated["HC1/deterministic/0"]


def test_where_the_trials_keep_the_crawl_a_runs_optimum_is_its_best_held_policy():
    from quadlearn.analysis.rescoring import CRAWL_LIMIT, optimum_crawl_limit
    from quadlearn.simulation.gait import TROT
    from quadlearn.simulation.trial import SimulatorConfig

    assert optimum_crawl_limit(SimulatorConfig(crawl_limit=None)) == CRAWL_LIMIT  # searches before: the best held crawl
    assert optimum_crawl_limit(SimulatorConfig()) == np.inf  # the search's own score is the crawl's (the default)
    assert optimum_crawl_limit(SimulatorConfig(gait=TROT, crawl_limit=None)) == np.inf  # a trot is no crawl
    lifts = [0.30, 0.29, 0.15]  # its best held policies have two feet up half the time (_LiftSim)
    rows = [{"algorithm": "HC1", "model": "deterministic", "seed": 0, "iteration": i, "score": 100.0 - i,
             **dict(zip(FIELDS, [0.6, 1.0, lift, 0.1, 0.1, 0.3]))} for i, lift in enumerate(lifts)]
    kept = _LiftSim()
    kept.config = SimulatorConfig()  # its trials kept the crawl themselves (the default)
    chosen = rescored_optima(kept, pd.DataFrame(rows), fresh_seeds(np.random.default_rng(0), 3))
    assert chosen.optimum_iteration == {"HC1/deterministic/0": 0} and not chosen.not_a_crawl


def test_reported_policies_are_walked_on_the_seeds_every_run_shares_and_keep_their_iterations(short_sim):
    start = np.array(ql.GaitParams.initial().to_array())
    policies = {"CMA/nondeterministic/0": (7, start + 0.01), "GP/nondeterministic/0": (9, start)}
    seeds = np.array([11, 12])
    data = rescored_policies(short_sim, policies, seeds)
    alone = short_sim.run(np.repeat(start[None], 2, axis=0), seeds)
    assert data.reevaluated["GP/nondeterministic/0"] == alone.speed_mm_s.tolist()
    assert data.crawled["GP/nondeterministic/0"] == alone.crawled.tolist()  # whether each kept the crawl
    assert data.reevaluated["CMA/nondeterministic/0"] != data.reevaluated["GP/nondeterministic/0"]
    assert data.optimum_iteration == {"CMA/nondeterministic/0": 7, "GP/nondeterministic/0": 9}
    assert data.trial_seeds["CMA/nondeterministic/0"] == [11, 12] and data.not_a_crawl == {}
