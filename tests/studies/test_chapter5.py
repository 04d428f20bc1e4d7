"""Chapter 5's memo-table timing on a tiny config: every learner on both models, the table per learner."""

from quadlearn.analysis import chapter5
from quadlearn.experiments.config import default_config, override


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
