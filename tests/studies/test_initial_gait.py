"""The start's trials (notebook 04's initial gait): beside the crawl rule's scores, the same trials run whole."""

import dataclasses

import numpy as np

import quadlearn as ql
from quadlearn.analysis.controller import initial_gait_trials
from quadlearn.reporting.tables import initial_gait_score


def test_the_start_is_scored_under_the_crawl_rule_and_beside_it_on_the_same_trials_run_whole(short_sim):
    start = ql.GaitParams.initial()
    alone = initial_gait_trials(short_sim, start, 3)
    assert alone.crawled is None and alone.whole_speed_mm_s is None
    assert initial_gait_score(alone).quantity.tolist() == ["speed [mm/s]", "speed [leg lengths/s]",
                                                           "heading drift [deg]", "falls"]
    with ql.Simulator(dataclasses.replace(short_sim.config, crawl_limit=None)) as whole:
        both = initial_gait_trials(short_sim, start, 3, whole)
        run_whole = whole.run([start] * 3, seeds=[0, 1, 2])
    assert both.speed_mm_s == alone.speed_mm_s and both.whole_speed_mm_s == run_whole.speed_mm_s.tolist()
    kept = short_sim.run([start] * 3, seeds=[0, 1, 2]).crawled
    assert both.crawled == kept.tolist()
    # a trial that kept the crawl scores what it scores run whole
    assert np.allclose(np.array(both.speed_mm_s)[kept], run_whole.speed_mm_s[kept])
    table = initial_gait_score(both).set_index("quantity")
    assert table.loc["kept the crawl (to its end or its fall)", "mean"] == kept.sum()
    assert table.loc["speed, the trials run whole [mm/s]", "mean"] == np.mean(both.whole_speed_mm_s)
