"""Local policy search (thesis section 4.2): Hill Climbing 1 and 2 (Algorithm 2), Policy Gradient 1 and 2
(Algorithm 3, Kohl and Stone's N-dimensional gradient with the thesis's correction).

Both work on any `Model` (an object with `evaluate(policies) -> scores`), so they also run on analytic test
functions. Every perturbation adds, in each dimension independently, one of -eps, 0, +eps. Policies are kept
inside the bounds by clipping each coordinate after every perturbation and every step. Version 1 always moves
(to the best perturbation, or along the gradient); version 2 ("greedy") moves only when the new policy scores
higher than the current one.

A search can stop and resume: `on_iteration` receives a checkpoint after every iteration (the trace so far, the
search's random state and the model's state), and `resume=checkpoint` continues from it to exactly the trace an
uninterrupted run gives.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from quadlearn.learning.models import Model
from quadlearn.simulation.gait import GaitParams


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
    # Per iteration, per perturbation: its signs in {-1, 0, 1} per dimension, its score (the mean of the repeats
    # for policy gradient) and the fraction of its trials that fell (0 where the model does not say).
    perturbation_signs: list = field(default_factory=list)
    perturbation_scores: list = field(default_factory=list)
    perturbation_falls: list = field(default_factory=list)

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

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text: str) -> SearchTrace:
        return cls(**json.loads(text))


def _counters(model: Model) -> tuple[int, int]:
    return getattr(model, "trials_run", 0), getattr(model, "cache_hits", 0)


class _Search:
    """Shared machinery: the random perturbations, bounds, bookkeeping and checkpoints."""

    def __init__(self, model: Model, start, iterations: int, perturbations: int, seed: int, epsilon, lower, upper):
        if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations <= 0:
            raise ValueError(f"iterations must be a positive integer, got {iterations!r}")
        if isinstance(perturbations, bool) or not isinstance(perturbations, (int, np.integer)) or perturbations <= 0:
            raise ValueError(f"perturbations must be a positive integer, got {perturbations!r}")
        self.model, self.iterations, self.perturbations = model, int(iterations), int(perturbations)
        self.epsilon = GaitParams.EPSILON.to_array() if epsilon is None else np.asarray(epsilon, dtype=float)
        self.lower = GaitParams.LOWER.to_array() if lower is None else np.asarray(lower, dtype=float)
        self.upper = GaitParams.UPPER.to_array() if upper is None else np.asarray(upper, dtype=float)
        self.start = start.to_array() if isinstance(start, GaitParams) else np.asarray(start, dtype=float)
        outside = (self.start < self.lower) | (self.start > self.upper)
        if self.start.shape != self.epsilon.shape or outside.any():
            raise ValueError(f"start {self.start.tolist()} must lie inside the bounds [{self.lower.tolist()}, "
                             f"{self.upper.tolist()}]")
        self.rng = np.random.default_rng(seed)
        self.last_falls = np.zeros(0)  # per policy of the last evaluation: the fraction of its trials that fell
        self._clock = time.perf_counter()
        self._offset = 0.0

    def perturb(self, policy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return t perturbed policies (t, N) and their signs in {-1, 0, +1} (t, N)."""
        signs = self.rng.integers(-1, 2, size=(self.perturbations, len(policy)))
        return self.clip(policy + signs * self.epsilon), signs

    def clip(self, policy: np.ndarray) -> np.ndarray:
        return np.clip(policy, self.lower, self.upper)

    def evaluate(self, policies: np.ndarray) -> tuple[np.ndarray, int, int]:
        """Return scores and the (new simulations, memo hits) the model spent on them; keep the falls."""
        before = _counters(self.model)
        scores = np.asarray(self.model.evaluate(policies), dtype=float)
        after = _counters(self.model)
        self.last_falls = np.asarray(getattr(self.model, "last_falls", np.zeros(len(policies))), dtype=float)
        new = after[0] - before[0] if hasattr(self.model, "trials_run") else len(policies)
        return scores, new, after[1] - before[1]

    def note_perturbations(self, trace: SearchTrace, signs: np.ndarray, scores: np.ndarray,
                           falls: np.ndarray) -> None:
        """Keep this iteration's perturbations for the record (appended before `record`)."""
        trace.perturbation_signs.append(signs.tolist())
        trace.perturbation_scores.append([float(v) for v in scores])
        trace.perturbation_falls.append([float(v) for v in falls])

    def run(self, trace: SearchTrace, begin: Callable, step: Callable, resume: dict | None,
            on_iteration: Callable | None) -> SearchTrace:
        """Score the start (`begin`) or restore `resume`, then iterate `step` up to the iteration count."""
        if resume is None:
            begin(trace)
        else:
            self.restore(trace, resume)
        while trace.iterations < self.iterations:
            policy, score, new, hits, measured = step(np.array(trace.policies[-1]), trace.scores[-1])
            self.record(trace, policy, score, new, hits, measured)
            if on_iteration is not None:
                on_iteration(trace, self.checkpoint(trace))
        return trace

    def record(self, trace, policy, score, new, hits, measured) -> None:
        trace.policies.append([float(v) for v in policy])
        trace.scores.append(float(score))
        trace.best_scores.append(max(float(score), trace.best_scores[-1]) if trace.best_scores else float(score))
        trace.new_trials.append(int(new))
        trace.memo_hits.append(int(hits))
        trace.measure_trials.append(int(measured))
        trace.seconds.append(self._offset + time.perf_counter() - self._clock)

    def checkpoint(self, trace: SearchTrace) -> dict:
        """Return everything needed to continue the search: trace, random state, model state."""
        state = self.model.get_state() if hasattr(self.model, "get_state") else None
        return {"trace": json.loads(trace.to_json()), "rng": self.rng.bit_generator.state, "model": state}

    def restore(self, trace: SearchTrace, checkpoint: dict) -> None:
        saved = SearchTrace(**checkpoint["trace"])
        if (saved.algorithm, saved.settings) != (trace.algorithm, trace.settings):
            raise ValueError(f"checkpoint is of {saved.algorithm} {saved.settings}, not {trace.algorithm} "
                             f"{trace.settings}")
        for name in ("policies", "scores", "best_scores", "new_trials", "memo_hits", "measure_trials", "seconds",
                     "perturbation_signs", "perturbation_scores", "perturbation_falls"):
            setattr(trace, name, getattr(saved, name))
        self.rng.bit_generator.state = checkpoint["rng"]
        if checkpoint["model"] is not None:
            self.model.set_state(checkpoint["model"])
        self._offset = trace.seconds[-1] if trace.seconds else 0.0


def hill_climbing(model: Model, start, iterations: int = 200, perturbations: int = 10, greedy: bool = False,
                  seed: int = 0, *, epsilon=None, lower=None, upper=None, resume: dict | None = None,
                  on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of Hill Climbing 1 (greedy=False) or 2 (greedy=True), Algorithm 2 of the thesis.

    Each iteration scores `perturbations` random neighbours once each and moves to the best; version 2 moves
    only if the best scores higher than the current policy's held score.
    """
    search = _Search(model, start, iterations, perturbations, seed, epsilon, lower, upper)
    trace = SearchTrace("hill_climbing_2" if greedy else "hill_climbing_1",
                        {"iterations": search.iterations, "perturbations": search.perturbations, "greedy": greedy,
                         "seed": seed})

    def begin(trace: SearchTrace) -> None:
        score, new, _ = search.evaluate(search.start[None])
        search.note_perturbations(trace, np.zeros((0, len(search.start)), dtype=int), np.zeros(0), np.zeros(0))
        search.record(trace, search.start, score[0], 0, 0, new)

    def step(policy: np.ndarray, score: float):
        candidates, signs = search.perturb(policy)
        scores, new, hits = search.evaluate(candidates)
        search.note_perturbations(trace, signs, scores, search.last_falls)
        best = int(np.argmax(scores))
        if greedy and scores[best] <= score:
            return policy, score, new, hits, 0
        return candidates[best], scores[best], new, hits, 0

    return search.run(trace, begin, step, resume, on_iteration)


def gradient_step(scores: np.ndarray, signs: np.ndarray, epsilon: np.ndarray, eta: float) -> np.ndarray:
    """Return Algorithm 3's adjustment A for perturbation scores (t,) and their signs (t, N) in {-1, 0, +1}.

    Per dimension n: the mean scores of the perturbations with +eps, 0 and -eps there; A_n = 0 if the 0 group is
    at least as good as both, else A_n = Avg+ - Avg-. A group that no perturbation fell into is left out (a
    missing + or - side counts as the 0 group's mean). Then A <- A / |A| * eps * eta (the thesis's correction,
    eps elementwise); a zero A stays zero.
    """
    A = np.zeros(signs.shape[1])
    for n in range(signs.shape[1]):
        groups = {s: scores[signs[:, n] == s] for s in (-1, 0, 1)}
        means = {s: g.mean() for s, g in groups.items() if len(g)}
        if not (1 in means or -1 in means):
            continue
        zero = means.get(0)
        plus, minus = means.get(1, zero), means.get(-1, zero)
        if zero is not None and zero >= plus and zero >= minus:
            continue
        A[n] = plus - minus
    norm = np.linalg.norm(A)
    return A if norm == 0 else A / norm * epsilon * eta


def policy_gradient(model: Model, start, iterations: int = 200, perturbations: int = 10, eta: float = 2.0,
                    greedy: bool = False, repeats: int = 3, seed: int = 0, *, epsilon=None, lower=None, upper=None,
                    resume: dict | None = None, on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of Policy Gradient 1 (greedy=False) or 2 (greedy=True), Algorithm 3 of the thesis.

    Each perturbation's score is the mean of `repeats` evaluations (on the deterministic model the memo table
    answers the repeats). Version 2 scores the stepped policy the same way and takes the step only if it scores
    higher than the current policy.
    """
    if not np.isfinite(eta) or eta <= 0:
        raise ValueError(f"eta must be a positive learning rate, got {eta!r}")
    if isinstance(repeats, bool) or not isinstance(repeats, (int, np.integer)) or repeats <= 0:
        raise ValueError(f"repeats must be a positive integer, got {repeats!r}")
    search = _Search(model, start, iterations, perturbations, seed, epsilon, lower, upper)
    trace = SearchTrace("policy_gradient_2" if greedy else "policy_gradient_1",
                        {"iterations": search.iterations, "perturbations": search.perturbations, "eta": float(eta),
                         "greedy": greedy, "repeats": int(repeats), "seed": seed})

    def mean_score(policies: np.ndarray) -> tuple[np.ndarray, int, int]:
        scores, new, hits = search.evaluate(np.repeat(policies, repeats, axis=0))
        search.last_falls = search.last_falls.reshape(len(policies), repeats).mean(axis=1)
        return scores.reshape(len(policies), repeats).mean(axis=1), new, hits

    def begin(trace: SearchTrace) -> None:
        score, new, _ = mean_score(search.start[None])
        search.note_perturbations(trace, np.zeros((0, len(search.start)), dtype=int), np.zeros(0), np.zeros(0))
        search.record(trace, search.start, score[0], 0, 0, new)

    def step(policy: np.ndarray, score: float):
        candidates, signs = search.perturb(policy)
        scores, new, hits = mean_score(candidates)
        search.note_perturbations(trace, signs, scores, search.last_falls)
        stepped = search.clip(policy + gradient_step(scores, signs, search.epsilon, eta))
        stepped_score, step_new, step_hits = mean_score(stepped[None])
        if not greedy:  # version 1 moves regardless; its new score is only measured for the record
            return stepped, stepped_score[0], new, hits, step_new
        if stepped_score[0] > score:
            return stepped, stepped_score[0], new + step_new, hits + step_hits, 0
        return policy, score, new + step_new, hits + step_hits, 0

    return search.run(trace, begin, step, resume, on_iteration)
