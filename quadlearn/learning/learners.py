"""The registry of learners: a short name (as the thesis's chapter 5 abbreviates them) -> how to run it.

CMA-ES, TPE and the Gaussian process load pycma, optuna and scikit-learn (the package's "learners" extra) only
when they run. Every learner runs the
same way, `LEARNERS[name].run(model, search_config, seed, resume, on_iteration)`, and
returns a SearchTrace; a new learner is one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from quadlearn.learning.models import Model
from quadlearn.learning.search import SearchConfig, SearchTrace, hill_climbing, policy_gradient


@dataclass(frozen=True)
class Learner:
    """A learner's title (for tables and figures) and the function that runs it from a SearchConfig."""

    title: str
    run: Callable[[Model, SearchConfig, int, list[dict] | None, Callable | None], SearchTrace]


def _hill_climbing(greedy: bool) -> Callable:
    def run(model: Model, search: SearchConfig, seed: int, resume=None, on_iteration=None) -> SearchTrace:
        return hill_climbing(model, search.start, search.iterations, search.perturbations, greedy, seed,
                             epsilon=search.epsilon, lower=search.lower, upper=search.upper, redraws=search.redraws,
                             resume=resume, on_iteration=on_iteration)
    return run


def _policy_gradient(greedy: bool) -> Callable:
    def run(model: Model, search: SearchConfig, seed: int, resume=None, on_iteration=None) -> SearchTrace:
        return policy_gradient(model, search.start, search.iterations, search.perturbations, search.eta, greedy,
                               search.repeats, seed, epsilon=search.epsilon, lower=search.lower, upper=search.upper,
                               redraws=search.redraws, resume=resume, on_iteration=on_iteration)
    return run


def _cma_es(noise_handling: bool) -> Callable:
    def run(model: Model, search: SearchConfig, seed: int, resume=None, on_iteration=None) -> SearchTrace:
        """CMA-ES for `iterations` generations of `perturbations` trials, hill climbing's budget: with noise
        handling, REEVALUATIONS of each generation's trials are re-evaluations, so its population is smaller."""
        from quadlearn.learning.cma import REEVALUATIONS, cma_es  # pycma: the "learners" extra

        popsize = search.perturbations - (REEVALUATIONS if noise_handling else 0)
        if popsize < 2:
            raise ValueError(f"perturbations = {search.perturbations} leaves a population of {popsize}; CMA-ES needs "
                             f"2 or more{f' beside its {REEVALUATIONS} re-evaluations' if noise_handling else ''}")
        return cma_es(model, search.start, search.iterations * search.perturbations, popsize, seed,
                      noise_handling=noise_handling, epsilon=search.epsilon, lower=search.lower, upper=search.upper,
                      redraws=search.redraws, resume=resume, on_iteration=on_iteration)
    return run


def _tpe(model: Model, search: SearchConfig, seed: int, resume=None, on_iteration=None) -> SearchTrace:
    """TPE with `perturbations` proposals per generation for `iterations` generations: hill climbing's trials."""
    from quadlearn.learning.tpe import tpe  # optuna: the "learners" extra

    return tpe(model, search.start, search.iterations * search.perturbations, search.perturbations, seed,
               window=search.tpe_window, epsilon=search.epsilon, lower=search.lower, upper=search.upper,
               redraws=search.redraws, resume=resume, on_iteration=on_iteration)


def _gp(model: Model, search: SearchConfig, seed: int, resume=None, on_iteration=None) -> SearchTrace:
    """The Gaussian-process learner with `perturbations` proposals per generation for `iterations` generations."""
    from quadlearn.learning.gp import gp_turbo  # scikit-learn: the "learners" extra

    return gp_turbo(model, search.start, search.iterations * search.perturbations, search.perturbations, seed,
                    epsilon=search.epsilon, lower=search.lower, upper=search.upper, redraws=search.redraws,
                    resume=resume, on_iteration=on_iteration)


LEARNERS = {
    "HC1": Learner("Hill Climbing 1", _hill_climbing(greedy=False)),
    "HC2": Learner("Hill Climbing 2", _hill_climbing(greedy=True)),
    "PG1": Learner("Policy Gradient 1", _policy_gradient(greedy=False)),
    "PG2": Learner("Policy Gradient 2", _policy_gradient(greedy=True)),
    "CMA": Learner("CMA-ES", _cma_es(noise_handling=False)),
    "CMA-NH": Learner("CMA-ES with noise handling", _cma_es(noise_handling=True)),
    "TPE": Learner("Tree-structured Parzen estimator", _tpe),
    "GP": Learner("Gaussian process (TuRBO)", _gp),
}
THESIS_LEARNERS = ("HC1", "HC2", "PG1", "PG2")  # chapter 5's four


def learner(name: str) -> Learner:
    """Return the registry's entry for `name`, or raise ValueError naming the learners there are."""
    if name not in LEARNERS:
        raise ValueError(f"unknown learner {name!r}; the learners are {list(LEARNERS)}")
    return LEARNERS[name]
