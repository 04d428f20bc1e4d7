"""Chapter 5's memo-table timing on a tiny config (every learner on both models, the table per learner) and the
choice of chapter 5's optimum."""

from types import SimpleNamespace

import numpy as np
import pandas as pd

from quadlearn.analysis import chapter5, definitions
from quadlearn.experiments.config import default_config, override
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.studies import STUDIES


def test_the_memo_timing_runs_each_learner_on_both_models_and_the_table_answers_policy_gradients_repeats():
    config = override(default_config(), {"simulator.duration": 0.5})
    data = chapter5.memo_wall_time(config, [0], iterations=1, learners=("HC1", "PG1"))
    assert [(row.learner, row.model) for row in data.rows] == [
        ("HC1", "deterministic"), ("HC1", "nondeterministic"), ("PG1", "deterministic"), ("PG1", "nondeterministic")]
    hits = {(row.learner, row.model): row.memo_hits for row in data.rows}
    assert hits["PG1", "deterministic"] > 0 and hits["PG1", "nondeterministic"] == hits["HC1", "nondeterministic"] == 0
    table = chapter5.memo_wall_time_table(data).set_index(["learner", "model"])
    assert table.loc[("PG1", "deterministic"), "memo hits, mean"] == hits["PG1", "deterministic"]
    assert (table["runs"] == 1).all() and (table["iterations"] == 1).all()


def test_chapter5s_optimum_is_the_highest_held_score_or_under_the_margins_definition_the_highest_rescored_mean():
    hc1 = pd.DataFrame({"algorithm": "HC1", "model": ["deterministic", "nondeterministic"], "seed": [0, 1],
                        "iteration": [40, 90], "score": [900.0, 880.0],
                        **dict(zip(FIELDS, np.array([[0.64, 1.5, 0.1, 0.1, 0.08, 0.3],
                                                     [0.62, 1.6, 0.12, 0.12, 0.09, 0.28]]).T))})
    reevaluated = {"HC1/deterministic/0": [700.0, 720.0], "HC1/nondeterministic/1": [860.0, 850.0]}
    held, held_row = chapter5.chapter5_optimum(hc1)
    assert held_row.seed == 0 and held == GaitParams(*hc1.loc[0, list(FIELDS)])
    fresh, fresh_row = chapter5.chapter5_optimum(hc1, reevaluated)
    assert fresh_row.seed == 1 and fresh_row.score == 880.0 and fresh == GaitParams(*hc1.loc[1, list(FIELDS)])


def test_a_bound_study_follows_the_definitions_of_its_profile():
    bound, margin = STUDIES["chapter5"].bind(), STUDIES["chapter5"].bind(profile="margin")
    assert margin.defines(definitions.CHAPTER5_OPTIMUM) and not bound.defines(definitions.CHAPTER5_OPTIMUM)


def test_table_5_1_shows_the_share_of_trials_kept_as_crawls_where_the_record_has_it():
    kept = SimpleNamespace(crawled={"HC1/deterministic/0": [True, True, False, True], "HC1/deterministic/1": [True] * 4})
    assert chapter5._kept(kept, ["HC1/deterministic/0", "HC1/deterministic/1"]) == {
        "trials kept as crawls, mean share": 0.875, "trials kept as crawls, lowest run": 0.75}
    assert chapter5._kept(SimpleNamespace(crawled=None), ["HC1/deterministic/0"]) == {}  # a record made before it
