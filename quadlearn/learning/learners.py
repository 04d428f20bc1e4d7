"""The registry of learners: a short name (as the thesis's chapter 5 abbreviates them) -> how to run it.

CMA-ES, TPE and the Gaussian process load pycma, optuna and scikit-learn (the package's "learners" extra) only
when they run. Every learner runs the same way, `LEARNERS[name].run(model, search_config, seed, resume,
on_iteration)`, returns a SearchTrace, and declares the trials one of its iterations simulates
(`Learner.trials_per_iteration`). A new learner is one entry here (`register`); a study runs the learners it names.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from quadlearn.learning.models import Model
from quadlearn.learning.search import SearchConfig, SearchTrace, hill_climbing, policy_gradient


def best_held(trace: SearchTrace, model: Model, upto: int) -> tuple[int, np.ndarray]:
    """Return a run's best held policy within its first `upto` iterations (the first at its highest held score, the
    thesis's optimum) and its iteration."""
    best = int(np.nanargmax(trace.scores[:upto + 1]))
    return best, np.array(trace.policies[best], dtype=float)


def incumbent(trace: SearchTrace, model: Model, upto: int) -> tuple[int, np.ndarray]:
    """Return the Gaussian process's incumbent after iteration `upto`, the evaluated policy of highest posterior mean
    (not the luckiest score): the one it chose from the points of iterations 0..upto when it began the next (the
    policy held there), or after its last the one it held there (chosen before that iteration's points). With a
    batch of gp.STARTUP proposals or more (every study's 10) its first fit follows the start's batch; a smaller
    batch's incumbent during the startup is the best score of the batch it holds."""
    chosen = min(upto + 1, trace.iterations)
    return chosen, np.array(trace.policies[chosen], dtype=float)


@dataclass(frozen=True)
class Learner:
    """A learner's title (for tables and figures), the function that runs it from a SearchConfig, the trials one of
    its iterations simulates under a SearchConfig (its proposals and their repeats; a proposal left out because it
    stays outside the space costs none) and the policy a run of it reports."""

    title: str
    run: Callable[[Model, SearchConfig, int, list[dict] | None, Callable | None], SearchTrace]
    trials_per_iteration: Callable[[SearchConfig], int] = lambda search: search.perturbations
    # The policy a run reports after its first `upto` iterations, and the iteration it is reported at: the one its
    # method prescribes for a noisy objective (`best_held`, the GP's `incumbent`, CMA-ES's distribution mean), given the
    # model whose reachable space it searched (definitions.LEARNER_OPTIMA).
    reports: Callable[[SearchTrace, Model, int], tuple[int, np.ndarray]] = best_held


def _distribution_mean(trace: SearchTrace, model: Model, upto: int) -> tuple[int, np.ndarray]:
    """Return CMA-ES's distribution mean after `upto` generations (`cma.distribution_mean`) at that iteration."""
    from quadlearn.learning.cma import distribution_mean  # pycma: the "learners" extra

    return upto, distribution_mean(trace, model, upto)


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


def _repeated(search: SearchConfig) -> int:
    """Policy Gradient 1's trials an iteration: every perturbation `repeats` times (the stepped policy's score is a
    measurement outside the budget)."""
    return search.perturbations * search.repeats


def _repeated_and_stepped(search: SearchConfig) -> int:
    """Policy Gradient 2's trials an iteration: every perturbation `repeats` times, and the stepped policy too."""
    return (search.perturbations + 1) * search.repeats


_REGISTRY: dict[str, Learner] = {}
LEARNERS = MappingProxyType(_REGISTRY)  # name -> Learner, in the order they were registered


def register(name: str, entry: Learner) -> Learner:
    """Add a learner to LEARNERS under `name` (each name once) and return it."""
    if name in _REGISTRY:
        raise ValueError(f"a learner named {name!r} is registered already")
    _REGISTRY[name] = entry
    return entry


register("HC1", Learner("Hill Climbing 1", _hill_climbing(greedy=False)))
register("HC2", Learner("Hill Climbing 2", _hill_climbing(greedy=True)))
register("PG1", Learner("Policy Gradient 1", _policy_gradient(greedy=False), _repeated))
register("PG2", Learner("Policy Gradient 2", _policy_gradient(greedy=True), _repeated_and_stepped))
register("CMA", Learner("CMA-ES", _cma_es(noise_handling=False), reports=_distribution_mean))
register("CMA-NH", Learner("CMA-ES with noise handling", _cma_es(noise_handling=True), reports=_distribution_mean))
register("TPE", Learner("Tree-structured Parzen estimator", _tpe))
register("GP", Learner("Gaussian process (TuRBO)", _gp, reports=incumbent))
THESIS_LEARNERS = ("HC1", "HC2", "PG1", "PG2")  # chapter 5's four


def learner(name: str) -> Learner:
    """Return the registry's entry for `name`, or raise ValueError naming the learners there are."""
    if name not in LEARNERS:
        raise ValueError(f"unknown learner {name!r}; the learners are {list(LEARNERS)}")
    return LEARNERS[name]
