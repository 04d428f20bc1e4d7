"""Local policy search (thesis section 4.2): Hill Climbing 1 and 2 (Algorithm 2), Policy Gradient 1 and 2
(Algorithm 3, Kohl and Stone's N-dimensional gradient with the thesis's correction).

Both work on any `Model` (quadlearn.learning.models; `FunctionModel` wraps an analytic test function). Every
perturbation adds, in each dimension independently, one of -eps, 0, +eps. Every policy a search evaluates or
holds is reachable (quadlearn.simulation.reach). With `redraws` > 0 the perturbations are the thesis's moves: the
all-zero move is never drawn, and a perturbation that leaves the box or the reachable space is drawn again, up to
`redraws` times (one still outside after that is left out of the iteration; the trace counts both). With
`redraws` = 0 (the earlier rule) a perturbation is clipped to the box and moved back along its move to its last
reachable point (`project_along`), so it may end as the current policy. Policy gradient's step is always clipped
and moved back that way. How far each perturbation asked and the share of its move kept are in the trace, and
policy gradient groups the perturbations by their signs as evaluated. Version 1 always moves (to the best
perturbation, even when it scores below the current policy, or along the gradient); version 2 ("greedy") moves
only when the new policy scores higher than the current one.

A search can stop and resume: `on_iteration(trace, record)` receives one record after the start is scored and one
after every iteration (that iteration's trace entries, the search's random state and the model's checkpoint), and
`resume=records` continues from all the records so far to exactly the trace an uninterrupted run gives, also
past the iteration count the records were made with. A record may hold no state (null "rng" and "model") where
the last one holds the whole (a store converted from the first format does).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from quadlearn.learning.models import Model
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.reach import Demands, project_along
from quadlearn.validation import non_negative_int, number, positive_int, setting


def check_inside(start: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    """Raise ValueError unless `start` lies inside the box [lower, upper], naming the fields outside."""
    outside = [f"{name} = {x:g} not in [{lo:g}, {hi:g}]" for name, x, lo, hi in zip(FIELDS, start, lower, upper)
               if not lo <= x <= hi]
    if outside:
        raise ValueError(f"start must lie inside the bounds: {'; '.join(outside)}")


@dataclass(frozen=True)
class SearchConfig:
    """A search's settings: which learner, how long, its perturbations and steps, where it starts, its box."""

    learner: str = setting("HC1", "a name in quadlearn.learning.learners.LEARNERS")
    iterations: int = setting(200, "iterations per search (thesis chapter 5: 200)")
    perturbations: int = setting(10, "t, policies sampled around the current one per iteration (thesis: 10)")
    eta: float = setting(2.0, "policy gradient's learning rate, in epsilon units (thesis: 2)")
    repeats: int = setting(3, "evaluations per policy for policy gradient (Kohl's recommended 3)")
    tpe_window: int | None = setting(None, "TPE fits on its most recent points and its best ones only (None: on every "
                                           "point so far, whose cost grows with the run)", before=None)
    redraws: int = setting(20, "times a perturbation that leaves the space is drawn again (the thesis's moves); 0: "
                              "it is cut back along its move to the space's boundary instead (the earlier rule)",
                      before=0)
    start: tuple[float, ...] = setting(
        tuple(GaitParams.initial().to_array().tolist()), "the policy searches start from")
    epsilon: tuple[float, ...] = setting(
        tuple(GaitParams.EPSILON.to_array().tolist()), "perturbation sizes, our Table 4.1 (GaitParams.EPSILON)")
    lower: tuple[float, ...] = setting(
        tuple(GaitParams.LOWER.to_array().tolist()), "the box's lower bounds, per field (searches stay inside)")
    upper: tuple[float, ...] = setting(tuple(GaitParams.UPPER.to_array().tolist()), "the box's upper bounds, per field")

    def __post_init__(self) -> None:
        for name in ("iterations", "perturbations", "repeats"):
            object.__setattr__(self, name, positive_int(name, getattr(self, name)))
        object.__setattr__(self, "redraws", non_negative_int("redraws", self.redraws))
        if self.tpe_window is not None:
            object.__setattr__(self, "tpe_window", positive_int("tpe_window", self.tpe_window))
        object.__setattr__(self, "eta", number("eta", self.eta, 0.0, above=True, meaning="a positive learning rate"))
        for name in ("start", "epsilon", "lower", "upper"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != len(FIELDS):
                raise ValueError(f"{name} must give {len(FIELDS)} values {FIELDS}, got {len(values)}")
            object.__setattr__(self, name, values)
        if not all(e > 0 for e in self.epsilon):
            raise ValueError(f"epsilon must be positive in every field {FIELDS}, got {list(self.epsilon)}")
        check_inside(np.array(self.start), np.array(self.lower), np.array(self.upper))


DEFAULT = SearchConfig()


def check_reachable(start: np.ndarray, demands: Demands) -> None:
    """Raise ValueError unless the policy `start` asks only what the legs reach and the controls allow."""
    if not demands.reachable[0]:
        raise ValueError(f"start must be reachable (quadlearn.simulation.reach): it asks "
                         f"{1000 * demands.reach_excess[0]:.1f} mm beyond the legs' reach and "
                         f"{demands.control_excess[0]:.3f} of a control range beyond the controls'")


@dataclass(frozen=True)
class Step:
    """What one iteration of a search decided: the policy it now holds, that policy's held score, and the work."""

    policy: np.ndarray
    score: float
    new_trials: int  # simulations the search itself ran in this iteration
    memo_hits: int  # scores the memo table answered
    measure_trials: int = 0  # simulations run only to record a score (outside the search budget)
    step_kept: float = 1.0  # share of policy gradient's step kept inside the space
    points: list | None = None  # the points evaluated, kept in the record where a learner resumes from them (TPE)


@dataclass(frozen=True)
class Evaluation:
    """Scores of some policies and what they cost: per policy its score (the mean over its repeats) and the shares
    of its trials that fell and that the crawl limit cut short; the simulations the model ran and the scores its
    memo table answered."""

    scores: np.ndarray
    falls: np.ndarray
    cut_short: np.ndarray
    new_trials: int
    memo_hits: int


@dataclass(frozen=True)
class Candidates:
    """Policies kept inside the space: per policy the share of its move kept and what it asked beyond the space, and
    for perturbations their signs as evaluated (none for learners that propose points: CMA-ES, TPE)."""

    policies: np.ndarray
    kept: np.ndarray
    asked: Demands
    signs: np.ndarray
    redraws: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # per policy, with redraws
    left_out: int = 0  # perturbations left out: still outside the space after every redraw

    def __getitem__(self, rows) -> Candidates:
        signs = self.signs[rows] if len(self.signs) else self.signs
        redraws = self.redraws[rows] if len(self.redraws) else self.redraws
        return Candidates(self.policies[rows], self.kept[rows], self.asked[rows], signs, redraws, self.left_out)


@dataclass
class SearchTrace:
    """What a search did, per iteration; index 0 is the start, index i the state after iteration i.

    `scores[i]` is the score the search holds for `policies[i]`, the policy it moved to in iteration i: for
    hill climbing the score of the best perturbation (version 2 keeps the old policy and score when that is not
    higher); for policy gradient the mean of `repeats` evaluations of the new policy. Policy gradient 1 never
    needs that score, so it is measured only for the record, and those trials are `measure_trials`, outside the
    search budget (`new_trials` simulations run plus `memo_hits` answered from the memo table).
    """

    algorithm: str
    settings: dict
    policies: list = field(default_factory=list)
    scores: list = field(default_factory=list)
    best_scores: list = field(default_factory=list)
    new_trials: list = field(default_factory=list)
    memo_hits: list = field(default_factory=list)
    measure_trials: list = field(default_factory=list)
    seconds: list = field(default_factory=list)  # wall time since the search started, cumulative
    step_kept: list = field(default_factory=list)  # share of policy gradient's step kept inside the space (else 1)
    # Per iteration, per perturbation (CMA-ES: per candidate): its signs in {-1, 0, 1} per dimension as evaluated,
    # its score (the mean of the repeats for policy gradient), the fraction of its trials that fell (0 where the
    # model does not say) and that the crawl limit cut short (None: a record made before it was kept; NaN: a memo
    # answer saved before then), the share of its move kept inside the space, and how far the move it was drawn as
    # asked beyond the legs' reach [m] and beyond the controls' range [share of the range].
    perturbation_signs: list = field(default_factory=list)
    perturbation_scores: list = field(default_factory=list)
    perturbation_falls: list = field(default_factory=list)
    perturbation_cut_short: list = field(default_factory=list)
    perturbation_kept: list = field(default_factory=list)
    perturbation_reach_asked: list = field(default_factory=list)
    perturbation_control_asked: list = field(default_factory=list)
    # Per iteration, with redraws: per perturbation evaluated the times it was drawn again, and how many were left
    # out because they stayed outside the space after every redraw (empty and 0 under the earlier rule).
    perturbation_redraws: list = field(default_factory=list)
    perturbations_left_out: list = field(default_factory=list)

    @property
    def iterations(self) -> int:
        """Return the number of iterations completed."""
        return len(self.scores) - 1

    @property
    def best_score(self) -> float:
        return float(max(self.scores))

    @property
    def best_policy(self) -> GaitParams:
        return GaitParams.from_array(self.policies[int(np.argmax(self.scores))])

    @property
    def trials(self) -> np.ndarray:
        """Return the simulations the search itself ran per iteration (memo hits and measurements excluded)."""
        return np.array(self.new_trials)

    def entry(self, i: int) -> dict:
        """Return iteration i's value of every per-iteration field."""
        return {name: getattr(self, name)[i] for name in PER_ITERATION}

    def append(self, entry: dict) -> None:
        """Add one iteration's values (as `entry` returns them; a record written before a field of `_ADDED_LATER`
        existed has none, and gets the value that says so)."""
        for name in PER_ITERATION:
            getattr(self, name).append(entry.get(name, _ADDED_LATER.get(name)))

    @classmethod
    def from_json(cls, text: str) -> SearchTrace:
        data = json.loads(text)
        iterations = len(data["scores"])
        return cls(**{name: [_ADDED_LATER[name]] * iterations for name in _ADDED_LATER} | data)

    def to_json(self) -> str:
        return json.dumps(asdict(self))


PER_ITERATION = ("policies", "scores", "best_scores", "new_trials", "memo_hits", "measure_trials", "seconds",
                 "step_kept", "perturbation_signs", "perturbation_scores", "perturbation_falls", "perturbation_cut_short",
                 "perturbation_kept", "perturbation_reach_asked", "perturbation_control_asked", "perturbation_redraws",
                 "perturbations_left_out")
# Per-iteration fields newer than stores, and what an older record holds for them (None: not recorded).
_ADDED_LATER = {"perturbation_cut_short": None, "perturbation_redraws": [], "perturbations_left_out": 0}


BOX_ROUNDING = 1e-9  # [epsilons] how far past a bound a move's rounding error may put it and still lie on it


class SearchLoop:
    """Shared machinery: the random perturbations, bounds, bookkeeping and checkpoints."""

    def __init__(self, model: Model, start, iterations: int, perturbations: int, seed: int, epsilon, lower, upper,
                 redraws: int = 0):
        if not isinstance(model, Model):
            raise TypeError(f"model must implement quadlearn.learning.models.Model (evaluate, counters, checkpoint, "
                            f"restore); wrap a plain function in FunctionModel. Got {type(model).__name__}")
        self.model = model
        self.iterations = positive_int("iterations", iterations)
        self.perturbations = positive_int("perturbations", perturbations)
        self.redraws = non_negative_int("redraws", redraws)
        self.epsilon = np.asarray(DEFAULT.epsilon if epsilon is None else epsilon, dtype=float)
        self.lower = np.asarray(DEFAULT.lower if lower is None else lower, dtype=float)
        self.upper = np.asarray(DEFAULT.upper if upper is None else upper, dtype=float)
        self.start = start.to_array() if isinstance(start, GaitParams) else np.asarray(start, dtype=float)
        if self.start.shape != (len(FIELDS),):
            raise ValueError(f"start must give {len(FIELDS)} values {FIELDS}, got shape {self.start.shape}")
        check_inside(self.start, self.lower, self.upper)
        check_reachable(self.start, model.demands(self.start[None]))
        self.rng = np.random.default_rng(seed)
        self._clock = time.perf_counter()
        self._offset = 0.0

    def settings(self, **more) -> dict:
        """Return the search's settings as a trace keeps them (the iteration count is not one: it may grow)."""
        return {"perturbations": self.perturbations, **more, "epsilon": self.epsilon.tolist(),
                "lower": self.lower.tolist(), "upper": self.upper.tolist(),
                **({"redraws": self.redraws} if self.redraws else {})}

    def perturb(self, policy: np.ndarray) -> Candidates:
        """Return up to t perturbed policies (t, N) inside the space, with their signs as evaluated (t, N): the
        thesis's moves, drawn again where they leave the space (`redraws` > 0), or cut back to it (`redraws` = 0)."""
        if self.redraws:
            return self._redrawn(policy)
        signs = self.rng.integers(-1, 2, size=(self.perturbations, len(policy)))
        inside = self.keep_inside(policy, policy + signs * self.epsilon)
        return Candidates(inside.policies, inside.kept, inside.asked, np.sign(inside.policies - policy).astype(int))

    def _moves(self, count: int, dimensions: int) -> np.ndarray:
        """Return `count` random moves (count, N) in {-1, 0, 1}, none of them all zero."""
        signs = self.rng.integers(-1, 2, size=(count, dimensions))
        while (still := ~signs.any(axis=1)).any():
            signs[still] = self.rng.integers(-1, 2, size=(int(still.sum()), dimensions))
        return signs

    def _redrawn(self, policy: np.ndarray) -> Candidates:
        """Return the thesis's moves from `policy`, each drawn again while it leaves the box or the reachable space
        (at most `redraws` times; one still outside is left out), with the redraws per move kept."""
        signs = self._moves(self.perturbations, len(policy))
        redrawn = np.zeros(self.perturbations, dtype=int)
        inside = np.zeros(self.perturbations, dtype=bool)
        pending = np.arange(self.perturbations)
        for attempt in range(self.redraws + 1):
            if attempt:
                signs[pending] = self._moves(len(pending), len(policy))
                redrawn[pending] += 1
            boxed = self.inside(self._on_the_box(policy + signs[pending] * self.epsilon))
            inside[pending[boxed]] = True
            pending = pending[~boxed]
            if not len(pending):
                break
        policies = self._on_the_box(policy + signs[inside] * self.epsilon)
        return Candidates(policies, np.ones(len(policies)), self.model.demands(policies), signs[inside],
                          redraws=redrawn[inside], left_out=int((~inside).sum()))

    def _on_the_box(self, policies: np.ndarray) -> np.ndarray:
        """Return moves (P, N) with a value a rounding error past a bound (BOX_ROUNDING epsilons) set on the bound:
        the thesis's moves add whole epsilons, and 1.0 Hz and five steps of 0.1 is 1.5000000000000004, whose next
        step, 1.6000000000000005, is the box's 1.6 Hz, not outside it."""
        near = BOX_ROUNDING * self.epsilon
        policies = np.where((policies > self.upper) & (policies <= self.upper + near), self.upper, policies)
        return np.where((policies < self.lower) & (policies >= self.lower - near), self.lower, policies)

    def inside(self, policies: np.ndarray) -> np.ndarray:
        """Return which policies (P, N) lie in the box and the reachable space."""
        boxed = ((policies >= self.lower) & (policies <= self.upper)).all(axis=1)
        boxed[boxed] = self.model.reachable(policies[boxed])
        return boxed

    def draw_inside(self, origin: np.ndarray, draw: Callable[[np.ndarray], np.ndarray], count: int) -> Candidates:
        """Return `count` proposals drawn by `draw(slots)` (one point (N,) per slot index it is given): with
        `redraws` > 0 each one that leaves the box or the reachable space is drawn again in its slot, at most
        `redraws` times (counted per proposal); any still outside, and with `redraws` = 0 every one, is moved back
        toward `origin` as far as it asks beyond (`keep_inside`). The thesis's moves get the same rule (`perturb`)."""
        points = np.array(draw(np.arange(count)), dtype=float)
        redrawn = np.zeros(count, dtype=int)
        for _ in range(self.redraws):
            pending = np.flatnonzero(~self.inside(points))
            if not len(pending):
                break
            points[pending] = draw(pending)
            redrawn[pending] += 1
        inside = self.keep_inside(origin, points)
        return Candidates(inside.policies, inside.kept, inside.asked, inside.signs,
                          redraws=redrawn if self.redraws else inside.redraws)

    def keep_inside(self, origin: np.ndarray, candidates: np.ndarray) -> Candidates:
        """Return candidates (C, N) clipped to the box, then moved back toward the reachable `origin` as far as
        they ask beyond the space (`project_along`), with the shares kept and the demands for the record."""
        boxed = np.clip(np.atleast_2d(candidates), self.lower, self.upper)
        inside, kept, asked = project_along(origin, boxed, self.model.demands)
        inside = np.clip(inside, self.lower, self.upper)  # origin + 1 x (boxed - origin) may round an ulp outside
        return Candidates(inside, kept, asked, np.zeros((0, len(self.start)), dtype=int))

    def evaluate(self, policies: np.ndarray, repeats: int = 1) -> Evaluation:
        """Return each policy's score, the mean of `repeats` evaluations, its falls, and what the model spent."""
        if not len(policies):
            return Evaluation(np.zeros(0), np.zeros(0), np.zeros(0), 0, 0)
        trials, hits = self.model.trials_run, self.model.cache_hits
        per_trial = [np.asarray(values, dtype=float) for values in (
            self.model.evaluate(np.repeat(policies, repeats, axis=0)), self.model.last_falls, self.model.last_cut_short)]
        scores, falls, cut_short = (values.reshape(len(policies), repeats).mean(axis=1) for values in per_trial)
        return Evaluation(scores, falls, cut_short, self.model.trials_run - trials, self.model.cache_hits - hits)

    def score_start(self, repeats: int = 1) -> Step:
        """Return the first step: the start, scored (its trials are measurements, outside the search budget)."""
        evaluation = self.evaluate(self.start[None], repeats)
        return Step(self.start, evaluation.scores[0], 0, 0, measure_trials=evaluation.new_trials)

    def note_perturbations(self, trace: SearchTrace, candidates: Candidates, evaluation: Evaluation) -> None:
        """Keep this iteration's evaluated candidates for the record (appended before `record`)."""
        trace.perturbation_signs.append(candidates.signs.tolist())
        trace.perturbation_redraws.append(candidates.redraws.tolist())
        trace.perturbations_left_out.append(candidates.left_out)
        for name, values in (("scores", evaluation.scores), ("falls", evaluation.falls),
                             ("cut_short", evaluation.cut_short), ("kept", candidates.kept),
                             ("reach_asked", candidates.asked.reach_excess),
                             ("control_asked", candidates.asked.control_excess)):
            getattr(trace, f"perturbation_{name}").append([float(v) for v in values])

    def run(self, trace: SearchTrace, begin: Callable[[], Step], step: Callable[[np.ndarray, float], Step],
            resume: list[dict] | None, on_iteration: Callable | None) -> SearchTrace:
        """Score the start (`begin`) or restore `resume`, then iterate `step` up to the iteration count."""
        if resume:
            self.restore(trace, resume)
        else:
            none = np.zeros(0)
            self.note_perturbations(trace, Candidates(np.zeros((0, len(self.start))), none, Demands.none(0),
                                                      np.zeros((0, len(self.start)), dtype=int)),
                                    Evaluation(none, none, none, 0, 0))
            self.record(trace, begin(), on_iteration)
        while trace.iterations < self.iterations:
            self.record(trace, step(np.array(trace.policies[-1]), trace.scores[-1]), on_iteration)
        return trace

    def record(self, trace: SearchTrace, step: Step, on_iteration: Callable | None) -> None:
        """Append a step to the trace and hand its checkpoint record to `on_iteration`."""
        score = float(step.score)
        trace.policies.append([float(v) for v in step.policy])
        trace.scores.append(score)
        trace.best_scores.append(max(score, trace.best_scores[-1]) if trace.best_scores else score)
        trace.new_trials.append(int(step.new_trials))
        trace.memo_hits.append(int(step.memo_hits))
        trace.measure_trials.append(int(step.measure_trials))
        trace.step_kept.append(float(step.step_kept))
        trace.seconds.append(self._offset + time.perf_counter() - self._clock)
        if on_iteration is not None:
            on_iteration(trace, self.checkpoint(trace, step.points))

    def checkpoint(self, trace: SearchTrace, points: list | None = None) -> dict:
        """Return the record of the last iteration: its trace entries, the random state, the model's checkpoint,
        and the points it evaluated where the learner keeps them (`Step.points`)."""
        record = {"iteration": trace.iterations, "entry": trace.entry(-1), "rng": self.rng.bit_generator.state,
                  "model": self.model.checkpoint()} | ({} if points is None else {"points": points})
        if trace.iterations == 0:
            record |= {"algorithm": trace.algorithm, "settings": trace.settings}
        return record

    def restore(self, trace: SearchTrace, records: list[dict]) -> None:
        """Rebuild the trace, the random state and the model from every record so far."""
        header = records[0]
        if (header.get("algorithm"), header.get("settings")) != (trace.algorithm, trace.settings):
            raise ValueError(f"the records are of {header.get('algorithm')} {header.get('settings')}, not "
                             f"{trace.algorithm} {trace.settings}")
        for i, record in enumerate(records):
            if record["iteration"] != i:
                raise ValueError(f"record {i} is of iteration {record['iteration']}: the records must run 0, 1, 2, ...")
            trace.append(record["entry"])
        self.rng.bit_generator.state = records[-1]["rng"]
        self.model.restore(record["model"] for record in records if record["model"] is not None)
        self._offset = trace.seconds[-1]


def hill_climbing(model: Model, start, iterations: int = DEFAULT.iterations,
                  perturbations: int = DEFAULT.perturbations, greedy: bool = False, seed: int = 0, *, epsilon=None,
                  lower=None, upper=None, redraws: int = DEFAULT.redraws, resume: list[dict] | None = None,
                  on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of Hill Climbing 1 (greedy=False) or 2 (greedy=True), Algorithm 2 of the thesis.

    Each iteration scores `perturbations` random neighbours once each and moves to the best, also when it scores
    below the current policy; version 2 moves only if the best scores higher than the current policy's held score.
    """
    search = SearchLoop(model, start, iterations, perturbations, seed, epsilon, lower, upper, redraws)
    trace = SearchTrace("hill_climbing_2" if greedy else "hill_climbing_1",
                        search.settings(greedy=greedy, seed=seed))

    def step(policy: np.ndarray, score: float) -> Step:
        candidates = search.perturb(policy)
        evaluation = search.evaluate(candidates.policies)
        search.note_perturbations(trace, candidates, evaluation)
        scores, new, hits = evaluation.scores, evaluation.new_trials, evaluation.memo_hits
        if not len(scores):  # every perturbation stayed outside the space: nothing to move to
            return Step(policy, score, new, hits)
        best = int(np.argmax(scores))
        if greedy and scores[best] <= score:
            return Step(policy, score, new, hits)
        return Step(candidates.policies[best], scores[best], new, hits)

    return search.run(trace, search.score_start, step, resume, on_iteration)


def gradient_step(scores: np.ndarray, signs: np.ndarray, epsilon: np.ndarray, eta: float) -> np.ndarray:
    """Return Algorithm 3's adjustment A for perturbation scores (t,) and their signs (t, N) in {-1, 0, +1}.

    Per dimension n: the mean scores of the perturbations with +eps, 0 and -eps there; A_n = 0 if the 0 group is
    at least as good as both, else A_n = Avg+ - Avg-. A group that no perturbation fell into is left out (a
    missing + or - side counts as the 0 group's mean; with no 0 group either, A_n = 0). Then
    A <- A / |A| * eps * eta (the thesis's correction, eps elementwise); a zero A stays zero.
    """
    A = np.zeros(signs.shape[1])
    for n in range(signs.shape[1]):
        groups = {s: scores[signs[:, n] == s] for s in (-1, 0, 1)}
        means = {s: g.mean() for s, g in groups.items() if len(g)}
        if not (1 in means or -1 in means):
            continue
        zero = means.get(0)
        plus, minus = means.get(1, zero), means.get(-1, zero)
        if plus is None or minus is None:  # one side only and no 0 group: nothing to contrast
            continue
        if zero is not None and zero >= plus and zero >= minus:
            continue
        A[n] = plus - minus
    norm = np.linalg.norm(A)
    return A if norm == 0 else A / norm * epsilon * eta


def policy_gradient(model: Model, start, iterations: int = DEFAULT.iterations,
                    perturbations: int = DEFAULT.perturbations, eta: float = DEFAULT.eta, greedy: bool = False,
                    repeats: int = DEFAULT.repeats, seed: int = 0, *, epsilon=None, lower=None, upper=None,
                    redraws: int = DEFAULT.redraws, resume: list[dict] | None = None,
                    on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of Policy Gradient 1 (greedy=False) or 2 (greedy=True), Algorithm 3 of the thesis.

    Each perturbation's score is the mean of `repeats` evaluations (on the deterministic model the memo table
    answers the repeats). Version 2 scores the stepped policy the same way and takes the step only if it scores
    higher than the current policy.
    """
    eta = number("eta", eta, 0.0, above=True, meaning="a positive learning rate")
    repeats = positive_int("repeats", repeats)
    search = SearchLoop(model, start, iterations, perturbations, seed, epsilon, lower, upper, redraws)
    trace = SearchTrace("policy_gradient_2" if greedy else "policy_gradient_1",
                        search.settings(eta=eta, greedy=greedy, repeats=repeats, seed=seed))

    def step(policy: np.ndarray, score: float) -> Step:
        candidates = search.perturb(policy)
        evaluation = search.evaluate(candidates.policies, repeats)
        search.note_perturbations(trace, candidates, evaluation)
        new, hits = evaluation.new_trials, evaluation.memo_hits
        moved = search.keep_inside(policy, policy + gradient_step(evaluation.scores, candidates.signs, search.epsilon,
                                                                  eta))
        stepped, kept = moved.policies[0], float(moved.kept[0])
        stepped_score = search.evaluate(stepped[None], repeats)
        step_new, step_hits = stepped_score.new_trials, stepped_score.memo_hits
        if not greedy:  # version 1 moves regardless; its new score is only measured for the record
            return Step(stepped, stepped_score.scores[0], new, hits, measure_trials=step_new, step_kept=kept)
        if stepped_score.scores[0] > score:
            return Step(stepped, stepped_score.scores[0], new + step_new, hits + step_hits, step_kept=kept)
        return Step(policy, score, new + step_new, hits + step_hits, step_kept=kept)

    return search.run(trace, lambda: search.score_start(repeats), step, resume, on_iteration)
