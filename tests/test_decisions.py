"""The decision rules give the right verdict on synthetic seeds with a known effect."""

import numpy as np
import pytest

from quadlearn.analysis import chapter5, fall_regime, learner_comparison, rough_ground, sweeps
from quadlearn.analysis.chapter5 import CHAPTER5_RULES
from quadlearn.analysis.learner_comparison import MODERN_RULES
from quadlearn.analysis.rough_ground import TERRAIN_RULES
from quadlearn.reporting import decisions
from quadlearn.reporting.decisions import (
    KINDS,
    Group,
    Rule,
    bootstrap_interval,
    claims,
    compare,
    hedges_g,
    median_within,
    verdict,
)

RNG = np.random.default_rng(12)


def groups(effect, sd=5.0, n=10, seed=0):
    rng = np.random.default_rng(seed)
    return 700 + effect + sd * rng.standard_normal(n), 700 + sd * rng.standard_normal(n)


def test_a_clear_effect_is_reproduced_and_its_opposite_is_not():
    a, b = groups(effect=30.0)
    assert compare(a, b, "greater").verdict == "reproduced"
    assert compare(b, a, "greater").verdict == "not reproduced"
    result = compare(a, b, "greater")
    assert result.low < 30 < result.high and result.low > 0 and result.hedges_g > 3


def test_an_interval_that_covers_zero_and_reaches_past_the_margin_is_inconclusive():
    a, b = groups(effect=5.0, sd=40.0)
    result = compare(a, b, "greater", margin=10.0)
    assert result.low < 0 and result.high > 10.0
    assert result.verdict == "inconclusive"
    assert compare(a, b, "equivalent", margin=10.0).verdict == "inconclusive"


def test_no_effect_measured_tightly_is_equivalence_and_not_a_win():
    a, b = groups(effect=0.0, sd=1.0)
    assert compare(a, b, "equivalent", margin=5.0).verdict == "reproduced"
    assert compare(a, b, "greater", margin=5.0).verdict == "not reproduced"
    assert compare(a, b, "not greater", margin=5.0).verdict == "reproduced"


def test_a_large_difference_is_not_equivalence_and_a_real_gain_is_not_no_help():
    a, b = groups(effect=50.0, sd=2.0)
    assert compare(a, b, "equivalent", margin=5.0).verdict == "not reproduced"
    assert compare(a, b, "not greater", margin=5.0).verdict == "not reproduced"


def test_the_verdict_table_at_its_boundaries():
    assert verdict("greater", 1.1, 9.0, 1.0) == "reproduced"
    assert verdict("greater", 0.1, 9.0, 1.0) == "inconclusive"  # above 0, not above the margin
    assert verdict("greater", 0.1, 0.9, 1.0) == "not reproduced"  # better, by less than matters
    assert verdict("greater", -0.1, 1.0, 1.0) == "inconclusive"
    assert verdict("equivalent", -0.9, 0.9, 1.0) == "reproduced"
    assert verdict("equivalent", 1.0, 3.0, 1.0) == "not reproduced"
    assert verdict("not greater", 0.5, 0.9, 1.0) == "reproduced"
    assert verdict("not greater", 1.5, 2.5, 1.0) == "not reproduced"
    assert verdict("not greater", 0.5, 1.5, 1.0) == "inconclusive"


def test_the_bootstrap_interval_covers_the_true_difference_about_95_percent_of_the_time():
    covered = 0
    for k in range(200):
        a, b = groups(effect=10.0, sd=5.0, n=12, seed=100 + k)
        low, high = bootstrap_interval(a, b, seed=k, resamples=2000)
        covered += low <= 10.0 <= high
    assert 0.85 <= covered / 200 <= 0.99  # the percentile bootstrap runs a little narrow with 12 seeds


def test_pairing_removes_noise_the_two_groups_share():
    shared = 100 * RNG.standard_normal(10)
    a, b = 700 + shared + 3 + RNG.standard_normal(10), 700 + shared + RNG.standard_normal(10)
    unpaired, paired = compare(a, b, "greater"), compare(a, b, "greater", paired=True)
    assert paired.high - paired.low < 0.1 * (unpaired.high - unpaired.low)
    assert paired.verdict == "reproduced" and unpaired.verdict == "inconclusive"


def test_hedges_g_of_a_one_sd_shift_is_about_one():
    a, b = 1.0 + RNG.standard_normal(4000), RNG.standard_normal(4000)
    assert hedges_g(a, b) == pytest.approx(1.0, abs=0.06)


@pytest.mark.parametrize("arguments, message", [
    ((np.ones(9), np.ones(10), "greater"), "at least 10 seeds per group, got 9 and 10"),
    ((np.ones(10), np.ones(10), "bigger"), "unknown kind of claim 'bigger'"),
    ((np.ones(10), np.ones(12), "greater", 0.0, True), "paired groups must have one value per seed each"),
    ((np.ones(10), np.ones(10), "greater", -1.0), "margin must be a non-negative number, got -1.0"),
])
def test_bad_comparisons_are_refused(arguments, message):
    with pytest.raises(ValueError, match=message):
        compare(*arguments)


@pytest.mark.parametrize("rules", [CHAPTER5_RULES, MODERN_RULES, TERRAIN_RULES])
def test_the_rules_are_well_formed_and_each_claim_is_decided_once(rules):
    assert len({rule.claim for rule in rules}) == len(rules) >= 4
    for rule in rules:
        assert rule.kind in KINDS and rule.margin_share > 0 and rule.a != rule.b


def test_the_chapter_5_claims_on_synthetic_groups_with_known_effects():
    rng = np.random.default_rng(5)
    groups = {chapter5.group("HC1", "deterministic"): 500 + rng.normal(0, 5, 10),
              chapter5.group("PG1", "deterministic"): 450 + rng.normal(0, 5, 10),
              chapter5.group("HC1", "nondeterministic"): 500 + rng.normal(0, 5, 10),
              chapter5.group("PG1", "nondeterministic"): 500 + rng.normal(0, 5, 10),
              sweeps.group("eta=4"): 450 + rng.normal(0, 5, 5), sweeps.group("eta=2"): 450 + rng.normal(0, 5, 5)}
    table = claims(groups, CHAPTER5_RULES).set_index("claim")
    verdicts = table.verdict
    assert verdicts["Hill Climbing 1 beats Policy Gradient 1 (deterministic)"] == "reproduced"
    # the same distribution on both sides: the interval lies below the 2% margin (10 mm/s) of B
    assert verdicts["Hill Climbing 1 beats Policy Gradient 1 (nondeterministic)"] == "not reproduced"
    assert verdicts["A higher learning rate does not help policy gradient (eta 4 against 2)"] == "reproduced"
    row = table.loc["Hill Climbing 1 beats Policy Gradient 1 (deterministic)"]
    assert row["95% interval, low"] > 40 and row["95% interval, high"] < 60 and row["Hedges g"] > 5
    missing = table.loc["The memo table saves wall time (nondeterministic minus deterministic seconds, Hill Climbing 1)"]
    assert missing.verdict == "not measured" and "HC1/nondeterministic seconds" in missing.why
    few = claims(groups | {sweeps.group("eta=8"): groups[sweeps.group("eta=4")][:3]}, CHAPTER5_RULES).set_index(
        "claim").loc[
        "A higher learning rate does not help policy gradient (eta 8 against 2)"]
    assert few.verdict == "not measured" and "needs 5" in few.why
    tilts = {fall_regime.group("PG1", "tilt"): np.r_[np.full(9, np.nan), 3.0],
             fall_regime.group("PG1", "tilt by chance"): np.full(10, 2.0)}
    tilt = claims(groups | tilts, CHAPTER5_RULES).set_index("claim").loc[
        "Fallen perturbations tilt policy gradient's estimate more than as many others left out"]
    assert tilt.verdict == "not measured" and "9 of 10" in tilt.why and "by chance" not in tilt.why


def test_the_modern_learners_claims_on_synthetic_groups_with_known_effects():
    rng = np.random.default_rng(2)
    groups = {learner_comparison.group(name, m): mean + rng.normal(0, 5, 10) for m in ("deterministic", "nondeterministic")
              for name, mean in (("HC1", 500), ("CMA", 540), ("TPE", 500), ("CMA-NH", 540))
              if m == "nondeterministic" or name != "CMA-NH"}
    verdicts = claims(groups, MODERN_RULES).set_index("claim").verdict
    assert verdicts["CMA beats Hill Climbing 1 at its trial budget (deterministic)"] == "reproduced"
    # equal means, sd 5: the interval lies below the 2% margin (10 mm/s)
    assert verdicts["TPE beats Hill Climbing 1 at its trial budget (nondeterministic)"] == "not reproduced"
    assert verdicts["Noise handling helps CMA-ES (nondeterministic)"] == "not reproduced"
    assert "CMA-NH beats Hill Climbing 1 at its trial budget (deterministic)" not in verdicts


@pytest.mark.parametrize("values, expected", [
    ([100, 120, 90, 150, 110, 130, 100, 95, 105, 140], "reproduced"),  # every run well within 200 trials
    ([300, 320, 290, 350, 310, 330, 300, 295, 305, 340], "not reproduced"),
    ([100] * 5 + [np.inf] * 5, "inconclusive"),  # half the runs never reach it
    ([np.inf] * 10, "not reproduced")])
def test_the_median_trials_to_a_score_is_decided_by_its_interval(values, expected):
    median, low, high, verdict_ = median_within(values, 200)
    assert verdict_ == expected and low <= median <= high


@pytest.mark.parametrize("make, message", [
    (lambda: chapter5.group("HC3", "deterministic"), "chapter 5 has no group 'HC3'"),
    (lambda: chapter5.group("HC1", "determinstic"), "chapter 5 has no group 'HC1', 'determinstic'"),
    (lambda: sweeps.group("eta=3"), "unknown sweep setting 'eta=3'"),
    (lambda: learner_comparison.group("CMA-NH", "deterministic"), "no runs of 'CMA-NH' on 'deterministic'"),
    (lambda: rough_ground.group("crawl on ice", "HC1", "flat"), "no learned group 'crawl on ice'")])
def test_a_claim_group_that_no_study_measures_raises_where_it_is_named(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_a_rule_refuses_a_group_named_by_a_string():
    with pytest.raises(TypeError, match="name a group by its study's group"):
        Rule("HC1 beats PG1", "greater", "HC1/deterministic", chapter5.group("PG1", "deterministic"), "best")
    assert isinstance(CHAPTER5_RULES[0].a, Group) and CHAPTER5_RULES[0].a.label == "HC1/deterministic"


def test_a_paired_rule_with_a_known_effect_below_the_margin_is_not_reproduced_and_above_it_is():
    shared = 50 * RNG.standard_normal(10)  # the seeds' common part: runs that share a seed share it
    b = 500 + shared + RNG.standard_normal(10)
    below, above = b + 5 + RNG.standard_normal(10), b + 20 + RNG.standard_normal(10)  # margin: 2% of 500 = 10
    rule = Rule("A beats B", "greater", chapter5.group("HC1", "deterministic"), chapter5.group("PG1", "deterministic"),
                "best", paired=True, thesis_a=266, thesis_b=236)
    for a, expected in ((below, "not reproduced"), (above, "reproduced")):
        row = claims({rule.a: a, rule.b: b}, [rule]).iloc[0]
        assert row.verdict == expected and row.paired
        assert row["thesis relative to B"] == pytest.approx(30 / 236)
    assert claims({rule.a: above, rule.b: b}, [rule]).iloc[0]["agrees within x2"] == bool(
        0.5 <= (above.mean() / b.mean() - 1) / (30 / 236) <= 2)


def test_a_rule_needs_a_positive_margin_and_both_thesis_values_or_neither():
    a, b = chapter5.group("HC1", "deterministic"), chapter5.group("PG1", "deterministic")
    with pytest.raises(ValueError, match="margin_share must be a positive share of B, got 0"):
        Rule("x", "greater", a, b, "best", margin_share=0)
    with pytest.raises(ValueError, match="give both thesis_a and thesis_b"):
        Rule("x", "greater", a, b, "best", thesis_a=3.0)


def test_an_effect_the_design_can_detect_beyond_the_margin_is_decided_about_80_percent_of_the_time():
    rng = np.random.default_rng(3)
    n, sd, margin = 10, 20.0, 5.0
    a, b = rng.normal(0, sd, n), rng.normal(0, sd, n)
    noise_only = decisions.detectable(a, b, paired=True)
    assert noise_only == pytest.approx((1.959964 + 0.841621) * np.std(a - b, ddof=1) / np.sqrt(n), rel=1e-5)
    expected = (1.959964 + 0.841621) * sd * np.sqrt(2 / n)  # the design's, from the true spread of a pair
    decided = []
    for k in range(200):
        pairs = rng.normal(margin + expected, sd * np.sqrt(2), n)
        low, high = decisions.bootstrap_interval(pairs, np.zeros(n), paired=True, seed=k, resamples=2000)
        decided.append(decisions.verdict("greater", low, high, margin) == "reproduced")
    assert 0.65 < np.mean(decided) < 0.92  # about 80%: the bootstrap's interval is a little narrower than t's


def test_the_design_says_whether_an_effect_of_the_thesiss_size_was_in_reach():
    def result(verdict, low, high):
        return decisions.Comparison("greater", (low + high) / 2, low, high, 0.0, 1.0, 10, 10, verdict, 1.0)

    assert decisions.design_for_the_thesis(result("reproduced", 3.0, 9.0), 5.0) == "decided"
    assert decisions.design_for_the_thesis(result("inconclusive", -2.0, 4.0), 5.0) == "within reach: ours is smaller"
    assert decisions.design_for_the_thesis(result("inconclusive", -2.0, 4.0), -2.0) == "needs more seeds"


def test_a_claim_that_reads_falls_is_decided_only_where_one_of_its_groups_fell_often_enough():
    """definitions.FALL_CLAIMS: below the share in every group it reads, a fall claim is not measurable here."""
    a, b = chapter5.group("HC1", "deterministic"), chapter5.group("PG1", "deterministic")
    rule = Rule("A falls more than B", "greater", a, b, "best", margin=0.01)
    groups = {a: 0.04 + 0.002 * RNG.standard_normal(10), b: 0.01 + 0.002 * RNG.standard_normal(10)}
    decided = claims(groups, [rule]).iloc[0]
    assert decided.verdict == "reproduced"
    rare = claims(groups, [rule], {a: (4, 100), b: (1, 100)}, fall_share=0.05).iloc[0]
    assert rare.verdict == "not measurable here" and "HC1/deterministic: 4 of 100" in rare.why and "5%" in rare.why
    enough = claims(groups, [rule], {a: (5, 100), b: (1, 100)}, fall_share=0.05).iloc[0]
    assert enough.verdict == decided.verdict and enough["difference (A - B)"] == decided["difference (A - B)"]
    assert claims(groups, [rule], {}, fall_share=0.05).iloc[0].verdict == "reproduced"  # no falls read: no gate
