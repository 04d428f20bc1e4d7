"""Decision rules for the thesis's claims, fixed before the runs they judge: effect sizes over seeds with 95%
bootstrap intervals, and one of three verdicts.

A comparison takes one number per seed for each of two groups (for example each run's re-scored final best
policy, HC1 against PG1) and estimates the difference of their means, A - B, with a percentile bootstrap
interval (seeds resampled with replacement, within each group, or as pairs when the runs share their seeds'
noise). Beside it stand Hedges' g (the difference in pooled standard deviations, small-sample corrected) and
the groups' sizes. `margin` is the smallest difference that matters (in the groups' unit), fixed with the claim.
The verdict follows from where the interval lies, by the claim's kind:

- "greater" (A beats B): reproduced if the whole interval is above 0; not reproduced if it reaches no higher
  than the margin (A is at best negligibly better) while it does reach 0; otherwise inconclusive.
- "equivalent" (A and B are the same within the margin): reproduced if the whole interval lies strictly inside
  (-margin, margin); not reproduced if it lies wholly outside that band; otherwise inconclusive.
- "not greater" (A does not beat B by the margin, e.g. "a higher learning rate does not help"): reproduced if
  the whole interval is below the margin; not reproduced if it is wholly above 0 and reaches past the margin;
  otherwise inconclusive.

An interval that covers zero and reaches past the margin is "inconclusive": a verdict, not a failure.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadlearn.experiments.modern_learners import MODERN_LEARNERS, NONDETERMINISTIC_ONLY
from quadlearn.experiments.sweeps import SWEEP_SEEDS

KINDS = ("greater", "equivalent", "not greater")
VERDICTS = ("reproduced", "not reproduced", "inconclusive")
LEVEL = 0.95  # two-sided interval
RESAMPLES = 10_000  # bootstrap resamples
MIN_SEEDS = 10  # a comparison between learners or models needs at least this many seeds per group


@dataclass(frozen=True)
class Comparison:
    """The difference of two groups' means with its 95% bootstrap interval, the effect size and the verdict."""

    kind: str
    difference: float  # mean(A) - mean(B), in the groups' unit
    low: float  # 95% bootstrap interval of the difference
    high: float
    hedges_g: float  # the difference in pooled standard deviations, small-sample corrected
    margin: float  # the smallest difference that matters, fixed with the claim
    n_a: int
    n_b: int
    verdict: str


def bootstrap_interval(a: np.ndarray, b: np.ndarray, paired: bool = False, seed: int = 0,
                       resamples: int = RESAMPLES, level: float = LEVEL) -> tuple[float, float]:
    """Return the percentile bootstrap interval of mean(a) - mean(b); pairs resampled together if `paired`."""
    rng = np.random.default_rng(seed)
    if paired:
        rows = rng.integers(0, len(a), size=(resamples, len(a)))
        differences = (a[rows] - b[rows]).mean(axis=1)
    else:
        differences = (a[rng.integers(0, len(a), size=(resamples, len(a)))].mean(axis=1)
                       - b[rng.integers(0, len(b), size=(resamples, len(b)))].mean(axis=1))
    tail = (1 - level) / 2
    low, high = np.quantile(differences, [tail, 1 - tail])
    return float(low), float(high)


def hedges_g(a: np.ndarray, b: np.ndarray) -> float:
    """Return Hedges' g: (mean(a) - mean(b)) over the pooled sd, times the small-sample correction."""
    n_a, n_b = len(a), len(b)
    pooled = np.sqrt(((n_a - 1) * a.var(ddof=1) + (n_b - 1) * b.var(ddof=1)) / (n_a + n_b - 2))
    correction = 1 - 3 / (4 * (n_a + n_b) - 9)
    difference = a.mean() - b.mean()
    if pooled == 0:
        return 0.0 if difference == 0 else float(np.sign(difference) * np.inf)
    return float(difference / pooled * correction)


def verdict(kind: str, low: float, high: float, margin: float) -> str:
    """Return the verdict of a claim of this kind on the interval [low, high] of A - B (see the module's rules)."""
    if kind == "greater":
        if low > 0:
            return "reproduced"
        return "not reproduced" if high < margin else "inconclusive"
    if kind == "equivalent":
        if -margin < low and high < margin:
            return "reproduced"
        return "not reproduced" if low >= margin or high <= -margin else "inconclusive"
    if kind == "not greater":
        if high < margin:
            return "reproduced"
        return "not reproduced" if low > 0 else "inconclusive"
    raise ValueError(f"unknown kind of claim {kind!r}; the kinds are {list(KINDS)}")


def compare(a, b, kind: str, margin: float = 0.0, paired: bool = False, seed: int = 0,
            min_seeds: int = MIN_SEEDS) -> Comparison:
    """Return the Comparison of groups `a` and `b` (one number per seed each) for a claim of `kind`."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if kind not in KINDS:
        raise ValueError(f"unknown kind of claim {kind!r}; the kinds are {list(KINDS)}")
    if min(len(a), len(b)) < min_seeds:
        raise ValueError(f"a comparison needs at least {min_seeds} seeds per group, got {len(a)} and {len(b)}")
    if paired and len(a) != len(b):
        raise ValueError(f"paired groups must have one value per seed each, got {len(a)} and {len(b)}")
    if not (np.isfinite(margin) and margin >= 0):
        raise ValueError(f"margin must be a non-negative number, got {margin!r}")
    low, high = bootstrap_interval(a, b, paired, seed)
    return Comparison(kind, float(a.mean() - b.mean()), low, high, hedges_g(a, b), float(margin), len(a), len(b),
                      verdict(kind, low, high, margin))


@dataclass(frozen=True)
class Rule:
    """A claim of the thesis and how it is decided: A against B, one number per seed each, and the margin."""

    claim: str
    kind: str
    a: str  # the group whose per-seed values are A (what `measure` names, e.g. "HC1/nondeterministic")
    b: str
    measure: str  # what each seed contributes
    margin_share: float = 0.0  # the margin as a share of B's mean (0: any difference counts)
    thesis: str = ""  # the thesis's own magnitude, to print beside ours
    seeds: int = MIN_SEEDS  # the fewest seeds per group the rule accepts (a sweep: 5 on one model)


# Chapter 5's rules, fixed here before the 10-seed rerun in the reachable gait space that they will judge.
#
# Measures. "best": each run's best held policy (Table 5.1's) re-scored on fresh trials outside the search
# budget, so the maximum of noisy scores does not bias it. "start": the initial gait re-scored the same way, one
# value per re-scoring seed. "on the proxy": the same policies re-scored on the hardware proxy (PROXY). "distance":
# the distance in epsilons (our Table 4.1) from a run's best policy to the mean of Hill Climbing 1's best policies
# on the same model (a Hill Climbing 1 run's own policy left out of that mean). "seconds": the wall time of
# Hill Climbing 1's first 50 iterations run alone (one search on the simulator, not batched with other cells).
# "tilt": per run, the mean angle [deg] between the gradient estimated from all perturbations and from those that
# did not fall, over the iterations where some fell; "tilt by chance": the same with as many perturbations left
# out at random from those that did not fall.
#
# Groups. "<learner>/<model>" are the chapter-5 grid's cells (10 seeds, 200 iterations). The sweeps run Policy
# Gradient 1 on 5 seeds: the learning rate on the deterministic model ("PG1/eta=k", beside the grid's eta 2),
# the evaluations per policy on the nondeterministic model at an equal trial budget (6000 search trials: repeats
# 1, 3, 5 for 600, 200, 120 iterations; "PG1/repeats=k"). "fall regime": HC1 and PG1 on the deterministic model
# in a documented condition where at least 5% of perturbation trials fall, 10 seeds.
#
# Margin. 2% of the reference is the smallest speed difference we call a difference: about twice the 95th
# percentile of the simulation's own error at the start (figures/eps_and_crn_quadruped.md: 6.9 mm/s of
# 205 mm/s, 3.4%, for one trial; re-scoring averages several).
SPEED_MARGIN = 0.02
CHAPTER5_RULES = tuple(
    [Rule(f"Hill Climbing 1 beats Policy Gradient 1 ({m})", "greater", f"HC1/{m}", f"PG1/{m}", "best",
          thesis="267 vs 236 mm/s (nondeterministic), 266 vs 236 (deterministic)") for m in ("deterministic",
                                                                                       "nondeterministic")]
    + [Rule(f"The greedy version gets stuck: {v}1 beats {v}2 ({m})", "greater", f"{v}1/{m}", f"{v}2/{m}", "best",
            thesis={"HC": "267 vs 126, 266 vs 200 mm/s", "PG": "236 vs 226, 236 vs 155 mm/s"}[v])
       for v in ("HC", "PG") for m in ("deterministic", "nondeterministic")]
    + [Rule(f"Policy gradient never finds the optimized region ({m})", "greater", f"PG1/{m} distance",
            f"HC1/{m} distance", "distance", thesis="stated from the optima's parameters (Table 5.2)")
       for m in ("deterministic", "nondeterministic")]
    + [Rule("Both models reach the same score (Hill Climbing 1)", "equivalent", "HC1/deterministic",
            "HC1/nondeterministic", "best", SPEED_MARGIN, thesis="266 vs 267 mm/s"),
       Rule("Hill Climbing 1 improves on the start in simulation (thesis: +297%)", "greater",
            "HC1/nondeterministic", "start", "best", thesis="+297% (67 -> 267 mm/s)"),
       Rule("Hill Climbing 1 improves on the start on the hardware (proxy; thesis: +155%)", "greater",
            "HC1/nondeterministic on the proxy", "start on the proxy", "best", thesis="+155% on the Aibo"),
       Rule("No real-world difference: both models' optima transfer equally to the proxy", "equivalent",
            "HC1/deterministic on the proxy", "HC1/nondeterministic on the proxy", "best", SPEED_MARGIN,
            thesis="Hill Climbing 1 found the same region with both")]
    + [Rule(f"A higher learning rate does not help policy gradient (eta {k} against 2)", "not greater",
            f"PG1/eta={k}", "PG1/eta=2", "best", SPEED_MARGIN, thesis="stated, not measured", seeds=SWEEP_SEEDS)
       for k in (4, 8)]
    + [Rule(f"{k} evaluation(s) per policy do no better than 3 (policy gradient, equal trials)", "not greater",
            f"PG1/repeats={k}", "PG1/repeats=3", "best", SPEED_MARGIN, thesis="3 used, after Kohl and Stone",
            seeds=SWEEP_SEEDS) for k in (1, 5)]
    + [Rule("The memo table saves wall time (nondeterministic minus deterministic seconds, Hill Climbing 1)",
            "greater", "HC1/nondeterministic seconds", "HC1/deterministic seconds", "seconds",
            thesis="stated in trials, not measured in time"),
       Rule("Where perturbations fall, Hill Climbing 1 beats Policy Gradient 1", "greater", "HC1/fall regime",
            "PG1/fall regime", "best", thesis="the thesis's explanation of policy gradient's lag"),
       Rule("Fallen perturbations tilt policy gradient's estimate more than as many others left out", "greater",
            "PG1/fall regime tilt", "PG1/fall regime tilt by chance", "tilt", thesis="argued, not measured")])


# Issue 11's rules, fixed here before the run of the learners past the thesis that they judge (the store
# figures/data/learners: CMA-ES and TPE on both models, CMA-ES with noise handling on the nondeterministic one,
# 10 seeds, hill climbing's budget of 200 x 10 trials; quadlearn.experiments.modern_learners). Beside them, the
# trials each learner needs to reach Hill Climbing 1's score (below).
#
# "best" as chapter 5's: each run's optimum (its best held crawl) re-scored on fresh trials. Groups
# "<learner>/<model>"; the thesis's four are the chapter-5 grid's runs.
MODERN_RULES = tuple(
    [Rule(f"{name} beats Hill Climbing 1 at its trial budget ({m})", "greater", f"{name}/{m}", f"HC1/{m}", "best",
          thesis="past the thesis") for name in MODERN_LEARNERS for m in ("deterministic", "nondeterministic")
     if m == "nondeterministic" or name not in NONDETERMINISTIC_ONLY]
    + [Rule("Noise handling helps CMA-ES (nondeterministic)", "greater", "CMA-NH/nondeterministic",
            "CMA/nondeterministic", "best", thesis="past the thesis")])
# Trials to a score: per run, the trials the search had simulated when the policy it held first re-scored at
# least SHARES of Hill Climbing 1's final re-scored score on the same model (the mean over its seeds of "best");
# a run that never did counts as not reached (infinitely many). The target (issue 11): the median over seeds
# within BUDGET_SHARE of Hill Climbing 1's trials. Decided by the 95% bootstrap interval of the median:
# "reproduced" if it lies wholly at or below the limit, "not reproduced" if wholly above, else inconclusive.
SHARES = (0.95, 1.0)
BUDGET_SHARE = 0.10


# Issue 12's rules, fixed here before the rough-ground grids they judge (quadlearn.experiments.rough_terrain:
# Hill Climbing 1 learning the crawl and the diagonal trot on flat ground and on 15 cm bumps, 10 seeds each of
# rough_terrain.ITERATIONS iterations (every group read to that budget), the
# nondeterministic model; the crawl on flat ground is the chapter-5 grid's). Measure "speed": each run's optimum
# walked on the named ground (flat, or held-out bump fields), the mean over its fresh trials; "falls": the share
# of those trials that fell. Groups "<gait> on <ground learned on>, <learner>/<ground walked>".
# The rules of Policy Gradient 1 and TPE on bumps (rough_terrain.BUMP_LEARNERS) were added before their runs,
# after Hill Climbing 1's; their flat crawls are the chapter-5 grid's and the learners' store's. TPE has Hill
# Climbing 1's trials; Policy Gradient 1, as in chapter 5, its iterations (three evaluations per policy: about
# three times the trials).
TERRAIN_RULES = (
    Rule("The trot is faster than the crawl on flat ground (Hill Climbing 1, equal budgets)", "greater",
         "trot on flat, HC1/flat", "crawl on flat, HC1/flat", "speed", thesis="the trot's rationale: speed"),
    Rule("On bumps the crawl is faster than the trot (each learned there)", "greater",
         "crawl on bumps, HC1/bumps", "trot on bumps, HC1/bumps", "speed",
         thesis="the crawl's rationale: three feet down on rough ground"),
    Rule("On bumps the trot falls more than the crawl (each learned there)", "greater",
         "trot on bumps, HC1/bumps falls", "crawl on bumps, HC1/bumps falls", "falls",
         thesis="the crawl's rationale: balance"),
    *(Rule(f"Learning on bumps pays on bumps ({name}, against the flat-learned crawl)", "greater",
           f"crawl on bumps, {learner}/bumps", f"crawl on flat, {learner}/bumps", "speed",
           thesis="future work (chapter 6)")
      for learner, name in (("HC1", "Hill Climbing 1"), ("PG1", "Policy Gradient 1"), ("TPE", "TPE"))),
    Rule("On bumps Hill Climbing 1 beats Policy Gradient 1 (each learned there)", "greater",
         "crawl on bumps, HC1/bumps", "crawl on bumps, PG1/bumps", "speed",
         thesis="chapter 5's claim, where perturbations may fall"),
    Rule("On bumps TPE beats Hill Climbing 1 (each learned there)", "greater", "crawl on bumps, TPE/bumps",
         "crawl on bumps, HC1/bumps", "speed", thesis="past the thesis"),
)


def median_within(values, limit: float, seed: int = 0, resamples: int = RESAMPLES,
                  level: float = LEVEL) -> tuple[float, float, float, str]:
    """Return the median of `values` (one per seed; inf for "not reached"), its percentile bootstrap interval,
    and the verdict of "the median is at most `limit`"."""
    values = np.asarray(values, dtype=float)
    medians = np.median(values[np.random.default_rng(seed).integers(0, len(values), size=(resamples, len(values)))],
                        axis=1)
    tail = (1 - level) / 2
    low, high = np.quantile(medians, [tail, 1 - tail], method="inverted_cdf")
    verdict = "reproduced" if high <= limit else "not reproduced" if low > limit else "inconclusive"
    return float(np.median(values)), float(low), float(high), verdict


def mean_interval(values, seed: int = 0, resamples: int = RESAMPLES, level: float = LEVEL) -> tuple[float, float]:
    """Return the percentile bootstrap interval of the mean of `values` (one per seed)."""
    values = np.asarray(values, dtype=float)
    means = values[np.random.default_rng(seed).integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)
    tail = (1 - level) / 2
    low, high = np.quantile(means, [tail, 1 - tail])
    return float(low), float(high)
