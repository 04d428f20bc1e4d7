"""Running a grid of (learner, model, seed) cells into a store, resumable, locally or on any executor.

Locally, all cells run at once in threads and their trials are simulated together in common batches on one
Simulator (`quadlearn.experiments.batching`). On any `concurrent.futures.Executor` (a process pool, or a Dask
cluster's `client.get_executor()`) each cell is a task and each worker builds its own Simulator once (a model
never travels with a task). Either way every cell's trace is the same, and every cell appends one record per
iteration to its journal in the store (quadlearn.experiments.store), so a stopped grid resumes where it stopped.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from concurrent.futures import Executor, ThreadPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from quadlearn.experiments import store as stores
from quadlearn.experiments.batching import BatchedSimulator, Stopped
from quadlearn.experiments.config import Config, with_cell
from quadlearn.experiments.store import Cell, DamagedCell, Journal
from quadlearn.learning.learners import learner
from quadlearn.learning.models import make_model
from quadlearn.learning.search import SearchTrace
from quadlearn.simulation.trial import Simulator, SimulatorConfig


class DamagedCells(RuntimeError):
    """Some cells' journals were damaged; every other cell has run. The message says how to rebuild each."""


def cells(config: Config) -> list[Cell]:
    """Return every (learner, model, seed) of the config's grid, in a fixed order."""
    grid = config.grid
    return [(a, m, s) for a in grid.learners for m in grid.models for s in grid.seeds]


def cell_seeds(seed: int) -> tuple[int, int]:
    """Return independent (model, search) seeds derived from a cell's seed."""
    model_seed, search_seed = np.random.SeedSequence(seed).generate_state(2)
    return int(model_seed), int(search_seed)


_local = threading.local()


def _simulator(config: SimulatorConfig, threads: int | None) -> Simulator:
    """Return this thread's Simulator for these settings, building it on first use."""
    cache = getattr(_local, "simulators", None)
    if cache is None:
        cache = _local.simulators = {}
    if (config, threads) not in cache:
        cache[(config, threads)] = Simulator(config, nthread=threads)
    return cache[(config, threads)]


def run_cell(store: str | Path, config: Config, cell: Cell, threads: int | None = None,
             on_iteration: Callable[[], None] | None = None, sim=None) -> SearchTrace:
    """Run (or resume) one cell to the config's iteration count, appending each iteration to its journal.

    The cell simulates on `sim` if given, else on this thread's own Simulator (built once per worker thread).
    """
    learner_name, model_kind, seed = cell
    journal = Journal(store, cell, stores.rebuild_command(Path(store), config, cell))
    records = journal.read()
    iterations = config.search.iterations
    if len(records) > iterations:
        return stores.trace_of(records[: iterations + 1])
    run_config = with_cell(config, learner_name, model_kind)
    model_seed, search_seed = cell_seeds(seed)
    model = make_model(sim or _simulator(config.simulator, threads), run_config.model, model_seed)

    def save(trace: SearchTrace, record: dict) -> None:
        journal.append(record)
        if on_iteration is not None and record["iteration"] > 0:
            on_iteration()

    return learner(learner_name).run(model, run_config.search, search_seed, records or None, save)


def run_grid(config: Config, store: str | Path, executor: Executor | None = None, *, threads: int | None = None,
             progress: bool = True, record: Mapping[str, str] | None = None) -> dict[Cell, SearchTrace]:
    """Run every cell of the config's grid into `store`, resuming what it holds; return the traces by cell.
    `record` adds to the store's runs file what else it should say of this run (`store.log_run`).

    With no executor, all cells run at once in threads on one local Simulator, their trials gathered into
    common rollout batches; with an executor, each cell is a task and each worker simulates on its own Simulator.
    `threads` sets each simulator's threads (default: every core; give 1 per worker when running in parallel);
    it changes no result. A damaged cell is reported (DamagedCells, after every other cell has run).
    """
    store = stores.open_store(store, config)
    iterations = config.search.iterations
    done, damaged = {}, []
    for cell in cells(config):
        try:
            done[cell] = _iterations_done(store, config, cell)
        except DamagedCell as error:
            damaged.append(error)
    todo = [cell for cell in done if done[cell] < iterations]
    if todo:
        stores.log_run(store, record)  # who wrote what: one line per run that has work to do, resumed runs included
    bar = tqdm(total=len(done) * iterations, initial=sum(min(n, iterations) for n in done.values()), desc="grid",
               unit="iter", disable=not progress)
    try:
        if executor is None:
            _run_batched(store, config, todo, threads, bar)
        else:
            futures = [executor.submit(run_cell, str(store), config, cell, threads) for cell in todo]
            for future in as_completed(futures):
                future.result()
                bar.update(sum(min(_iterations_done(store, config, c), iterations) for c in done) - bar.n)
    finally:
        bar.close()
    if damaged:
        raise DamagedCells("\n".join(str(error) for error in damaged))
    return {cell: run_cell(store, config, cell) for cell in done}


def _iterations_done(store: Path, config: Config, cell: Cell) -> int:
    """Return how many iterations a cell's journal holds (raise DamagedCell, saying how to rebuild it)."""
    return max(len(Journal(store, cell, stores.rebuild_command(store, config, cell)).read()) - 1, 0)


def _run_batched(store: Path, config: Config, todo: list[Cell], threads: int | None, bar) -> None:
    """Run cells at once in threads on one Simulator, their trials batched together; stop all on a failure."""
    if not todo:
        return
    with Simulator(config.simulator, nthread=threads) as sim:
        batched = BatchedSimulator(sim, clients=len(todo))

        def run(cell: Cell) -> SearchTrace:
            try:
                return run_cell(store, config, cell, on_iteration=lambda: bar.update(1), sim=batched)
            finally:
                batched.leave()

        with ThreadPoolExecutor(len(todo)) as pool:
            futures = [pool.submit(run, cell) for cell in todo]
            try:
                for future in as_completed(futures):
                    if future.exception() is not None:
                        batched.stop()
            except BaseException:
                batched.stop()
                raise
        errors = [f.exception() for f in futures if f.exception() is not None]
        failure = next((e for e in errors if not isinstance(e, Stopped)), errors[0] if errors else None)
        if failure is not None:
            raise failure

