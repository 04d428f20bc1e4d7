"""The thesis's two simulation models (sections 3.1 and 5.2.2): both score policies by forward speed [mm/s].

`DeterministicModel` is the PEGASUS construction: m noise scenarios are drawn once from the seed and every
policy is scored on the same ones, so a policy's score is a fixed number (eq. 3.2) and can be kept in a memo
table: a policy is simulated once however often a search asks for it (dynamic programming on policies).
`NondeterministicModel` draws fresh noise for every trial from one seeded stream, so its scores vary from call
to call while a whole run is still repeatable from its seed. `FunctionModel` turns any function of a policy
batch into a Model, for analytic test problems.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from quadlearn.simulation.gait import FIELDS, as_array
from quadlearn.simulation.reach import Demands
from quadlearn.simulation.trial import Simulator, fresh_seeds
from quadlearn.validation import positive_int, setting

MODEL_KINDS = ("deterministic", "nondeterministic")


@dataclass(frozen=True)
class ModelConfig:
    """Which model scores the policies, and the deterministic model's number of scenarios m (eq. 3.2)."""

    kind: str = setting(
        "deterministic", "deterministic (fixed scenarios, memo table) or nondeterministic (fresh noise)")
    scenarios: int = setting(1, "m, the deterministic model's fixed noise scenarios per policy (eq. 3.2)")

    def __post_init__(self) -> None:
        if self.kind not in MODEL_KINDS:
            raise ValueError(f"unknown model {self.kind!r}; the models are {list(MODEL_KINDS)}")
        object.__setattr__(self, "scenarios", positive_int("scenarios", self.scenarios))


@runtime_checkable
class Model(Protocol):
    """Everything a search uses of a model: scores, the reachable space, the counters, the last falls and trials cut
    short, checkpoints."""

    trials_run: int  # ten-second simulations run (or function evaluations)
    cache_hits: int  # scores answered from a memo table instead
    last_falls: np.ndarray  # per policy of the last evaluate call: the fraction of its trials that fell
    last_cut_short: np.ndarray  # ... and the fraction the crawl limit ended (Outcome.cut_short; NaN: not known, a
    # memo-table row saved before it was recorded)

    def evaluate(self, policies) -> np.ndarray:
        """Return one score per policy (P, 6)."""

    def demands(self, policies: np.ndarray) -> Demands:
        """Return how far each policy (P, 6) asks beyond the reachable space (no simulation)."""

    def reachable(self, policies: np.ndarray) -> np.ndarray:
        """Return which policies (P, 6) lie in the reachable space (`demands(policies).reachable`, perhaps sooner)."""

    def checkpoint(self) -> dict:
        """Return what changed since the previous checkpoint, as JSON-able data."""

    def restore(self, checkpoints: Iterable[dict]) -> None:
        """Bring a new model to the state after these checkpoints (all of them, in order)."""


def make_model(sim: Simulator, config: ModelConfig, seed: int) -> Model:
    """Return the model that `config` names, on `sim`, seeded with `seed`."""
    if config.kind == "deterministic":
        return DeterministicModel(sim, seed=seed, scenarios=config.scenarios)
    return NondeterministicModel(sim, seed=seed)


class DeterministicModel:
    """Score = mean speed over `scenarios` fixed noise scenarios shared by all policies; memoised per policy."""

    def __init__(self, sim: Simulator, seed: int = 0, scenarios: int = ModelConfig.scenarios):
        scenarios = positive_int("scenarios", scenarios)
        self.sim, self.seed = sim, seed
        self.scenario_seeds = fresh_seeds(np.random.default_rng(seed), scenarios)
        # policy -> (score, fraction of its trials that fell, fraction cut short)
        self.table: dict[tuple[float, ...], tuple[float, float, float]] = {}
        self.trials_run = 0
        self.cache_hits = 0
        self.falls = 0  # simulated trials that fell
        self.last_falls = self.last_cut_short = np.zeros(0)
        self._checkpointed = 0  # memo-table rows already in a checkpoint

    def evaluate(self, policies) -> np.ndarray:
        """Return each policy's score [mm/s], simulating only the policies the memo table does not hold."""
        params = as_array(policies)
        keys = [tuple(row.tolist()) for row in params]
        new = list(dict.fromkeys(key for key in keys if key not in self.table))
        self.cache_hits += len(keys) - len(new)
        if new:
            m = len(self.scenario_seeds)
            outcome = self.sim.run(np.repeat(np.array(new), m, axis=0), np.tile(self.scenario_seeds, len(new)))
            scores = outcome.speed_mm_s.reshape(len(new), m).mean(axis=1)
            fell = outcome.fell.reshape(len(new), m).mean(axis=1)
            cut_short = outcome.cut_short.reshape(len(new), m).mean(axis=1)
            self.table.update(zip(new, zip(scores.tolist(), fell.tolist(), cut_short.tolist())))
            self.trials_run += len(new) * m
            self.falls += int(outcome.fell.sum())
        entries = np.array([self.table[key] for key in keys]).reshape(-1, 3)
        self.last_falls, self.last_cut_short = entries[:, 1], entries[:, 2]
        return entries[:, 0]

    def demands(self, policies: np.ndarray) -> Demands:
        """Return the simulator's reach and control demands of the policies."""
        return self.sim.demands(policies)

    def reachable(self, policies: np.ndarray) -> np.ndarray:
        """Return which policies the simulator finds reachable."""
        return self.sim.reachable(policies)

    def checkpoint(self) -> dict:
        """Return the memo-table rows added since the previous checkpoint, and the counters."""
        rows = [[list(key), *entry] for key, entry in list(self.table.items())[self._checkpointed:]]
        self._checkpointed = len(self.table)
        return {"table": rows, "trials_run": self.trials_run, "cache_hits": self.cache_hits, "falls": self.falls}

    def restore(self, checkpoints: Iterable[dict]) -> None:
        """Rebuild the memo table and counters from every checkpoint since the model was made."""
        for state in checkpoints:  # a row saved before the cut-short share was recorded has none (NaN)
            self.table.update((tuple(key), (score, fell, *(cut_short or [np.nan])))
                              for key, score, fell, *cut_short in state["table"])
            self.trials_run, self.cache_hits, self.falls = state["trials_run"], state["cache_hits"], state["falls"]
        self._checkpointed = len(self.table)


class NondeterministicModel:
    """Score = speed of one trial with fresh noise, drawn from a stream seeded once (repeatable per run)."""

    def __init__(self, sim: Simulator, seed: int = 0):
        self.sim, self.seed = sim, seed
        self.rng = np.random.default_rng(seed)
        self.trials_run = 0
        self.cache_hits = 0  # always 0: nothing is remembered
        self.falls = 0
        self.last_falls = self.last_cut_short = np.zeros(0)

    def evaluate(self, policies) -> np.ndarray:
        """Return one noisy score [mm/s] per policy, each from its own fresh noise."""
        params = as_array(policies)
        outcome = self.sim.run(params, fresh_seeds(self.rng, len(params)))
        self.trials_run += len(params)
        self.falls += int(outcome.fell.sum())
        self.last_falls, self.last_cut_short = outcome.fell.astype(float), outcome.cut_short.astype(float)
        return outcome.speed_mm_s

    def demands(self, policies: np.ndarray) -> Demands:
        """Return the simulator's reach and control demands of the policies."""
        return self.sim.demands(policies)

    def reachable(self, policies: np.ndarray) -> np.ndarray:
        """Return which policies the simulator finds reachable."""
        return self.sim.reachable(policies)

    def checkpoint(self) -> dict:
        """Return the noise stream's position and the counters."""
        return {"rng": self.rng.bit_generator.state, "trials_run": self.trials_run, "falls": self.falls}

    def restore(self, checkpoints: Iterable[dict]) -> None:
        """Continue the noise stream from the last checkpoint."""
        for state in checkpoints:
            self.rng.bit_generator.state = state["rng"]
            self.trials_run, self.falls = state["trials_run"], state["falls"]


class FunctionModel:
    """A Model made of a function that scores a policy batch (P, 6) -> (P,): for analytic test problems.

    The function must be deterministic for checkpoints to resume exactly; nothing falls. `demands` gives the
    problem's own reachable space (default: every policy is reachable).
    """

    def __init__(self, function: Callable[[np.ndarray], np.ndarray],
                 demands: Callable[[np.ndarray], Demands] | None = None):
        self.function = function
        self._demands = demands
        self.trials_run = 0
        self.cache_hits = 0
        self.last_falls = self.last_cut_short = np.zeros(0)

    def evaluate(self, policies) -> np.ndarray:
        """Return the function's scores of the policies."""
        params = np.asarray(policies, dtype=float).reshape(-1, len(FIELDS))
        self.trials_run += len(params)
        self.last_falls = self.last_cut_short = np.zeros(len(params))
        return np.asarray(self.function(params), dtype=float)

    def demands(self, policies: np.ndarray) -> Demands:
        """Return the problem's demands of the policies (none without a `demands` function)."""
        policies = np.asarray(policies, dtype=float).reshape(-1, len(FIELDS))
        return Demands.none(len(policies)) if self._demands is None else self._demands(policies)

    def reachable(self, policies: np.ndarray) -> np.ndarray:
        """Return which policies lie in the problem's reachable space."""
        return self.demands(policies).reachable

    def checkpoint(self) -> dict:
        """Return the evaluation count."""
        return {"trials_run": self.trials_run}

    def restore(self, checkpoints: Iterable[dict]) -> None:
        """Restore the evaluation count."""
        for state in checkpoints:
            self.trials_run = state["trials_run"]
