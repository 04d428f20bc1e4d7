"""The thesis's two simulation models (sections 3.1 and 5.2.2): both score policies by forward speed [mm/s].

`DeterministicModel` is the PEGASUS construction: m noise scenarios are drawn once from the seed and every
policy is scored on the same ones, so a policy's score is a fixed number (eq. 3.2) and can be kept in a memo
table: a policy is simulated once however often a search asks for it (dynamic programming on policies).
`NondeterministicModel` draws fresh noise for every trial from one seeded stream, so its scores vary from call
to call while a whole run is still repeatable from its seed.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from quadlearn.simulation.gait import as_array
from quadlearn.simulation.trial import Simulator

_SEED_BOUND = 2**63  # trial seeds are drawn from [0, 2**63)


class Model(Protocol):
    """Anything that scores a batch of policies (P, 6) with one number each; the optimizers need only this."""

    def evaluate(self, policies) -> np.ndarray: ...


class DeterministicModel:
    """Score = mean speed over `scenarios` fixed noise scenarios shared by all policies; memoised per policy."""

    def __init__(self, sim: Simulator, seed: int = 0, scenarios: int = 1):
        if isinstance(scenarios, bool) or not isinstance(scenarios, (int, np.integer)) or scenarios < 1:
            raise ValueError(f"scenarios must be a positive integer, got {scenarios!r}")
        self.sim, self.seed = sim, seed
        self.scenario_seeds = np.random.default_rng(seed).integers(0, _SEED_BOUND, size=int(scenarios))
        self.table: dict[tuple[float, ...], tuple[float, float]] = {}  # policy -> (score, fraction that fell)
        self.trials_run = 0  # ten-second simulations run
        self.cache_hits = 0  # policy scores answered from the memo table
        self.falls = 0  # simulated trials that fell
        self.last_falls = np.zeros(0)  # per policy of the last evaluate call: the fraction of its trials that fell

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
            self.table.update(zip(new, zip(scores.tolist(), fell.tolist())))
            self.trials_run += len(new) * m
            self.falls += int(outcome.fell.sum())
        entries = np.array([self.table[key] for key in keys]).reshape(-1, 2)
        self.last_falls = entries[:, 1]
        return entries[:, 0]

    def get_state(self) -> dict:
        """Return the memo table and counters as JSON-able data (for resuming a search)."""
        return {"table": [[list(key), *entry] for key, entry in self.table.items()], "trials_run": self.trials_run,
                "cache_hits": self.cache_hits, "falls": self.falls}

    def set_state(self, state: dict) -> None:
        """Restore what `get_state` returned."""
        self.table = {tuple(key): (score, fell) for key, score, fell in state["table"]}
        self.trials_run, self.cache_hits, self.falls = state["trials_run"], state["cache_hits"], state["falls"]


class NondeterministicModel:
    """Score = speed of one trial with fresh noise, drawn from a stream seeded once (repeatable per run)."""

    def __init__(self, sim: Simulator, seed: int = 0):
        self.sim, self.seed = sim, seed
        self.rng = np.random.default_rng(seed)
        self.trials_run = 0
        self.cache_hits = 0  # always 0: nothing is remembered
        self.falls = 0
        self.last_falls = np.zeros(0)  # per policy of the last evaluate call: 1.0 if its trial fell

    def evaluate(self, policies) -> np.ndarray:
        """Return one noisy score [mm/s] per policy, each from its own fresh noise."""
        params = as_array(policies)
        outcome = self.sim.run(params, self.rng.integers(0, _SEED_BOUND, size=len(params)))
        self.trials_run += len(params)
        self.falls += int(outcome.fell.sum())
        self.last_falls = outcome.fell.astype(float)
        return outcome.speed_mm_s

    def get_state(self) -> dict:
        """Return the noise stream's position and the counters as JSON-able data (for resuming a search)."""
        return {"rng": self.rng.bit_generator.state, "trials_run": self.trials_run, "falls": self.falls}

    def set_state(self, state: dict) -> None:
        """Restore what `get_state` returned."""
        self.rng.bit_generator.state = state["rng"]
        self.trials_run, self.falls = state["trials_run"], state["falls"]
