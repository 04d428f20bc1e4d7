"""A model-based learner for small budgets: the tree-structured Parzen estimator (TPE) through optuna's ask/tell
interface, beside hill climbing, policy gradient and CMA-ES.

TPE models where good scores lie (a Parzen density of the best trials against one of the rest, all six
parameters jointly) and proposes where their ratio is highest. Each generation asks `batch` proposals at once
(the constant liar spreads them), keeps each inside the reachable space by the rule of every search (asked again
where it leaves the space, `redraws` times at most, the one it replaces told the worst score so far so that the
densities move away from there; else moved back toward the best policy so far, `SearchLoop.draw_inside`; without
redraws, once the best policy lies on the space's boundary, most proposals are moved all the way back onto it),
and evaluates the whole batch in one `evaluate` call (one rollout batch). optuna is told the points as evaluated: each proposal's trial is closed as failed (it was
not what was simulated) and its reachable point is added with its score, so the Parzen densities model only
policies that were simulated. (Telling a proposal outside the space the score of its reachable point, as a first
version did, made the whole box look as good as the best policy so far.) The start is told first, with its
measured score. optuna draws from a sampler seeded with the search's seed, so a run repeats from its seed;
resuming replays the recorded generations through ask/tell (a windowed run past its window: below).

With a `window`, TPE's cost stops growing with its history: each generation's Parzen densities are fitted on the
`window` most recent points and the WINDOW_BEST best ones only (a fresh optuna study given those points, its sampler
seeded from the search's seed and the generation), where without one optuna refits on every point so far. A
windowed generation depends on the points so far alone, so a windowed run's records keep its points (`Step.points`)
and a resume past the window rebuilds them without asking again, where a replay asks as often as the run did
(`benchmarks/tpe_resume.py` times the two).

The trace holds, per generation, the best policy so far and its score (TPE's incumbent), and the proposals'
scores, falls, shares kept and demands.

The learner's state is an ask/tell object (`Parzen`, as the Gaussian process's `TrustRegion` is); `tpe` runs it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import optuna

from quadlearn.learning.models import Model
from quadlearn.learning.search import Candidates, SearchLoop, SearchTrace, Step
from quadlearn.simulation.gait import FIELDS
from quadlearn.validation import positive_int

STARTUP = 10  # proposals drawn at random in the box before the Parzen model is used (optuna's default)
WINDOW_BEST = 25  # with a window, the best points kept beside the most recent ones


class Parzen:
    """TPE's state, ask/tell: optuna's study (fitted on every point so far, or with a `window` made afresh for each
    generation from the window's points), the points simulated and the incumbent. `ask` proposes a generation inside
    the reachable space of `search`, `tell` adds its points as evaluated, `held` is the incumbent with its score."""

    def __init__(self, search: SearchLoop, batch: int, seed: int, startup: int, window: int | None):
        self.search, self.batch, self.seed, self.startup, self.window = search, batch, seed, startup, window
        self.space = {name: optuna.distributions.FloatDistribution(lo, hi)
                      for name, lo, hi in zip(FIELDS, search.lower, search.upper)}
        self.study = self._new_study(seed)
        self.incumbent, self.best = search.start, -np.inf
        self.seen: list[tuple[np.ndarray, float]] = []  # every simulated point, for a window's fresh studies

    def _new_study(self, generation_seed: int):
        sampler = optuna.samplers.TPESampler(n_startup_trials=self.startup, multivariate=True, constant_liar=True,
                                             seed=generation_seed)
        return optuna.create_study(direction="maximize", sampler=sampler)

    def fits_a_window(self, points: int) -> bool:
        """Return whether the generation after `points` simulated points fits a fresh study on the window."""
        return self.window is not None and points > self.window + WINDOW_BEST

    def _windowed(self):
        """Return a fresh study given the window's points (the most recent and the best), seeded per generation."""
        scores = np.array([score for _, score in self.seen])
        keep = np.union1d(np.arange(max(len(self.seen) - self.window, 0), len(self.seen)),
                          np.argsort(scores)[-WINDOW_BEST:])
        fresh = self._new_study(int(np.random.default_rng([self.seed, len(self.seen)]).integers(2**31)))
        for k in keep:
            fresh.add_trial(optuna.trial.create_trial(params=dict(zip(FIELDS, self.seen[k][0].tolist())),
                                                      distributions=self.space, value=self.seen[k][1]))
        return fresh

    def ask(self) -> tuple[Candidates, list]:
        """Ask one generation: its candidates kept inside the space, and optuna's trials for them (`tell` closes
        them)."""
        if self.fits_a_window(len(self.seen)):
            self.study = self._windowed()
        asked: list = [None] * self.batch

        def draw(slots: np.ndarray) -> np.ndarray:
            for slot in slots:  # a proposal asked again replaces its slot's, which left the space: told as the
                if asked[slot] is not None:  # worst score so far, so that the densities move away from there
                    self.study.tell(asked[slot], min(score for _, score in self.seen))
                asked[slot] = self.study.ask(self.space)
            return np.array([[asked[slot].params[name] for name in FIELDS] for slot in slots])

        return self.search.draw_inside(self.incumbent, draw, self.batch), asked

    def add(self, policy: np.ndarray, score: float) -> None:
        """Tell optuna a simulated policy and its score."""
        self.study.add_trial(optuna.trial.create_trial(params=dict(zip(FIELDS, policy.tolist())),
                                                       distributions=self.space, value=float(score)))
        self.seen.append((np.asarray(policy, dtype=float), float(score)))
        if score > self.best:
            self.incumbent, self.best = policy, float(score)

    def tell(self, asked: list, candidates: np.ndarray, scores) -> None:
        """Close a generation's trials as failed (they were not what was simulated) and add its points as evaluated."""
        for trial, candidate, score in zip(asked, candidates, scores):
            self.study.tell(trial, state=optuna.trial.TrialState.FAIL)
            self.add(candidate, score)

    def held(self) -> tuple[np.ndarray, float]:
        """Return the incumbent, the best policy simulated so far, and its score."""
        return self.incumbent, self.best


def tpe(model: Model, start, trials: int, batch: int = 10, seed: int = 0, *, startup: int = STARTUP,
        window: int | None = None, epsilon=None, lower=None, upper=None, redraws: int = 0,
        resume: list[dict] | None = None, on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of TPE from `start` with a budget of `trials` evaluations, `batch` per generation (the
    Parzen densities fitted on every point so far, or with a `window` on the most recent and the best)."""
    trials, batch, startup = positive_int("trials", trials), positive_int("batch", batch), positive_int("startup", startup)
    window = None if window is None else positive_int("window", window)
    if trials < batch:
        raise ValueError(f"trials = {trials} is less than one generation of batch = {batch}")
    search = SearchLoop(model, start, trials // batch, batch, seed, epsilon, lower, upper, redraws)
    trace = SearchTrace("tpe", search.settings(startup=startup, seed=seed, **({"window": window} if window else {})))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    parzen = Parzen(search, batch, seed, startup, window)

    def begin() -> Step:
        start = search.score_start()
        parzen.add(search.start, start.score)
        return start

    def step(policy: np.ndarray, score: float) -> Step:
        candidates, asked = parzen.ask()
        evaluation = search.evaluate(candidates.policies)
        search.note_perturbations(trace, candidates, evaluation)
        parzen.tell(asked, candidates.policies, evaluation.scores)
        return Step(*parzen.held(), evaluation.new_trials, evaluation.memo_hits,
                    points=None if window is None else candidates.policies.tolist())

    if resume:
        parzen.add(search.start, resume[0]["entry"]["scores"])
        recorded = [(record.get("points"), record["entry"]["perturbation_scores"]) for record in resume[1:]]
        if all(points is not None for points, _ in recorded) and parzen.fits_a_window(
                1 + sum(len(scores) for _, scores in recorded)):
            for points, scores in recorded:  # the next generation is windowed: its study is made of these points
                for point, score in zip(points, scores):
                    parzen.add(np.array(point, dtype=float), score)
        else:  # replay: the same asks and scores rebuild the study exactly
            for _, scores in recorded:
                candidates, asked = parzen.ask()
                parzen.tell(asked, candidates.policies, scores)
    return search.run(trace, begin, step, resume, on_iteration)
