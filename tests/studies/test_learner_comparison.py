"""The learner comparison of notebook 07 on synthetic records with known answers."""

import numpy as np

from quadlearn.analysis import learner_comparison
from quadlearn.analysis.learner_comparison import (
    Comparison,
    LearnerCost,
    ProposalCost,
    RateRun,
    Rates,
    learner_rates_table,
    proposal_cost_table,
)
from quadlearn.experiments.store import record_from
from quadlearn.simulation.gait import FIELDS, GaitParams

EPS = GaitParams.EPSILON.to_array()
START = GaitParams.initial().to_array()


def record(reach_at: dict[str, float | None], final: dict[str, float], seeds: int = 10) -> Comparison:
    """Return a comparison record: each learner's runs hold the start until `reach_at` trials, then a policy
    scoring its `final`; HC1 ends at 500 mm/s after 2000 trials (None: a learner never improves)."""
    optima = {name: {} for name in ("optimum_iteration", "reevaluated", "two_feet_up", "fell", "saturated",
                                    "tracking_rms_mm", "tracking_max_mm", "least_foot_rise", "trial_seeds",
                                    "not_a_crawl")}
    record = {"optima": optima, "policies": {}, "trials_simulated": {},
              "curves": {"curves": {}, "trials": 1, "every": 20, "seed": 0}, "epsilon": EPS.tolist(),
              "fresh_trials": 1, "seed": 0}
    for learner, score in final.items():
        for seed in range(seeds):
            key = f"{learner}/nondeterministic/{seed}"
            for name, value in (("optimum_iteration", 20), ("reevaluated", [score + seed - seeds / 2]),
                                ("two_feet_up", [0.0]), ("fell", [False]), ("saturated", [0.0]),
                                ("tracking_rms_mm", [0.0]), ("tracking_max_mm", [0.0]), ("least_foot_rise", [0.1]),
                                ("trial_seeds", [seed])):
                optima[name][key] = value
            offset = {"HC1": 0, "CMA": 6}.get(learner, 12) * (1 if seed % 2 else -1)
            record["policies"][key] = (START + EPS * np.array([offset, 0, 0, 0, 0, 0])).tolist()
            record["trials_simulated"][key] = 2000
            at = reach_at[learner]
            scores = [[200.0], [200.0 if at is None else score + 10]]
            record["curves"]["curves"][key] = {"iterations": [0, 20], "trials_simulated": [0, at or 2000],
                                               "scores": scores}
    return record_from(Comparison, record)


def test_trials_to_reach_counts_runs_that_never_get_there_and_judges_the_budget():
    data = record({"HC1": 1500, "CMA": 100, "TPE": None}, {"HC1": 500, "CMA": 520, "TPE": 300})
    table = learner_comparison.trials_to_reach(data).set_index(["learner", "share of HC1's score"])
    assert table.loc[("CMA", 1.0), "trials to reach, median"] == 100
    assert table.loc[("CMA", 1.0), "verdict"] == "reproduced"  # 100 <= 10% of 2000
    assert table.loc[("TPE", 0.95), "runs not reaching it"] == 10
    assert table.loc[("TPE", 0.95), "verdict"] == "not reproduced"
    assert table.loc[("HC1", 1.0), "10% of HC1's trials"] == 200


def test_optimum_regions_measure_the_distance_to_hill_climbing_1s_optima_in_epsilons():
    data = record({"HC1": 1500, "CMA": 100, "TPE": None}, {"HC1": 500, "CMA": 520, "TPE": 300})
    regions = learner_comparison.optimum_regions(data).set_index("learner")
    assert np.isclose(regions.loc["CMA", "distance to HC1's optima [eps], mean"], 6, atol=1e-9)
    assert np.isclose(regions.loc["TPE", "distance to HC1's optima [eps], mean"], 12, atol=1e-9)
    assert regions.loc["HC1", "distance to HC1's optima [eps], mean"] < 1  # +-0 around its own mean, leave-one-out
    assert set(FIELDS) <= set(regions.columns)


def test_recommendations_name_the_fastest_and_the_highest_learner():
    data = record({"HC1": 1500, "CMA": 100, "TPE": 900}, {"HC1": 500, "CMA": 480, "TPE": 540})
    row = learner_comparison.recommendations(data).iloc[0]
    # CMA gets to 95% of HC1's score in 100 trials but never to 100%; TPE gets to 100% in 900
    assert row["fewest trials to HC1's score"] == "TPE" and row["share reached"] == 1.0 and row["median trials"] == 900
    assert row["highest final score"] == "TPE"
    claims = learner_comparison.modern_claims(data).set_index("claim").verdict
    assert claims["TPE beats Hill Climbing 1 at its trial budget (nondeterministic)"] == "reproduced"
    assert claims["CMA beats Hill Climbing 1 at its trial budget (nondeterministic)"] == "not reproduced"


def test_trials_per_second_are_totals_over_seconds_and_compare_to_hill_climbing_1():
    data = Rates(10, 1, [RateRun("HC1", s, 2.0, 100) for s in range(2)] + [RateRun("TPE", s, 4.0, 100) for s in range(2)])
    table = learner_rates_table(data).set_index("learner")
    assert table.loc["HC1", "trials/s"] == 50 and table.loc["TPE", "of HC1's trials/s"] == 0.5
    cost = proposal_cost_table(ProposalCost(20, {"TPE": LearnerCost([10.0] * 10 + [50.0] * 10, [10] * 20)})).iloc[0]
    assert cost["ms per proposal, first tenth"] == 1.0 and cost["ms per proposal, last tenth"] == 5.0
    assert cost["ms per proposal at 50 trials"] == 1.0  # proposals 41-50: the fifth iteration
    assert cost["ms per proposal at 200 trials"] == 5.0 and np.isnan(cost["ms per proposal at 2000 trials"])
