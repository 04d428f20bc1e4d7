"""Learning on the hardware proxy with a robot's budget: the runs' budgets, the picks, the paired re-scoring and
the verdicts."""

import dataclasses
import math

import numpy as np
import pytest

from quadlearn.analysis import proxy, robot_budget
from quadlearn.analysis.robot_budget import REFERENCE, Budgets, ProxyTrials, RescoredPick
from quadlearn.experiments.config import default_config, override
from quadlearn.experiments.grid import run_grid
from quadlearn.experiments.keys import BudgetKey
from quadlearn.learning.learners import LEARNERS
from quadlearn.learning.models import FunctionModel


def test_every_learner_runs_the_fewest_iterations_that_spend_twice_the_largest_budget_on_the_proxy():
    start = np.array(default_config().search.start) + 0.01
    parts = robot_budget.budget_configs(default_config(), start)
    seen = set()
    for part in parts:
        assert part.simulator == proxy.hardware_proxy(default_config()).simulator
        assert part.grid.models == ("nondeterministic",) and np.allclose(part.search.start, start)
        for name in part.grid.learners:
            per = LEARNERS[name].trials_per_iteration(part.search)
            needed = robot_budget.SIZED_FOR
            assert per * part.search.iterations >= needed > per * (part.search.iterations - 1)
            seen.add(name)
    assert seen == set(robot_budget.ROBOT_LEARNERS)
    assert {LEARNERS[n].trials_per_iteration(parts[0].search) for n in ("HC1", "PG1")} == {10, 30}


@pytest.mark.parametrize("name", robot_budget.ROBOT_LEARNERS)
def test_each_learner_declares_the_trials_one_of_its_iterations_simulates(name):
    model = FunctionModel(lambda x: -(x ** 2).sum(axis=1))  # an analytic function: no memo table, nothing left out
    search = default_config().search
    trace = LEARNERS[name].run(model, dataclasses.replace(search, iterations=2), 0)
    assert trace.new_trials[1:] == [LEARNERS[name].trials_per_iteration(search)] * 2


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Hill Climbing 1, Policy Gradient 2, CMA-ES and the Gaussian process on the proxy from the start, 1 s trials,
    one seed (the control range is physics: the start asks beyond it on the proxy's slower servos)."""
    store = tmp_path_factory.mktemp("robot_budget") / "from_start"
    config = override(default_config(), {"simulator.duration": 1.0, "grid.seeds": [0], "simulator.control_limit": None})
    chosen = {"HC1", "PG2", "CMA", "GP"}
    parts = [override(part, {"grid.learners": [n for n in part.grid.learners if n in chosen], "search.iterations": 3})
             for part in robot_budget.budget_configs(config, config.search.start) if chosen & set(part.grid.learners)]
    traces = {}
    for part in parts:
        traces |= run_grid(part, store, progress=False)
    return config, store, traces


def test_a_pick_is_the_best_held_policy_within_the_budget_and_a_budget_not_spent_has_none(runs):
    _, store, traces = runs
    picks = robot_budget.budget_picks(store, [5, 20, 99, 1000])
    hc1, pg2 = traces[("HC1", "nondeterministic", 0)], traces[("PG2", "nondeterministic", 0)]
    assert np.cumsum(hc1.new_trials).tolist() == [0, 10, 20, 30] and np.cumsum(pg2.new_trials)[-1] == 99
    assert picks[BudgetKey("HC1", 0, 5)].iteration == 0 and picks[BudgetKey("HC1", 0, 5)].trials == 0
    best, twenty = int(np.argmax(hc1.scores[:3])), picks[BudgetKey("HC1", 0, 20)]
    assert twenty.iteration == best and twenty.held == hc1.scores[best]
    assert twenty.policy == list(hc1.policies[best]) and twenty.trials == 20
    assert picks[BudgetKey("PG2", 0, 99)].trials == 99 and picks[BudgetKey("PG2", 0, 20)].iteration == 0
    assert BudgetKey("HC1", 0, 99) not in picks and BudgetKey("HC1", 0, 1000) not in picks
    assert all(pick.falls_while_learning >= 0 for pick in picks.values())


def test_a_reported_pick_is_the_policy_the_learners_method_reports_from_its_trials_within_the_budget(runs):
    """definitions.BUDGET_PICK: hill climbing's pick stays its best held; the Gaussian process's is the incumbent it
    chose from the points within the budget; CMA-ES's is its distribution's mean after them, a policy it never
    held (no held score)."""
    from quadlearn.learning.cma import distribution_mean
    from quadlearn.simulation.trial import Simulator

    config, store, traces = runs
    held, reported = robot_budget.budget_picks(store, [20]), robot_budget.budget_picks(store, [20], reported=True)
    assert reported[BudgetKey("HC1", 0, 20)] == held[BudgetKey("HC1", 0, 20)]
    gp, cma = traces[("GP", "nondeterministic", 0)], traces[("CMA", "nondeterministic", 0)]
    gp_pick = reported[BudgetKey("GP", 0, 20)]  # chosen from the points within the budget, when the next began
    assert gp_pick.iteration == 3 and gp_pick.held == gp.scores[3] and gp_pick.policy == list(gp.policies[3])
    with Simulator(robot_budget.budget_configs(config, config.search.start)[0].simulator) as sim:
        mean = distribution_mean(cma, FunctionModel(lambda x: np.zeros(len(x)), demands=sim.demands), 2)
    pick = reported[BudgetKey("CMA", 0, 20)]
    assert pick.iteration == 2 and pick.policy == mean.tolist() and math.isnan(pick.held)
    assert pick.policy != held[BudgetKey("CMA", 0, 20)].policy and pick.trials == 20


def test_every_policy_of_a_seed_is_rescored_on_the_same_fresh_trials(runs):
    config, store, _ = runs
    picks = {"start": robot_budget.budget_picks(store, [5, 20]), "simulation": {}}
    reference = np.array(config.search.start) + np.array([0, 0.05, 0, 0, 0, 0])
    data = robot_budget.rescore(config, picks, reference, trials=2, seed=0)
    # the pick within 5 trials is the start itself: the same trials give the same scores, bit for bit
    assert data.picks["start"]["HC1/0/5"].scores == data.start["0"].scores
    assert data.simulation_optimum["0"].scores != data.start["0"].scores
    again = robot_budget.rescore(config, picks, reference, trials=2, seed=0)
    assert again == data


def synthetic(effects: dict[str, float], seeds: int = 10, reference: float = 500.0) -> Budgets:
    """A budgets record: every learner's picks from the simulation score the reference plus its effect (and a
    seed's common noise), 100 trials, one fall each."""
    rng = np.random.default_rng(1)
    data = Budgets(2, 0, {}, {}, {"start": {}, "simulation": {}})
    for seed in range(seeds):
        common = rng.normal(0, 5, size=2)
        data.simulation_optimum[str(seed)] = ProxyTrials((reference + common).tolist(), 0)
        data.start[str(seed)] = ProxyTrials((200 + common).tolist(), 0)
        for name, effect in effects.items():
            data.picks["simulation"][f"{name}/{seed}/100"] = RescoredPick(
                3, [0.0] * 6, 0.0, 100, 1, (reference + effect + common + rng.normal(0, 1, size=2)).tolist(), 0)
    return data


def test_fine_tuning_is_judged_paired_against_the_simulations_optimum_with_a_two_percent_margin():
    data = synthetic({"HC1": 40.0, "CMA": 4.0, "GP": -30.0})
    decided = robot_budget.budget_claims(data).set_index("claim")
    claim = "{} fine-tuning from the simulation, 100 trials, beats the simulation's optimum on the proxy"
    verdict = {name: decided.loc[claim.format(name), "verdict"] for name in ("HC1", "CMA", "GP")}
    assert verdict == {"HC1": "reproduced", "CMA": "not reproduced", "GP": "not reproduced"}  # margin: 10 mm/s
    assert decided.loc[claim.format("TPE"), "verdict"] == "not measured"
    table = robot_budget.budget_table(data).set_index("learner")
    assert math.isclose(table.loc["HC1", f"minus the {REFERENCE} [mm/s]"], 40.0, abs_tol=1.5)
    assert table.loc["HC1", "difference, low"] > 30 and table.loc["HC1", "falls while learning, mean"] == 1
    best = robot_budget.recommendations(data).iloc[0]
    assert (best["use"], best["budget [trials]"], best["verdict against the simulation's optimum"]) == (
        "HC1", 100, "reproduced")
    assert best["as good (paired)"] == "none"  # CMA and GP lie 36 and 70 mm/s below, on the same trials
    close = robot_budget.recommendations(synthetic({"HC1": 40.0, "CMA": 39.5})).iloc[0]
    assert close["as good (paired)"] == ("CMA from the simulation" if close["use"] == "HC1" else "HC1 from the simulation")
    assert robot_budget.reference_table(data).iloc[1]["on the proxy [mm/s]"] < 210
    quick = synthetic({"HC1": 40.0})
    quick.picks["simulation"] = {key.replace("/100", "/20"): pick for key, pick in quick.picks["simulation"].items()}
    assert robot_budget.recommendations(quick).iloc[0]["verdict against the simulation's optimum"] == (
        "no rule at this budget")  # the quick profile's budgets have no rules


def test_a_group_outside_the_study_is_refused_by_name():
    with pytest.raises(ValueError, match="'SGD'"):
        robot_budget.group("SGD", "start", 100)
    with pytest.raises(ValueError, match="positive budget"):
        robot_budget.group("HC1", "simulation", 0)


def test_the_budget_figure_draws_every_learner_and_the_reference():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadlearn.reporting.plots import budget_scores

    data = synthetic({"HC1": 40.0, "CMA": 4.0})
    fig, ax = plt.subplots()
    budget_scores(ax, robot_budget.budget_table(data), "simulation", 500.0, {"HC1": "tab:blue"})
    labels = ax.get_legend_handles_labels()[1]
    assert sorted(labels) == sorted(["simulation's optimum, no learning", "HC1", "CMA"])
    assert ax.get_lines()[-1].get_ydata()[0] == 500.0
    plt.close(fig)


@pytest.mark.slow
def test_the_study_fine_tunes_from_chapter_5s_optimum_once_chapter_5_is_measured(tmp_path):
    from quadlearn.studies import STUDIES, Unfinished

    small = {"grid.learners": ["HC1"], "simulator.duration": 0.5, "simulator.control_limit": None}
    study = STUDIES["robot_budget"]
    study.bind(tmp_path, "quick", small).run(progress=False, measure=False)
    with pytest.raises(Unfinished, match="chapter5"):
        study.bind(tmp_path, "quick", small).measure(progress=False)
    STUDIES["chapter5"].bind(tmp_path, "quick", small).run(progress=False, measure=False)
    STUDIES["chapter5"].bind(tmp_path, "quick", small).measure(names=["trials"], progress=False)
    assert study.bind(tmp_path, "quick", small).measure(progress=False) == ["fine_tuning", "budgets"]
    tuned = study.bind(tmp_path, "quick", small).load("fine_tuning")
    optimum = STUDIES["chapter5"].bind(tmp_path, "quick", small).load("trials").optimum
    start = default_config().search.start
    assert tuned.start[1] == pytest.approx(start[1] + proxy.SPEED_KEPT * (optimum[1] - start[1]))  # rate cut
    assert tuned.start[0] == optimum[0] and tuned.start[2:] == optimum[2:]  # the rest kept
    data = study.bind(tmp_path, "quick", small).load("budgets")
    assert set(data.picks["simulation"]) == {"HC1/0/10", "HC1/0/20"}
    ten, twenty = data.picks["simulation"]["HC1/0/10"], data.picks["simulation"]["HC1/0/20"]
    assert (ten.trials, twenty.trials) == (10, 20) and twenty.held >= ten.held  # the best held so far
    assert study.bind(tmp_path, "quick", small).status()["measurements"] == {"fine_tuning": "up to date",
                                                                      "budgets": "up to date"}
    assert study.bind(tmp_path, "quick", small).rules_state() == {"from_start": "fixed before its runs",
                                                                  "from_simulation": "fixed before its runs"}
