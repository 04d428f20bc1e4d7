"""The on-disk store of a grid's runs; this module alone knows its layout.

    <store>/config.json              the Config the store was made with (what keys it; see `open_store`)
    <store>/runs.jsonl               one line per run that wrote to it: time, git commit, command
    <store>/cells/HC1__deterministic__0.journal
                                     one record per iteration of that cell (0 = the start), appended as it runs

A cell's journal is append-only, so a checkpoint costs one line however long the run (the records are the
search's: quadlearn.learning.search). Each line is `<digest> <json>`, the digest chained over every line before
it, so a truncated or edited journal is recognised. An unfinished last line (the process stopped mid-write)
is dropped on reading: that iteration is simply run again.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import TypeVar

import dacite
import numpy as np
import pandas as pd

from quadlearn.experiments.config import CELL_SETTINGS, Config, default_config, from_dict, settings, to_dict
from quadlearn.experiments.keys import JournalName
from quadlearn.learning.search import SearchTrace
from quadlearn.provenance import SIMD_BEFORE_RECORDED, code_version, command_line, simd_path
from quadlearn.simulation.gait import FIELDS

R = TypeVar("R")  # a measurement's record type (a dataclass)

CONFIG_FILE = "config.json"
RUNS_FILE = "runs.jsonl"
CELLS = "cells"
_SUFFIX = ".journal"
# Settings that may differ between runs into one store: which cells run, and how far (growing continues).
_PER_RUN = ("grid.learners", "grid.models", "grid.seeds", "search.iterations", *CELL_SETTINGS)

Cell = tuple[str, str, int]  # (learner, model kind, seed)


class DamagedCell(ValueError):
    """A cell's journal that cannot be read as its search wrote it."""

    def __init__(self, path: Path, reason: str, rebuild: str):
        super().__init__(f"{path}: {reason}. Delete it and rebuild the cell with: {rebuild}")
        self.path = path


def store_key(config: Config) -> dict[str, object]:
    """Return the settings that must be equal for two configs to share a store."""
    return {name: value for name, value in settings(config).items() if name not in _PER_RUN}


def rebuild_command(store: Path, config: Config, cell: Cell) -> str:
    """Return the command line that runs (or resumes) exactly one cell of this store."""
    learner, model, seed = cell
    changed = [f"--{name} {_format(value)}" for name, value in store_key(config).items()
               if value != settings(default_config())[name]]
    return " ".join(["python -m quadlearn grid --store", str(store), *changed,
                     f"--search.iterations {config.search.iterations}", f"--grid.learners {learner}",
                     f"--grid.models {model}", f"--grid.seeds {seed}"])


def _format(value) -> str:
    return " ".join(map(str, value)) if isinstance(value, tuple) else str(value)


def open_store(path: str | Path, config: Config) -> Path:
    """Create a store for `config`, or check that an existing one was made by a compatible config.

    Compatible: every setting equal except which cells run and the iteration count, which may grow (each cell
    then continues where it stopped; fewer iterations read the first ones). A store of another config is refused
    and left untouched.
    """
    store = Path(path)
    file = store / CONFIG_FILE
    if file.exists():
        existing = from_dict(json.loads(file.read_text()))
        old, new = store_key(existing), store_key(config)
        changed = [name for name in new if old[name] != new[name]]
        if changed:
            raise ValueError(f"store {store} was made by another config (differs in {', '.join(changed)}: "
                             f"{', '.join(f'{old[n]!r} there, {new[n]!r} here' for n in changed)}); "
                             f"use a new store folder")
        if config.search.iterations <= existing.search.iterations:
            return store
    (store / CELLS).mkdir(parents=True, exist_ok=True)
    write_atomically(file, json.dumps(to_dict(config), indent=1) + "\n")
    return store


def store_config(store: str | Path) -> Config:
    """Return the Config a store was made with (the largest iteration count run into it)."""
    return from_dict(json.loads((Path(store) / CONFIG_FILE).read_text()))


def log_run(store: Path, record: Mapping[str, str] | None = None) -> None:
    """Append who is writing to the store now (time, commit, command, numpy's SIMD path, and what else `record`
    says of the run, e.g. the digest of the rules that judge it) to its runs file."""
    with open(store / RUNS_FILE, "a") as runs:
        runs.write(json.dumps({"started": datetime.now(UTC).isoformat(timespec="seconds"), "commit": code_version(),
                               "command": command_line(), "simd": simd_path(), **(record or {})}) + "\n")


def first_run(store: str | Path) -> dict:
    """Return the first entry of a store's runs file, who began it with what (empty where none has run)."""
    path = Path(store) / RUNS_FILE
    lines = [line for line in path.read_text().splitlines() if line.strip()] if path.exists() else []
    return json.loads(lines[0]) if lines else {}


def simd_paths(store: str | Path) -> set[str]:
    """Return the SIMD paths of the runs that wrote to a store (`provenance.SIMD_BEFORE_RECORDED` for one that
    recorded none): its results replay bit for bit only on a machine on the same one path."""
    lines = (Path(store) / RUNS_FILE).read_text().splitlines()
    return {json.loads(line).get("simd", SIMD_BEFORE_RECORDED) for line in lines if line.strip()}


def write_atomically(path: Path, text: str) -> None:
    """Write `text` to `path` so that a reader sees either the old file or the whole new one."""
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def cell_path(store: str | Path, cell: Cell) -> Path:
    """Return where a cell's journal lies."""
    return Path(store) / CELLS / f"{JournalName(*cell)}{_SUFFIX}"


def stored_cells(store: str | Path) -> list[Cell]:
    """Return every cell that has a journal in the store, sorted."""
    cells = []
    for path in (Path(store) / CELLS).glob(f"*{_SUFFIX}"):
        cells.append(dataclasses.astuple(JournalName.parse(path.name.removesuffix(_SUFFIX))))
    return sorted(cells)


def _digest(previous: str, text: str) -> str:
    return hashlib.sha256(f"{previous}\n{text}".encode()).hexdigest()[:16]


class Journal:
    """A cell's records: `read()` them (checking every digest), `append(record)` one more."""

    def __init__(self, store: str | Path, cell: Cell, rebuild: str):
        self.path, self.rebuild = cell_path(store, cell), rebuild
        self._last = ""

    def read(self) -> list[dict]:
        """Return the records so far; drop an unfinished last line; raise DamagedCell on anything else."""
        if not self.path.exists():
            return []
        data = self.path.read_bytes()
        complete, _, torn = data.rpartition(b"\n")
        if torn:  # stopped mid-write: forget the partial line
            with open(self.path, "r+b") as file:
                file.truncate(len(complete) + 1 if complete else 0)
        records, previous = [], ""
        for number, line in enumerate(complete.decode().splitlines() if complete else [], start=1):
            digest, _, text = line.partition(" ")
            if digest != _digest(previous, text):
                raise DamagedCell(self.path, f"line {number} does not match its digest (truncated or edited)",
                                  self.rebuild)
            record = json.loads(text)
            if record.get("iteration") != number - 1:
                raise DamagedCell(self.path, f"line {number} holds iteration {record.get('iteration')}", self.rebuild)
            records.append(record)
            previous = digest
        self._last = previous
        return records

    def append(self, record: dict) -> None:
        """Add one record at the end (after `read`, which sets where the digest chain stands)."""
        text = json.dumps(record)
        self._last = _digest(self._last, text)
        with open(self.path, "a") as file:
            file.write(f"{self._last} {text}\n")


_COUNTS = {name: re.compile(rb'"%s": ([-+0-9.eE]+)' % name.encode()) for name in ("new_trials", "measure_trials",
                                                                                   "seconds")}


def cell_summary(store: str | Path, cell: Cell) -> tuple[int, int, float]:
    """Return a cell's iterations stored, the trials it simulated (search and measurement) and its wall time [s],
    read without decoding its records (a status look; `Journal.read` checks them)."""
    path = cell_path(store, cell)
    if not path.exists():
        return -1, 0, 0.0
    data = path.read_bytes()
    complete = data[: data.rfind(b"\n") + 1]
    trials = sum(int(n) for name in ("new_trials", "measure_trials") for n in _COUNTS[name].findall(complete))
    seconds = _COUNTS["seconds"].findall(complete)
    return complete.count(b"\n") - 1, trials, float(seconds[-1]) if seconds else 0.0


def trace_of(records: list[dict]) -> SearchTrace:
    """Return the SearchTrace that a cell's records describe."""
    trace = SearchTrace(records[0]["algorithm"], records[0]["settings"])
    for record in records:
        trace.append(record["entry"])
    return trace


def load_grid(store: str | Path, iterations: int | None = None) -> pd.DataFrame:
    """Return the store as a tidy table: one row per (algorithm, model, seed, iteration), up to `iterations`."""
    frames = []
    for (learner, model, seed), trace in load_traces(store, iterations).items():
        frame = pd.DataFrame({"iteration": np.arange(trace.iterations + 1), "score": trace.scores,
                              "best_score": trace.best_scores, "new_trials": trace.new_trials,
                              "memo_hits": trace.memo_hits, "measure_trials": trace.measure_trials,
                              "seconds": trace.seconds})
        frame[list(FIELDS)] = np.array(trace.policies)
        frames.append(frame.assign(algorithm=learner, model=model, seed=seed))
    columns = ["algorithm", "model", "seed", "iteration", "score", "best_score", "new_trials", "memo_hits",
               "measure_trials", "seconds", *FIELDS]
    return pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(columns=columns)


def load_traces(store: str | Path, iterations: int | None = None) -> dict[Cell, SearchTrace]:
    """Return every stored cell's SearchTrace (up to `iterations`), by cell."""
    traces, config = {}, store_config(store)
    for cell in stored_cells(store):
        records = Journal(store, cell, rebuild_command(Path(store), config, cell)).read()
        if records:
            trace = trace_of(records[: None if iterations is None else iterations + 1])
            if config.simulator.crawl_limit is None:  # no crawl limit cut a trial short, recorded or not
                trace.perturbation_cut_short = [[0.0] * len(scores) if cut is None else cut for cut, scores in
                                                zip(trace.perturbation_cut_short, trace.perturbation_scores)]
            traces[cell] = trace
    return traces


# A study's measurements (the fresh trials and timings its tables are made of) lie beside its stores:
#     <folder>/measurements/<name>.json      the data, exactly what the tables read
#     <folder>/measurements/keys.json        per measurement: the key it was made for, commit, command, seconds
# A measurement is written whole (atomically) and then its key, so an interrupted study resumes at the first
# measurement whose key is missing or differs.
MEASUREMENTS = "measurements"
_KEYS = "keys.json"


def measurement_path(folder: str | Path, name: str) -> Path:
    """Return where a study's measurement lies."""
    return Path(folder) / MEASUREMENTS / f"{name}.json"


def load_measurement(folder: str | Path, name: str, kind: type[R]) -> R:
    """Return a saved measurement as its record type `kind` (`record_from`)."""
    return record_from(kind, json.loads(measurement_path(folder, name).read_text()), f"measurement {name!r} in {folder}")


def record_from(kind: type[R], data: Mapping, what: str = "the data") -> R:
    """Return the record `kind` (a dataclass) of JSON data that `dataclasses.asdict` made (nested records, lists and
    tuples rebuilt); raise ValueError naming the field where the data does not fit the type."""
    try:
        return dacite.from_dict(kind, data, config=_RECORDS)
    except dacite.DaciteError as error:
        raise ValueError(f"{what} is not a {kind.__name__}: {error}") from error


_RECORDS = dacite.Config(strict=True, cast=[tuple])  # every saved field is one of the record's; JSON lists -> tuples


def measurement_keys(folder: str | Path) -> dict[str, dict]:
    """Return every saved measurement's record (key, commit, command, seconds) by name."""
    path = Path(folder) / MEASUREMENTS / _KEYS
    return json.loads(path.read_text()) if path.exists() else {}


def save_measurement(folder: str | Path, name: str, record, key: dict, seconds: float) -> Path:
    """Write a measurement's record (a dataclass instance: `load_measurement` reads it back) and then its key (what
    it was made from); return the data file's path."""
    if not dataclasses.is_dataclass(record) or isinstance(record, type):
        raise TypeError(f"measurement {name!r}: a record is a dataclass instance, got {type(record).__name__}")
    path = measurement_path(folder, name)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, json.dumps(dataclasses.asdict(record), indent=1))
    keys = measurement_keys(folder)
    keys[name] = {"key": key, "commit": code_version(), "command": command_line(), "simd": simd_path(),
                  "seconds": round(seconds, 1), "written": datetime.now(UTC).isoformat(timespec="seconds")}
    write_atomically(path.parent / _KEYS, json.dumps(dict(sorted(keys.items())), indent=1) + "\n")
    return path


def store_state(store: str | Path) -> dict[str, object]:
    """Return what a store holds, for a measurement's key: its config and each cell's last journal digest."""
    store = Path(store)
    if not (store / CONFIG_FILE).exists():
        return {}
    cells = {}
    for cell in stored_cells(store):
        data = cell_path(store, cell).read_bytes()
        complete = data[: data.rfind(b"\n")]  # an unfinished last line is not yet part of the cell
        cells["__".join(map(str, cell))] = complete.rsplit(b"\n", 1)[-1].split(b" ", 1)[0].decode()
    return {"config": hashlib.sha256((store / CONFIG_FILE).read_bytes()).hexdigest()[:16], "cells": cells}
