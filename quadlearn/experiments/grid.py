"""The experiment grid of chapter 5: every (algorithm, model, seed) cell, resumable from an on-disk store.

A store is a folder: `grid.json` holds the grid's definition, `runs.jsonl` one line per run that wrote to it
(time, git commit, command), `cells/<algorithm>__<model>__<seed>.json` the latest checkpoint of each cell (its trace, the search's random state and the model's state), rewritten
atomically after every iteration. Running the same grid again resumes every cell where it stopped and ends with
the trace an uninterrupted run gives; a store written by another definition is refused, never overwritten.

Locally, all cells run at once and their trials are simulated together in common batches on one Simulator
(`quadlearn.experiments.batching`). On any `concurrent.futures.Executor` (a process pool, or a Dask cluster's
`client.get_executor()`) each cell is a task and each worker builds its own Simulator once (a model never
travels with a task). Either way, every cell's trace is the same.
"""

from __future__ import annotations

import json
import os
import sys
import threading
from collections.abc import Iterable
from concurrent.futures import Executor, ThreadPoolExecutor, as_completed
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from quadlearn.experiments.batching import BatchedSimulator, Stopped
from quadlearn.learning.models import DeterministicModel, NondeterministicModel
from quadlearn.learning.search import SearchTrace, hill_climbing, policy_gradient
from quadlearn.reporting.artifacts import ROOT, code_version
from quadlearn.simulation.gait import FIELDS, GaitParams
from quadlearn.simulation.trial import Simulator

ALGORITHMS = {"HC1": "Hill Climbing 1", "HC2": "Hill Climbing 2", "PG1": "Policy Gradient 1",
              "PG2": "Policy Gradient 2"}
MODELS = ("deterministic", "nondeterministic")
GRID_FILE = "grid.json"
RUNS_FILE = "runs.jsonl"


def grid_definition(algorithms: Iterable[str], models: Iterable[str], seeds: Iterable[int], iterations: int, *,
                    duration: float = 10.0, noise: float = 0.03, scenarios: int = 1, perturbations: int = 10,
                    eta: float = 2.0, repeats: int = 3, start: GaitParams | None = None) -> dict:
    """Return a validated, JSON-able grid definition (what a store is keyed by)."""
    algorithms, models, seeds = list(algorithms), list(models), [int(s) for s in seeds]
    unknown = [a for a in algorithms if a not in ALGORITHMS] + [m for m in models if m not in MODELS]
    if unknown:
        raise ValueError(f"unknown algorithm or model names {unknown}; algorithms are {list(ALGORITHMS)}, "
                         f"models are {list(MODELS)}")
    if not algorithms or not models or not seeds:
        raise ValueError("a grid needs at least one algorithm, one model and one seed")
    for name, value in (("iterations", iterations), ("perturbations", perturbations), ("repeats", repeats),
                        ("scenarios", scenarios)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
            raise ValueError(f"{name} must be a positive integer, got {value!r}")
    if not np.isfinite(eta) or eta <= 0:
        raise ValueError(f"eta must be a positive learning rate, got {eta!r}")
    start = GaitParams.initial() if start is None else start
    return {"algorithms": algorithms, "models": models, "seeds": seeds, "iterations": int(iterations),
            "duration": float(duration), "noise": float(noise), "scenarios": int(scenarios),
            "perturbations": int(perturbations), "eta": float(eta), "repeats": int(repeats),
            "start": start.to_array().tolist()}


def cells(definition: dict) -> list[tuple[str, str, int]]:
    """Return every (algorithm, model, seed) of a grid, in a fixed order."""
    return [(a, m, s) for a in definition["algorithms"] for m in definition["models"] for s in definition["seeds"]]


def open_store(store: str | Path, definition: dict) -> Path:
    """Create the store for `definition`, or check that an existing one was written by the same definition."""
    store = Path(store)
    path = store / GRID_FILE
    if path.exists():
        existing = json.loads(path.read_text())
        if existing != definition:
            changed = sorted(k for k in definition.keys() | existing.keys() if existing.get(k) != definition.get(k))
            raise ValueError(f"store {store} was written by another grid definition (differs in {changed}); "
                             f"use a new store folder")
    else:
        (store / "cells").mkdir(parents=True, exist_ok=True)
        write_atomically(path, json.dumps(definition, indent=1))
    return store


def _log_run(store: Path) -> None:
    """Append who is writing to the store now (time, commit, command) to its runs file."""
    with open(store / RUNS_FILE, "a") as runs:
        runs.write(json.dumps({"started": datetime.now(UTC).isoformat(timespec="seconds"), "commit": code_version(),
                               "command": _command_line()}) + "\n")


def _command_line() -> str:
    """Return how this process was started: a script of the repository with its arguments, relative to the root,
    or else only the program's name (a notebook kernel's arguments hold local paths)."""
    script = Path(sys.argv[0]).resolve()
    if script.is_relative_to(ROOT):
        return " ".join(["python", script.relative_to(ROOT).as_posix(), *sys.argv[1:]])
    return script.name


def write_atomically(path: Path, text: str) -> None:
    """Write `text` to `path` so that a reader sees either the old file or the whole new one."""
    temporary = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def cell_path(store: Path, algorithm: str, model: str, seed: int) -> Path:
    return Path(store) / "cells" / f"{algorithm}__{model}__{seed}.json"


def cell_seeds(seed: int) -> tuple[int, int]:
    """Return independent (model, search) seeds derived from a cell's seed."""
    model_seed, search_seed = np.random.SeedSequence(seed).generate_state(2)
    return int(model_seed), int(search_seed)


_local = threading.local()


def _simulator(duration: float, noise: float, threads: int | None) -> Simulator:
    """Return this thread's Simulator for these settings, building it on first use."""
    key = (duration, noise, threads)
    cache = getattr(_local, "simulators", None)
    if cache is None:
        cache = _local.simulators = {}
    if key not in cache:
        cache[key] = Simulator(duration=duration, noise=noise, nthread=threads)
    return cache[key]


def run_cell(store: str | Path, definition: dict, algorithm: str, model: str, seed: int,
             threads: int | None = None, progress=None, sim=None) -> SearchTrace:
    """Run (or resume) one cell of the grid to its last iteration, checkpointing each iteration; return its trace.

    The cell simulates on `sim` if given, else on this thread's own Simulator (built once per worker thread).
    """
    finished = _finished_trace(Path(store), definition, (algorithm, model, seed))
    if finished is not None:
        return finished
    path = cell_path(Path(store), algorithm, model, seed)
    checkpoint = json.loads(path.read_text()) if path.exists() else None
    sim = sim or _simulator(definition["duration"], definition["noise"], threads)
    model_seed, search_seed = cell_seeds(seed)
    scorer = (DeterministicModel(sim, seed=model_seed, scenarios=definition["scenarios"]) if model == "deterministic"
              else NondeterministicModel(sim, seed=model_seed))

    def save(trace: SearchTrace, state: dict) -> None:
        write_atomically(path, json.dumps(state))
        if progress is not None:
            progress.update(1)

    common = {"iterations": definition["iterations"], "perturbations": definition["perturbations"],
              "greedy": algorithm.endswith("2"), "seed": search_seed, "resume": checkpoint, "on_iteration": save}
    if algorithm.startswith("HC"):
        return hill_climbing(scorer, definition["start"], **common)
    return policy_gradient(scorer, definition["start"], eta=definition["eta"], repeats=definition["repeats"], **common)


def _done(store: Path, cell: tuple[str, str, int]) -> int:
    path = cell_path(store, *cell)
    return len(json.loads(path.read_text())["trace"]["scores"]) - 1 if path.exists() else 0


def run_grid(algorithms: Iterable[str], models: Iterable[str], seeds: Iterable[int], iterations: int,
             store: str | Path, executor: Executor | None = None, *, threads: int | None = None,
             progress: bool = True, **settings) -> dict[tuple[str, str, int], SearchTrace]:
    """Run every (algorithm, model, seed) cell, resuming from `store`; return the traces by cell.

    With no executor, all cells run at once in threads on one local Simulator, their trials gathered into
    common rollout batches (`quadlearn.experiments.batching`); with an executor, each cell is a task and each worker
    simulates on its own Simulator. `settings` are the rest of the definition (duration, noise, scenarios,
    perturbations, eta, repeats, start). `threads` sets each simulator's threads (default: every core; give 1
    per worker when running in parallel); it does not change any result.
    """
    definition = grid_definition(algorithms, models, seeds, iterations, **settings)
    store = open_store(store, definition)
    todo = cells(definition)
    done = sum(min(_done(store, cell), definition["iterations"]) for cell in todo)
    if done < len(todo) * definition["iterations"]:
        _log_run(store)  # who wrote what: one line per run that has work to do, resumed runs included
    bar = tqdm(total=len(todo) * definition["iterations"], initial=done, desc="grid", unit="iter",
               disable=not progress)
    try:
        if executor is None:
            finished = {c: _finished_trace(store, definition, c) for c in todo}
            traces = {c: t for c, t in finished.items() if t is not None}
            traces |= _run_batched(store, definition, [c for c in todo if c not in traces], threads, bar)
        else:
            futures = {executor.submit(run_cell, str(store), definition, *cell, threads): cell for cell in todo}
            traces = {}
            for future in as_completed(futures):  # workers checkpoint to the store; count from it
                traces[futures[future]] = future.result()
                bar.update(sum(min(_done(store, c), definition["iterations"]) for c in todo) - bar.n)
    finally:
        bar.close()
    return {cell: traces[cell] for cell in todo}


def _finished_trace(store: Path, definition: dict, cell: tuple[str, str, int]) -> SearchTrace | None:
    """Return a cell's trace if the store holds all its iterations, else None."""
    path = cell_path(store, *cell)
    if not path.exists():
        return None
    trace = SearchTrace(**json.loads(path.read_text())["trace"])
    return trace if trace.iterations >= definition["iterations"] else None


def _run_batched(store: Path, definition: dict, todo: list, threads: int | None, bar) -> dict:
    """Run all cells at once in threads on one Simulator, their trials batched together; stop all on a failure."""
    if not todo:
        return {}
    with Simulator(duration=definition["duration"], noise=definition["noise"], nthread=threads) as sim:
        batched = BatchedSimulator(sim, clients=len(todo))

        def run(cell):
            try:
                return run_cell(store, definition, *cell, progress=bar, sim=batched)
            finally:
                batched.leave()

        with ThreadPoolExecutor(len(todo)) as pool:
            futures = {pool.submit(run, cell): cell for cell in todo}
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
        return {cell: future.result() for future, cell in futures.items()}


def load_grid(store: str | Path) -> pd.DataFrame:
    """Return the store as a tidy table: one row per (algorithm, model, seed, iteration)."""
    store = Path(store)
    definition = json.loads((store / GRID_FILE).read_text())
    frames = []
    for algorithm, model, seed in cells(definition):
        path = cell_path(store, algorithm, model, seed)
        if not path.exists():
            continue
        trace = SearchTrace(**json.loads(path.read_text())["trace"])
        frame = pd.DataFrame({"iteration": np.arange(trace.iterations + 1), "score": trace.scores,
                              "best_score": trace.best_scores, "new_trials": trace.new_trials,
                              "memo_hits": trace.memo_hits, "measure_trials": trace.measure_trials,
                              "seconds": trace.seconds})
        frame[list(FIELDS)] = np.array(trace.policies)
        frames.append(frame.assign(algorithm=algorithm, model=model, seed=seed))
    columns = ["algorithm", "model", "seed", "iteration", "score", "best_score", "new_trials", "memo_hits",
               "measure_trials", "seconds", *FIELDS]
    return pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(columns=columns)


def best_policy(table: pd.DataFrame, **where) -> tuple[GaitParams, pd.Series]:
    """Return the policy with the highest held score in a `load_grid` table (optionally filtered, e.g.
    algorithm="HC1", model="deterministic") and its row."""
    for column, value in where.items():
        table = table[table[column] == value]
    if table.empty:
        raise ValueError(f"no rows match {where}")
    row = table.loc[table.score.idxmax()]
    return GaitParams(*row[list(FIELDS)].astype(float).tolist()), row


def main(argv: list[str] | None = None) -> None:
    """Run a grid from the command line, e.g. chapter 5's: python -m quadlearn.experiments.grid --store figures/data/grid"""
    import argparse

    parser = argparse.ArgumentParser(description="Run (or resume) an experiment grid into a store folder.")
    parser.add_argument("--store", required=True)
    parser.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS))
    parser.add_argument("--models", nargs="+", default=list(MODELS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--iterations", type=int, default=200)
    args = parser.parse_args(argv)
    run_grid(args.algorithms, args.models, args.seeds, args.iterations, args.store)


if __name__ == "__main__":
    main()
