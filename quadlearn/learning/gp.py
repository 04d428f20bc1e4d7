"""A Gaussian-process learner for a robot's budget: TuRBO-1 (Eriksson et al. 2019, trust-region Bayesian
optimization) on scikit-learn's Gaussian process, beside hill climbing, policy gradient, CMA-ES and TPE.

The scores are modelled by a Gaussian process in the box scaled to the unit cube (a constant times an ARD Matern
5/2 kernel plus a white-noise kernel, so noisy scores are modelled as noisy; its hyperparameters fitted by
maximum likelihood every REFIT generations, starting from the last fit). Proposals come from a trust region: a box around the incumbent (the observed
policy with the highest posterior mean, not the luckiest score), its side `length` shaped by the kernel's
length-scales. Each generation draws CANDIDATES points in it and takes `batch` of them by Thompson sampling (each
proposal is the best point of one joint posterior sample), keeps each inside the reachable space by the rule of
every search (with `redraws`, each sample takes its best candidate inside the reachable space; one with none
inside, or every one without redraws, is moved back toward the incumbent, `SearchLoop.keep_inside`) and
evaluates the whole batch in one `evaluate` call (one rollout batch). After SUCCESSES generations that improve on the incumbent the region doubles,
after one that does not it halves, and below MIN_LENGTH it restarts at its first size around the incumbent.

Its own cost stays below a trial's: the model is fitted on the WINDOW most recent points and the best ones, on
one BLAS thread (matrices of a hundred points gain nothing from more, and a second thread fights the rollout's
for the cores; `figures/learners_cost_per_proposal.md` measures it). A run repeats from its seed (numpy and
scikit-learn draw from it), and resuming replays the recorded generations' scores, which rebuilds the same model and region.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from threadpoolctl import threadpool_limits

from quadlearn.learning.models import Model
from quadlearn.learning.search import Candidates, SearchLoop, SearchTrace, Step
from quadlearn.validation import positive_int

CANDIDATES = 256  # points drawn in the trust region per generation, among which Thompson sampling chooses
WINDOW = 96  # the model sees the most recent WINDOW points and the BEST_KEPT best ones
BEST_KEPT = 32
LENGTH, MIN_LENGTH, MAX_LENGTH = 0.8, 0.5**5, 1.6  # trust-region side in the unit cube (TuRBO's defaults, fewer halvings)
SUCCESSES = 3  # improving generations in a row that double the region
STARTUP = 10  # random points in the first region before the model is used
CHECKED = 16  # candidates per posterior sample whose reach is checked at a time (with redraws)
REFIT = 5  # the kernel's hyperparameters are fitted every REFIT generations (from the last ones), else kept


class TrustRegion:
    """TuRBO-1's state, ask/tell: the points and scores seen, the Gaussian process on them, the trust region around
    the incumbent. `ask` proposes a batch inside the reachable space of `search`, `tell` takes their scores and moves
    the region, `held` is the incumbent with its observed score."""

    def __init__(self, search: SearchLoop, batch: int, seed: int):
        self.search, self.batch = search, batch
        self.low, self.span = search.lower, search.upper - search.lower
        self.x: list[np.ndarray] = []
        self.y: list[float] = []
        self.length, self.successes, self.best, self.incumbent = LENGTH, 0, -np.inf, search.start
        self.kernel, self.fits = None, 0
        self.rng = np.random.default_rng([seed, 1])  # its own stream: SearchLoop's draws nothing for this learner

    def ask(self) -> Candidates:
        """Propose one batch inside the trust region (random points until the model has STARTUP of them), on one
        BLAS thread."""
        with threadpool_limits(1):
            centre = self._unit(self.incumbent)[0]
            if len(self.y) < STARTUP:
                weights, gp = np.ones(len(centre)), None
            else:
                gp, seen = self._fitted()
                scales = gp.kernel_.k1.k2.length_scale
                weights = scales / np.exp(np.mean(np.log(scales)))
                self.incumbent = seen[int(np.argmax(gp.predict(self._unit(seen))))]  # among the points it was fitted on
                centre = self._unit(self.incumbent)[0]
            half = np.clip(weights * self.length / 2, 0, 0.5)
            lo, hi = np.clip(centre - half, 0, 1), np.clip(centre + half, 0, 1)
            points = lo + (hi - lo) * self.rng.random((CANDIDATES, len(centre)))
            samples = None if gp is None else _thompson(gp, points, self.batch, self.rng)
            chosen = self._choose(self.low + points * self.span, samples)
            return self.search.keep_inside(self.incumbent, self.low + points[chosen] * self.span)

    def tell(self, policies: np.ndarray, scores) -> None:
        """Add evaluated policies and their scores; double the region after SUCCESSES improving generations, halve it
        after one that does not (restarting it below MIN_LENGTH)."""
        scores = np.asarray(scores, dtype=float)
        improved = len(scores) and scores.max() > self.best + 1e-3 * abs(self.best)
        self.x += [p for p in policies]
        self.y += scores.tolist()
        if len(self.y) > len(scores) and len(self.y) > STARTUP:  # not the start, not the random points
            self.successes = self.successes + 1 if improved else 0
            if self.successes >= SUCCESSES:
                self.length, self.successes = min(2 * self.length, MAX_LENGTH), 0
            elif not improved:
                self.length /= 2
                if self.length < MIN_LENGTH:
                    self.length = LENGTH  # restart around the incumbent
        if len(scores) and scores.max() > self.best:
            self.best = float(scores.max())
            if len(self.y) <= STARTUP:
                self.incumbent = policies[int(np.argmax(scores))]

    def held(self) -> tuple[np.ndarray, float]:
        """Return the incumbent and its score as observed (the policy the model believes best, not the luckiest)."""
        x = np.array(self.x)
        k = int(np.flatnonzero((x == self.incumbent).all(axis=1))[0])
        return x[k], self.y[k]

    def _unit(self, policies: np.ndarray) -> np.ndarray:
        return (np.atleast_2d(policies) - self.low) / self.span

    def _fitted(self) -> tuple[GaussianProcessRegressor, np.ndarray]:
        """Return the model fitted on the recent and the best points, and those points."""
        x, y = np.array(self.x), np.array(self.y)
        keep = np.union1d(np.arange(max(len(y) - WINDOW, 0), len(y)), np.argsort(y)[-BEST_KEPT:])
        kernel = self.kernel or (ConstantKernel(1.0, (1e-3, 1e3)) * Matern(np.full(x.shape[1], 0.5), (1e-2, 1e2),
                                                                           nu=2.5) + WhiteKernel(1e-2, (1e-6, 1.0)))
        refit = self.fits % REFIT == 0
        gp = GaussianProcessRegressor(kernel, normalize_y=True, optimizer="fmin_l_bfgs_b" if refit else None)
        self.fits += 1
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)  # a flat likelihood is expected early on
            gp.fit(self._unit(x[keep]), y[keep])
        self.kernel = gp.kernel_
        return gp, x[keep]

    def _choose(self, policies: np.ndarray, samples: np.ndarray | None) -> np.ndarray:
        """Return the indices of the batch among the candidate `policies`: per posterior sample (a column of
        `samples`; None: the random points in the order drawn) its best. With `redraws` > 0 (the candidates then
        stand in for redrawn proposals) that is its best inside the reachable space not taken by an earlier sample
        (its best not taken, if none is inside; `keep_inside` moves it back)."""
        if not self.search.redraws:
            return np.arange(self.batch) if samples is None else np.argmax(samples, axis=0)
        order = (np.tile(np.arange(len(policies))[:, None], (1, self.batch)) if samples is None
                 else np.argsort(-samples, axis=0))
        inside = np.zeros(len(policies), dtype=bool)
        checked = np.zeros(len(policies), dtype=bool)
        for depth in range(CHECKED, len(policies) + CHECKED, CHECKED):  # reach is checked CHECKED ranks at a time
            ask = np.unique(order[:depth])
            ask = ask[~checked[ask]]
            inside[ask], checked[ask] = self.search.inside(policies[ask]), True
            taken, settled = _picks(order, inside, checked)
            if settled:
                return taken
        return taken


def gp_turbo(model: Model, start, trials: int, batch: int = 10, seed: int = 0, *, epsilon=None, lower=None,
             upper=None, redraws: int = 0, resume: list[dict] | None = None,
             on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of the Gaussian-process learner from `start` with `trials` evaluations, `batch` per
    generation."""
    trials, batch = positive_int("trials", trials), positive_int("batch", batch)
    if trials < batch:
        raise ValueError(f"trials = {trials} is less than one generation of batch = {batch}")
    search = SearchLoop(model, start, trials // batch, batch, seed, epsilon, lower, upper, redraws)
    trace = SearchTrace("gp_turbo", search.settings(seed=seed))
    region = TrustRegion(search, batch, seed)

    def begin() -> Step:
        step = search.score_start()
        region.tell(search.start[None], [step.score])
        return step

    def step(policy: np.ndarray, score: float) -> Step:
        candidates = region.ask()
        evaluation = search.evaluate(candidates.policies)
        search.note_perturbations(trace, candidates, evaluation)
        region.tell(candidates.policies, evaluation.scores)
        return Step(*region.held(), evaluation.new_trials, evaluation.memo_hits)

    if resume:  # replay: the same proposals and scores rebuild the model and the region exactly
        region.tell(search.start[None], [resume[0]["entry"]["scores"]])
        for record in resume[1:]:
            region.tell(region.ask().policies, record["entry"]["perturbation_scores"])
    return search.run(trace, begin, step, resume, on_iteration)


def _picks(order: np.ndarray, inside: np.ndarray, checked: np.ndarray) -> tuple[np.ndarray, bool]:
    """Return each column's first candidate inside, not taken by an earlier column (its first not taken, if none
    is), and whether every choice is settled (no unchecked candidate ranked before it)."""
    taken: list[int] = []
    settled = True
    for column in order.T:
        free = [k for k in column if k not in taken]
        first = next((n for n, k in enumerate(free) if not checked[k] or inside[k]), None)
        if first is not None and not checked[free[first]]:
            settled = False
        taken.append(free[first] if first is not None and inside[free[first]] else free[0])
    return np.array(taken), settled


def _thompson(gp: GaussianProcessRegressor, points: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """Return `count` draws (points, count) of the model's joint posterior at `points` (Cholesky, with jitter)."""
    mean, cov = gp.predict(points, return_cov=True)
    jitter = 1e-9 * max(float(np.mean(np.diag(cov))), 1e-12)
    for _ in range(6):
        try:
            factor = np.linalg.cholesky(cov + jitter * np.eye(len(points)))
            break
        except np.linalg.LinAlgError:
            jitter *= 100
    else:
        factor = np.diag(np.sqrt(np.maximum(np.diag(cov), 0)))  # independent draws where the joint one fails
    return mean[:, None] + factor @ rng.standard_normal((len(points), count))
