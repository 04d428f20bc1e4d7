"""CMA-ES through pycma's ask/tell interface, as a policy search beside hill climbing and policy gradient.

Coordinates are in epsilon units (x / epsilon, our Table 4.1), so the initial step `sigma0` is a number of
epsilons in every parameter, and pycma's bound handling keeps every candidate inside the box. Each candidate
then keeps to the reachable space by the rule of every search (`SearchLoop.draw_inside`): drawn again from pycma's
distribution where it leaves the space (`redraws` times at most), else moved back toward the policy the search
holds; pycma is told the candidates as evaluated. One generation is
one `evaluate` call, so a whole population is simulated in one rollout batch. pycma draws its samples through a
seeded `numpy.random.Generator` of our own (its `randn` option), so a run repeats from its seed and runs
thread-safe beside others; resuming replays the recorded generations' scores through ask/tell, which rebuilds
pycma's state exactly without storing it.

With `noise_handling` (for the nondeterministic model) pycma's uncertainty handling runs beside it (Hansen et
al. 2009, `cma.NoiseHandler`): each generation re-evaluates its first REEVALUATIONS candidates (random draws, as in
the paper) in the same `evaluate` call, measures how far the re-evaluation moves their ranks, and when noise
dominates the ranking multiplies the step size by 1 + 2 / (N + 10), so the search steps where differences stand
out of the noise. The re-evaluations come out of the same trial budget, so a generation
costs popsize + REEVALUATIONS trials; pycma is told the first evaluations (its rule), and the re-evaluations'
scores follow the candidates' in the trace.

The trace keeps, per generation, the best candidate as the policy held and its score (as hill climbing holds its
best perturbation), the candidates' scores and falls.

The learner's state is an ask/tell object (`Evolution`, as the Gaussian process's `TrustRegion` is); `cma_es` runs it.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise

import cma
import numpy as np

from quadlearn.learning.models import Model
from quadlearn.learning.search import Candidates, SearchLoop, SearchTrace, Step
from quadlearn.simulation.gait import FIELDS
from quadlearn.validation import number, positive_int

SIGMA0 = 2.0  # the initial step, in epsilons of every parameter
REEVALUATIONS = 2  # candidates re-evaluated per generation by the noise handling (pycma's 2 + popsize / 20, whole)


class _Normal:
    """pycma's `randn(*shape)` drawn from a seeded Generator (picklable, unlike a lambda)."""

    def __init__(self, seed: int):
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


def default_popsize(dimensions: int) -> int:
    """Return pycma's default population size, 4 + floor(3 ln n)."""
    return 4 + int(3 * np.log(dimensions))


class Evolution:
    """CMA-ES's state, ask/tell: pycma's strategy in epsilon units and, with `noise_handling`, its uncertainty
    handling. `ask` proposes a generation inside the reachable space of `search` (with the candidates re-evaluated
    after it), `tell` takes their scores and moves the distribution."""

    def __init__(self, search: SearchLoop, popsize: int, seed: int, sigma0: float, noise_handling: bool):
        self.search, self.popsize, self.sigma0, self.noise_handling = search, popsize, sigma0, noise_handling
        self.es = cma.CMAEvolutionStrategy(search.start / search.epsilon, sigma0, {
            "popsize": popsize, "bounds": [list(search.lower / search.epsilon), list(search.upper / search.epsilon)],
            "randn": _Normal(seed), "seed": seed + 1,  # pycma seeds numpy's global stream; we draw from randn
            "verbose": -9, "maxfevals": np.inf, "tolfun": 0, "tolx": 0,
            "tolstagnation": np.inf, "tolflatfitness": np.inf})
        self.noise = cma.NoiseHandler(len(FIELDS), maxevals=1, reevals=REEVALUATIONS, epsilon=0)  # one trial a score
        self.again = np.arange(REEVALUATIONS if noise_handling else 0)  # re-evaluated per generation

    def ask(self, held: np.ndarray) -> Candidates:
        """Return the next generation's candidates (popsize, 6) in parameter units, inside the space (one that
        leaves it drawn again from pycma's distribution, `redraws` times at most)."""
        es, epsilon = self.es, self.search.epsilon
        draw = lambda slots: np.array(es.ask() if len(slots) == self.popsize else es.ask(len(slots))) * epsilon
        return self.search.draw_inside(held, draw, self.popsize)

    def evaluated(self, candidates: Candidates) -> Candidates:
        """Return what a generation evaluates: every candidate, then the re-evaluated ones again."""
        return candidates[np.r_[:self.popsize, self.again]]

    def replay(self, records: list[dict]) -> None:
        """Replay a run's recorded generations: the same draws and scores rebuild pycma's state exactly."""
        for held, record in pairwise(records):
            self.tell(self.ask(np.array(held["entry"]["policies"])).policies, record["entry"]["perturbation_scores"])

    def tell(self, candidates: np.ndarray, scores) -> None:
        """Tell pycma the candidates' scores; with noise handling, widen its step as their re-scores say."""
        self.es.tell(list(candidates / self.search.epsilon), [-s for s in scores[:self.popsize]])  # pycma minimises
        if self.noise_handling:
            first = [-s for s in scores[:self.popsize]]
            self.noise.fit, self.noise.fitre, self.noise.idx = first, list(first), self.again
            for i, score in zip(self.again, scores[self.popsize:]):
                self.noise.fitre[i] = -score
            self.noise.update_measure()  # pycma's measure of how far the re-scores moved the ranks
            self.es.sigma *= self.noise.treat()


def cma_es(model: Model, start, trials: int, popsize: int | None = None, seed: int = 0, *, sigma0: float = SIGMA0,
           noise_handling: bool = False, epsilon=None, lower=None, upper=None, redraws: int = 0,
           resume: list[dict] | None = None, on_iteration: Callable | None = None) -> SearchTrace:
    """Return the trace of CMA-ES from `start` with a budget of `trials` evaluations: trials // popsize
    generations, or trials // (popsize + REEVALUATIONS) with `noise_handling`."""
    search, evolution = _begin(model, start, trials, popsize, seed, sigma0, noise_handling, epsilon, lower, upper,
                               redraws)
    popsize = evolution.popsize
    trace = SearchTrace("cma_es", search.settings(sigma0=evolution.sigma0, seed=seed, noise_handling=noise_handling))

    def step(policy: np.ndarray, score: float) -> Step:
        candidates = evolution.ask(policy)
        evaluated = evolution.evaluated(candidates)
        evaluation = search.evaluate(evaluated.policies)
        search.note_perturbations(trace, evaluated, evaluation)
        evolution.tell(candidates.policies, evaluation.scores)
        best = int(np.argmax(evaluation.scores[:popsize]))
        return Step(candidates.policies[best], evaluation.scores[best], evaluation.new_trials, evaluation.memo_hits)

    if resume:
        evolution.replay(resume)
    return search.run(trace, search.score_start, step, resume, on_iteration)


def distribution_mean(trace: SearchTrace, model: Model, generations: int | None = None) -> np.ndarray:
    """Return the mean of CMA-ES's distribution after a run's first `generations` generations (default: all), in
    parameter units (6,): the policy the method reports for a noisy objective. It is rebuilt from the run's trace
    (its settings, start, held policies and candidates' scores) as a resumed run rebuilds its state, taken into the
    box as pycma takes it (its `result.xfavorite`) and then, as every proposal is kept inside the space, moved back
    toward the policy held then as far as it asks beyond the legs' reach (`SearchLoop.keep_inside`); `model` gives
    the reachable space the run drew in (its `demands`)."""
    if trace.algorithm != "cma_es":
        raise ValueError(f"a distribution's mean is CMA-ES's; this trace is of {trace.algorithm!r}")
    generations = trace.iterations if generations is None else generations
    if not 0 <= generations <= trace.iterations:
        raise ValueError(f"generations = {generations} is not one of the trace's 0..{trace.iterations}")
    settings = trace.settings
    popsize, noise_handling = settings["perturbations"], settings["noise_handling"]
    generation = popsize + (REEVALUATIONS if noise_handling else 0)
    search, evolution = _begin(model, trace.policies[0], generation * max(generations, 1), popsize, settings["seed"],
                               settings["sigma0"], noise_handling, settings["epsilon"], settings["lower"],
                               settings["upper"], settings.get("redraws", 0))
    evolution.replay([{"entry": trace.entry(i)} for i in range(generations + 1)])
    es = evolution.es
    mean = np.asarray(es.gp.pheno(es.mean, into_bounds=es.boundary_handler.repair)) * search.epsilon
    return search.keep_inside(np.asarray(trace.policies[generations], dtype=float), mean).policies[0]


def _begin(model: Model, start, trials: int, popsize: int | None, seed: int, sigma0: float, noise_handling: bool,
           epsilon, lower, upper, redraws: int) -> tuple[SearchLoop, Evolution]:
    """Return the search loop and the distribution a CMA-ES run starts from, its arguments checked."""
    trials = positive_int("trials", trials)
    popsize = default_popsize(len(FIELDS)) if popsize is None else positive_int("popsize", popsize)
    if popsize < 2:
        raise ValueError(f"popsize must be at least 2 (CMA-ES ranks its candidates), got {popsize}")
    generation = popsize + (REEVALUATIONS if noise_handling else 0)  # trials per generation
    if trials < generation:
        raise ValueError(f"trials = {trials} is less than one generation of {generation} trials (popsize = {popsize}"
                         f"{f' + {REEVALUATIONS} re-evaluations' if noise_handling else ''})")
    sigma0 = number("sigma0", sigma0, 0.0, above=True, meaning="a positive number of epsilons")
    search = SearchLoop(model, start, trials // generation, popsize, seed, epsilon, lower, upper, redraws)
    return search, Evolution(search, popsize, seed, sigma0, noise_handling)
