"""Gathering the trials of several concurrent searches into common batches.

Each search of a grid asks for 1 to 30 trials at a time, too few to keep every core busy through a whole
rollout. `BatchedSimulator` stands in for one Simulator shared by searches running in threads: a `run` call
waits until every search still running has asked, then all their trials are simulated in one `mujoco.rollout`
batch and each caller gets its own part back. A trial's outcome does not depend on the rest of its batch, so the
results are those of running the searches one after another.
"""

from __future__ import annotations

import threading

import numpy as np

from quadlearn.simulation.gait import as_array
from quadlearn.simulation.reach import Demands
from quadlearn.simulation.trial import Outcome, Simulator


class Stopped(RuntimeError):
    """Raised in the waiting searches when the batch is stopped (another search failed or was interrupted)."""


class BatchedSimulator:
    """A Simulator stand-in for `clients` searches in threads; their `run` calls are simulated together."""

    def __init__(self, sim: Simulator, clients: int):
        self.sim = sim
        self._condition = threading.Condition()
        self._active = clients
        self._pending: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._results: dict[int, Outcome] = {}
        self._stopped = False

    def run(self, policies, seeds, record: bool = False) -> Outcome:
        """Return the Outcome of these trials, simulated in a batch with the other searches' requests."""
        if record:
            raise ValueError("BatchedSimulator does not record; use the Simulator itself")
        ticket = threading.get_ident()
        with self._condition:
            self._check()
            self._pending[ticket] = (as_array(policies), np.asarray(seeds))
            self._flush_if_complete()
            while ticket not in self._results:
                self._condition.wait()
                self._check()
            return self._results.pop(ticket)

    def demands(self, params: np.ndarray) -> Demands:
        """Return the simulator's reach and control demands (pure arithmetic: no batching needed)."""
        return self.sim.demands(params)

    def reachable(self, params: np.ndarray) -> np.ndarray:
        """Return which policies the simulator finds reachable (`Simulator.reachable`)."""
        return self.sim.reachable(params)

    def leave(self) -> None:
        """Say that the calling search has finished; the others no longer wait for it."""
        with self._condition:
            self._active -= 1
            self._flush_if_complete()

    def stop(self) -> None:
        """Make every waiting and later `run` call raise Stopped."""
        with self._condition:
            self._stopped = True
            self._condition.notify_all()

    def _check(self) -> None:
        if self._stopped:
            raise Stopped("the batch was stopped")

    def _flush_if_complete(self) -> None:
        if not self._pending or len(self._pending) < self._active:
            return
        tickets = list(self._pending)
        policies = np.concatenate([self._pending[t][0] for t in tickets])
        seeds = np.concatenate([self._pending[t][1] for t in tickets])
        sizes = [len(self._pending[t][0]) for t in tickets]
        self._pending.clear()
        try:
            outcome = self.sim.run(policies, seeds)
        except BaseException:
            self._stopped = True
            self._condition.notify_all()
            raise
        for ticket, part in zip(tickets, outcome.split(sizes)):
            self._results[ticket] = part
        self._condition.notify_all()

