import numpy as np
import pandas as pd

from quadlearn.analysis.search_analysis import (
    falls_during_search,
    gradient_tilt,
    hill_climbing_versions,
    perturbation_stops,
)
from quadlearn.learning.search import SearchTrace
from quadlearn.simulation.gait import FIELDS


def _run(algorithm: str, seed: int, scores: list[float]) -> pd.DataFrame:
    frame = pd.DataFrame({"algorithm": algorithm, "model": "deterministic", "seed": seed,
                          "iteration": np.arange(len(scores)), "score": scores})
    for k, field in enumerate(FIELDS):
        frame[field] = 0.1 * k + np.array(scores) / 1000
    return frame


def test_hill_climbing_versions_counts_identical_seeds_where_they_part_and_hc1s_falls():
    grid = pd.concat([_run("HC1", 0, [1, 2, 3, 4]), _run("HC2", 0, [1, 2, 3, 4]),  # identical
                      _run("HC1", 1, [1, 2, 1.5, 3]), _run("HC2", 1, [1, 2, 2, 2.5]),  # part at 2, HC1 falls once
                      _run("HC1", 2, [1, 0.5, 0.2, 1]), _run("HC2", 2, [1, 1, 1, 1])])  # part at 1, falls twice
    row = hill_climbing_versions(grid).iloc[0]
    assert row["identical traces"] == 1 and row.seeds == 3
    assert row["same best held policy (seeds)"] == 2  # seed 2 parts after holding its best, the start
    assert row["first differ, median iteration"] == 1.5
    assert row["HC1's held score fell (iterations)"] == 3 and row["HC1 iterations"] == 9


def _trace(falls: list, cut_short: list) -> SearchTrace:
    """A policy-gradient trace of two iterations of four perturbations along the first two fields."""
    signs = [[1, 0, 0, 0, 0, 0], [-1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, -1, 0, 0, 0, 0]]
    return SearchTrace("PG1", {}, scores=[0.0, 1.0, 2.0], perturbation_signs=[[], signs, signs],
                       perturbation_scores=[[], [4.0, 1.0, 3.0, 0.0], [4.0, 1.0, 3.0, 0.0]],
                       perturbation_falls=[[], *falls], perturbation_cut_short=[[], *cut_short])


def test_a_perturbation_the_crawl_limit_cut_short_counts_as_a_fall_and_an_unrecorded_one_is_unknown():
    trace = _trace([[0.0] * 4, [0.5, 0, 0, 0]], [[0, 0, 0, 1.0], [0.5, 0, 0, 0]])
    stops = perturbation_stops(trace)
    assert [s.tolist() for s in stops] == [[0, 0, 0, 1.0], [1.0, 0, 0, 0]]
    epsilon = np.ones(6)
    tilt, _, iterations = gradient_tilt(trace, epsilon)
    assert iterations == 2 and tilt > 0  # leaving out the stopped one turns the step
    falls_only = gradient_tilt(_trace([[0.0] * 4, [0.5, 0, 0, 0]], [[0.0] * 4, [0.0] * 4]), epsilon)
    assert falls_only[2] == 1
    # definitions.FALL: where the trials show later falls, a perturbation cut short is no fall
    assert gradient_tilt(trace, epsilon, falls_only=True)[2] == 1
    assert gradient_tilt(trace, epsilon, falls_only=True)[0] == falls_only[0]
    table = falls_during_search({("PG1", "deterministic", 0): trace}).iloc[0]
    assert table["fell (share)"] == 0.5 / 8 and table["cut short (share)"] == 1.5 / 8
    assert table["runs recording cuts"] == 1
    unrecorded = _trace([[0.0] * 4, [0.5, 0, 0, 0]], [None, None])
    assert np.isnan(np.concatenate(perturbation_stops(unrecorded))).all()
    assert np.isnan(gradient_tilt(unrecorded, epsilon)[0]) and gradient_tilt(unrecorded, epsilon)[2] == 0
    both = falls_during_search({("PG1", "deterministic", 0): unrecorded, ("PG1", "deterministic", 1): trace}).iloc[0]
    assert both["cut short (share)"] == 1.5 / 8 and both["runs recording cuts"] == 1 and both.perturbations == 16


def test_the_fall_probe_calls_a_condition_a_fall_regime_by_the_perturbations_that_stopped():
    from quadlearn.analysis.fall_regime import FallProbe, ProbeRow, fall_probe_table

    rows = [ProbeRow("flat", "start", 40, 0, 300.0), ProbeRow("flat, crawl limit", "start", 40, 0, 200.0, 2),
            ProbeRow("bumps", "start", 40, 1, 100.0, 1)]
    table = fall_probe_table(FallProbe(rows, 0.05)).set_index("condition")
    assert table["a fall regime"].tolist() == [False, True, True]
    assert table.loc["flat, crawl limit", "fell (share)"] == 0 and table.loc["bumps", "stopped (share)"] == 0.05
    # where the trials show later falls (a windowed crawl rule), a fall regime is one whose perturbations fell
    falls_only = fall_probe_table(FallProbe(rows, 0.05, falls_only=True)).set_index("condition")
    assert falls_only["a fall regime"].tolist() == [False, False, False] and "stopped (share)" not in falls_only


def test_the_fall_probe_draws_each_conditions_perturbations_in_that_conditions_box(monkeypatch):
    from quadlearn.analysis.fall_regime import NARROW_WIDTH, fall_probe
    from quadlearn.experiments.config import MARGIN, default_config, override
    from quadlearn.simulation.trial import Simulator

    walked, run = [], Simulator.run
    monkeypatch.setattr(Simulator, "run", lambda self, params, *a, **k: walked.append(np.array(params)) or run(
        self, params, *a, **k))
    config = override(default_config(), {"simulator.duration": 0.3})
    start = np.array([*config.search.start[:-1], NARROW_WIDTH])  # on the narrow box's edge
    narrow = {"search.upper": [*config.search.upper[:-1], NARROW_WIDTH], "search.start": start.tolist()}
    probe = fall_probe(config, {"start": start}, perturbations=8, conditions={"wide": {}, "narrow": narrow})
    assert [row.perturbations for row in probe.rows] == [8, 8] and not probe.falls_only
    width = FIELDS.index("leg_width")
    assert walked[0][:, width].max() > NARROW_WIDTH and walked[1][:, width].max() <= NARROW_WIDTH
    assert fall_probe(override(config, MARGIN), {"start": start}, 2, conditions={"flat": {}}).falls_only


def test_the_fall_regimes_fall_counts_are_its_searches_fallen_perturbations_per_learner():
    """definitions.FALL_CLAIMS reads, for each fall-regime group, the perturbations its runs' searches scored that
    fell (falls alone where the trials show later falls, else every stop)."""
    from quadlearn.analysis import fall_regime

    pg = _trace([[0.0] * 4, [1.0, 0, 0, 0]], [[0, 0, 0, 1.0], [0.0] * 4])
    hc = _trace([[0.0] * 4, [0.0] * 4], [[0.0] * 4, [0.0] * 4])
    traces = {("PG1", "deterministic", 0): pg, ("PG1", "deterministic", 1): pg, ("HC1", "deterministic", 0): hc}
    falls = fall_regime.fall_counts(traces, falls_only=True)
    assert falls[fall_regime.group("PG1")] == falls[fall_regime.group("PG1", "tilt")] == (2, 16)
    assert falls[fall_regime.group("HC1")] == (0, 8) and fall_regime.group("HC1", "tilt") not in falls
    assert fall_regime.fall_counts(traces, falls_only=False)[fall_regime.group("PG1", "tilt by chance")] == (4, 16)
