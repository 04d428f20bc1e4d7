"""Decision rules for the thesis's claims, fixed before the runs they judge: effect sizes over seeds with 95%
bootstrap intervals, and one of three verdicts.

A comparison takes one number per seed for each of two groups (for example each run's re-scored final best
policy, HC1 against PG1) and estimates the difference of their means, A - B, with a percentile bootstrap
interval (seeds resampled with replacement, within each group, or as pairs where the runs share their seeds: the
same grid seed, re-scored on the same fresh trial seeds). Beside it stand Hedges' g (the difference in pooled
standard deviations, small-sample corrected) and the groups' sizes. `margin` is the smallest difference that
matters (in the groups' unit), fixed with the claim. The verdict follows from where the interval lies, by the
claim's kind:

- "greater" (A beats B by more than the margin): reproduced if the whole interval lies above the margin; not
  reproduced if it lies wholly below it; otherwise inconclusive.
- "equivalent" (A and B are the same within the margin): reproduced if the whole interval lies strictly inside
  (-margin, margin); not reproduced if it lies wholly outside that band; otherwise inconclusive.
- "not greater" (A does not beat B by the margin, e.g. "a higher learning rate does not help"): reproduced if
  the whole interval is below the margin; not reproduced if it lies wholly above it; otherwise inconclusive.

"Inconclusive" is a verdict, not a failure, stated with the smallest effect the design detects: `detectable`, how
far the true difference must lie beyond the rule's boundary for the interval to clear it with POWER (80%) of the
time, (z(0.975) + z(0.8)) standard errors of the difference over the seeds. Where the thesis gives both magnitudes,
each claim also sets ours beside its: the difference as a share of B, ours and the thesis's, whether they agree
within MAGNITUDE_FACTOR, and what the design says of an effect of the thesis's size (`design`): decided, within
reach but not what we found, or under the interval's half-width (more seeds needed).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from statistics import NormalDist

import numpy as np
import pandas as pd

KINDS = ("greater", "equivalent", "not greater")
# Margin. 2% of the reference is the smallest difference we call a difference: about twice the 95th percentile
# of the simulation's own error at the start (figures/eps_and_crn_quadruped.md: 6.9 mm/s of 205 mm/s, 3.4%, for
# one trial; re-scoring averages several). Every rule's margin is a share of B; this one unless it says otherwise.
SPEED_MARGIN = 0.02
VERDICTS = ("reproduced", "not reproduced", "inconclusive")
LEVEL = 0.95  # two-sided interval
RESAMPLES = 10_000  # bootstrap resamples
MIN_SEEDS = 10  # a comparison between learners or models needs at least this many seeds per group
MAGNITUDE_FACTOR = 2.0  # our effect agrees with the thesis's when the two shares of B differ by at most this factor
POWER = 0.8  # the chance with which the smallest detectable effect (`detectable`) is decided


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
    detectable: float  # the smallest distance of the true difference from the rule's boundary decided with POWER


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


def detectable(a: np.ndarray, b: np.ndarray, paired: bool = False, power: float = POWER, level: float = LEVEL) -> float:
    """Return how far the true mean(a) - mean(b) must lie beyond a rule's boundary for a `level` interval to clear
    it with probability `power`: (z((1 + level) / 2) + z(power)) standard errors of the difference (of the pairs'
    differences where `paired`)."""
    if paired:
        error = np.std(a - b, ddof=1) / np.sqrt(len(a))
    else:
        error = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    normal = NormalDist()
    return float((normal.inv_cdf((1 + level) / 2) + normal.inv_cdf(power)) * error)


def verdict(kind: str, low: float, high: float, margin: float) -> str:
    """Return the verdict of a claim of this kind on the interval [low, high] of A - B (see the module's rules)."""
    if kind == "greater":
        if low > margin:
            return "reproduced"
        return "not reproduced" if high < margin else "inconclusive"
    if kind == "equivalent":
        if -margin < low and high < margin:
            return "reproduced"
        return "not reproduced" if low >= margin or high <= -margin else "inconclusive"
    if kind == "not greater":
        if high < margin:
            return "reproduced"
        return "not reproduced" if low > margin else "inconclusive"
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
                      verdict(kind, low, high, margin), detectable(a, b, paired))


@dataclass(frozen=True)
class Group:
    """A typed reference to the per-seed values a claim compares: the study that measures them, the learner and
    model of its runs (or the study's own variant of them), and what each seed contributes. Each study builds its
    groups with a `group(...)` function that refuses a learner, model or variant it does not run, so a rule that
    names an unknown group raises where it is defined."""

    study: str
    learner: str
    model: str
    variant: str = ""
    measure: str = "best"
    label: str = field(default="", compare=False)  # how tables name it

    def __str__(self) -> str:
        return self.label


@dataclass(frozen=True)
class Rule:
    """A claim of the thesis and how it is decided: A against B, one number per seed each, and the margin."""

    claim: str
    kind: str
    a: Group  # the group whose per-seed values are A
    b: Group
    measure: str  # what each seed contributes
    margin_share: float = SPEED_MARGIN  # the margin as a share of B's mean
    thesis: str = ""  # the thesis's own magnitude, to print beside ours
    seeds: int = MIN_SEEDS  # the fewest seeds per group the rule accepts (a sweep: 5 on one model)
    paired: bool = False  # A's and B's values pair by seed (the same grid seeds, re-scored on the same trials)
    thesis_a: float | None = None  # the thesis's values of A and B where it gives both, in its own unit
    thesis_b: float | None = None
    margin: float | None = None  # a margin in the groups' unit instead of the share of B (a measure near 0)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"rule {self.claim!r}: unknown kind {self.kind!r}; the kinds are {list(KINDS)}")
        if not (np.isfinite(self.margin_share) and self.margin_share > 0):
            raise ValueError(f"rule {self.claim!r}: margin_share must be a positive share of B, got "
                             f"{self.margin_share!r}")
        if self.margin is not None and not (np.isfinite(self.margin) and self.margin > 0):
            raise ValueError(f"rule {self.claim!r}: margin must be a positive number, got {self.margin!r}")
        if (self.thesis_a is None) != (self.thesis_b is None) or self.thesis_b == 0:
            raise ValueError(f"rule {self.claim!r}: give both thesis_a and thesis_b (B not 0), or neither")
        for side in (self.a, self.b):
            if not isinstance(side, Group):
                raise TypeError(f"rule {self.claim!r} names {side!r}: name a group by its study's group(...), "
                                f"not by a string")




@dataclass(frozen=True)
class Definition:
    """What decides a study's verdicts beside its rules' comparisons, fixed with them (and in their digest): the
    optimum's definition, a scoring rule, what counts as a fall: its name, what it says and the values it uses."""

    name: str
    text: str
    values: tuple = ()


def rules_digest(rules) -> str:
    """Return a digest of decision rules and definitions (each one's every field): a store's runs file records it
    when a run begins, so that rules changed after the runs they judge began show (`registry.Bound.rules_state`)."""
    return hashlib.sha256("\n".join(map(repr, rules)).encode()).hexdigest()[:16]


def claims(groups: dict[Group, np.ndarray], rules, falls: dict[Group, tuple[int, int]] | None = None,
           fall_share: float = 0.0) -> pd.DataFrame:
    """Return every claim of `rules` decided by its rule (fixed before the run), with the effect, its 95% interval,
    Hedges' g and the thesis's magnitude; a rule whose groups were not measured, or hold undefined values (NaN: a run
    with nothing to measure), says so. A claim that reads falls (a group of it in `falls`: the falls among the
    trials or perturbations that group reads, and their count) is decided only where one of its groups fell at least
    `fall_share` of the time, else it is "not measurable here" with the falls counted (definitions.FALL_CLAIMS)."""
    rows = []
    for rule in rules:
        row = {"claim": rule.claim, "A": rule.a.label, "B": rule.b.label, "measure": rule.measure, "kind": rule.kind}
        missing = [name for name in (rule.a, rule.b) if name not in groups]
        if missing:
            rows.append(row | {"verdict": "not measured", "why": f"no runs of {' and '.join(map(str, missing))}",
                               "paired": rule.paired, "thesis": rule.thesis})
            continue
        counted = {group: (falls or {})[group] for group in (rule.a, rule.b) if group in (falls or {})}
        if counted and max(fell / max(count, 1) for fell, count in counted.values()) < fall_share:
            said = "; ".join(f"{group.label}: {fell} of {count}" for group, (fell, count) in counted.items())
            rows.append(row | {"verdict": "not measurable here", "why": f"fell {said}, under the {fall_share:.0%} a "
                               "fall claim needs in one group at least", "paired": rule.paired,
                               "thesis": rule.thesis})
            continue
        a, b = groups[rule.a], groups[rule.b]
        undefined = [f"{name}: {int((~np.isfinite(values)).sum())} of {len(values)}"
                     for name, values in ((rule.a, a), (rule.b, b)) if not np.isfinite(values).all()]
        if undefined:  # a run where the measure has nothing to measure (as a tilt from falls where none fell)
            rows.append(row | {"verdict": "not measured", "why": f"undefined values ({'; '.join(undefined)})",
                               "paired": rule.paired, "thesis": rule.thesis})
            continue
        if min(len(a), len(b)) < rule.seeds or (rule.paired and len(a) != len(b)):
            rows.append(row | {"verdict": "not measured", "why": f"{len(a)} and {len(b)} values; the rule needs "
                               f"{rule.seeds} each{', paired' if rule.paired else ''}", "paired": rule.paired,
                               "thesis": rule.thesis})
            continue
        margin = rule.margin_share * abs(b.mean()) if rule.margin is None else rule.margin
        result = compare(a, b, rule.kind, margin, paired=rule.paired, min_seeds=rule.seeds)
        ours = result.difference / b.mean() if b.mean() else np.nan
        rows.append(row | {
            "verdict": result.verdict, "why": "", "paired": rule.paired, "A mean": a.mean(), "B mean": b.mean(),
            "difference (A - B)": result.difference, "95% interval, low": result.low, "95% interval, high": result.high,
            "relative to B": ours, "Hedges g": result.hedges_g, "margin": margin,
            "detectable at 80% power": result.detectable, "n (A, B)": f"{result.n_a}, {result.n_b}",
            "thesis": rule.thesis, "design": ""} | _beside_the_thesis(rule, ours, result, b.mean()))
    return pd.DataFrame(rows)


def _beside_the_thesis(rule: Rule, ours: float, result: Comparison, b_mean: float) -> dict:
    """Return the thesis's effect as a share of B, whether ours agrees with it within MAGNITUDE_FACTOR, and what the
    design says of an effect of its size in our units (`design_for_the_thesis`; empty where the thesis gives no
    magnitudes)."""
    if rule.thesis_b is None:
        return {}
    theirs = (rule.thesis_a - rule.thesis_b) / rule.thesis_b
    ratio = ours / theirs if theirs else np.nan
    agrees = bool(np.isfinite(ratio) and 1 / MAGNITUDE_FACTOR <= ratio <= MAGNITUDE_FACTOR)
    return {"thesis relative to B": theirs, "ours / thesis": ratio, f"agrees within x{MAGNITUDE_FACTOR:g}": agrees,
            "design": design_for_the_thesis(result, theirs * b_mean)}


def design_for_the_thesis(result: Comparison, thesis_effect: float) -> str:
    """Return what a comparison's design says of an effect of the thesis's size (in the groups' unit): "decided"
    where the verdict is not inconclusive, "within reach" where it is but the effect exceeds the interval's
    half-width (an effect that large would have shown: ours is smaller), and "needs more seeds" where the effect is
    under the half-width (this many seeds cannot decide an effect of the thesis's size)."""
    if result.verdict != "inconclusive":
        return "decided"
    half_width = (result.high - result.low) / 2
    return "within reach: ours is smaller" if abs(thesis_effect) > half_width else "needs more seeds"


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
