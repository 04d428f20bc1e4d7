"""The registry of studies: one entry per experiment of the project, each declared in one module of this package.

A study is what one experiment needs in one place: the grids it runs (overrides of the chapter-5 config, each
into a store of its own under the study's folder), the measurements its tables are made of (fresh trials of the
runs' optima, re-scored curves, timings: simulated once when the runs finish and saved beside the stores, keyed
by what they were made from) and the notebooks that read them. A new study is one module that calls `register`:

    STUDIES["chapter5"].run("figures/data")             # run (resume) its grids, then its missing measurements
    STUDIES["chapter5"].status("figures/data")          # cells finished / partial / missing, measurements
    STUDIES["chapter5"].load("figures/data", "trials")  # a saved measurement (raises Unfinished if stale)

`python -m quadlearn run STUDY` and `status` are the same on the command line.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from tqdm.auto import tqdm

from quadlearn.experiments import store as stores
from quadlearn.experiments.config import PROFILES, Config, default_config, key_settings, override, settings
from quadlearn.experiments.grid import cells, run_grid
from quadlearn.provenance import ROOT

DATA = ROOT / "figures" / "data"  # the committed studies' folders


class Unfinished(RuntimeError):
    """A study's cells or measurements that a reader needs are not there (or were made from other runs)."""


@dataclass(frozen=True)
class Context:
    """What a measurement sees: the data folder, the profile, and the base config (profile and overrides applied)."""

    data: Path
    profile: str
    config: Config

    def stores(self, study: str) -> dict[str, Path]:
        """Return a study's stores that exist under the data folder, by name."""
        return {name: path for name, path in STUDIES[study].stores(self.data, self.config, self.profile).items()
                if (path / stores.CONFIG_FILE).exists()}

    def store(self, study: str, name: str = "") -> Path:
        """Return one store of a study (its only one by default)."""
        return STUDIES[study].stores(self.data, self.config, self.profile)[name]

    def load(self, study: str, measurement: str) -> dict:
        """Return another study's saved measurement (it must be up to date)."""
        return STUDIES[study].load(self.data, measurement, self.profile, _overrides_of(self.config, self.profile))


@dataclass(frozen=True)
class Measurement:
    """Fresh simulation a study's tables are made of: `compute(context, **parameters)` returns JSON-able data."""

    name: str
    compute: Callable[..., dict]
    parameters: Mapping[str, object] = field(default_factory=dict)  # the full profile's
    quick: Mapping[str, object] = field(default_factory=dict)  # the quick profile's changes to them
    reads: tuple[str, ...] = ()  # other studies whose stores it reads, beside its own
    uses: tuple[str, ...] = ()  # measurements of its own study that it reads (made before it)
    timing: bool = False  # a wall-time measurement: its numbers are the host's at the time it ran

    def settings(self, profile: str) -> dict[str, object]:
        """Return the parameters under a profile."""
        return dict(self.parameters) | (dict(self.quick) if profile == "quick" else {})


@dataclass(frozen=True)
class Study:
    """One experiment: its grids (store name -> configs run into it), its measurements and its notebooks."""

    name: str
    title: str
    folder: str  # under the data folder
    grids: Callable[[Config], Mapping[str, tuple[Config, ...]]]  # store ("" is the folder itself) -> its configs
    measurements: tuple[Measurement, ...] = ()
    notebooks: tuple[str, ...] = ()  # the notebooks that read it (`report` checks it is finished first)

    def at(self, data: str | Path = DATA, profile: str = "full", overrides: Mapping | None = None) -> StudyData:
        """Return the study's stores and measurements under a data folder, profile and overrides (a notebook's view)."""
        return StudyData(self, Path(data), profile, dict(overrides or {}))

    def configs(self, config: Config, profile: str = "full") -> dict[str, tuple[Config, ...]]:
        """Return each store's configs: the study's overrides of the base `config`, then the profile's, then the
        settings in which `config` differs from the profile's base (a user's overrides win)."""
        return {name: in_profile(parts, config, profile) for name, parts in self.grids(config).items()}

    def stores(self, data: str | Path = DATA, config: Config | None = None, profile: str = "full") -> dict[str, Path]:
        """Return where each of the study's stores lies, by name."""
        folder = Path(data) / self.folder
        return {name: folder / name if name else folder for name in self.configs(config or default_config(), profile)}

    def measurement(self, name: str) -> Measurement:
        """Return the named measurement, or raise ValueError naming those there are."""
        for measurement in self.measurements:
            if measurement.name == name:
                return measurement
        raise ValueError(f"study {self.name!r} has no measurement {name!r}; it has "
                         f"{[m.name for m in self.measurements]}")

    def run(self, data: str | Path = DATA, profile: str = "full", overrides: Mapping | None = None,
            progress: bool = True, measure: bool = True) -> None:
        """Run (or resume) every grid of the study into its stores, then make its missing or stale measurements
        (the timings last, when nothing else of the study runs beside them)."""
        config = base_config(profile, overrides)
        paths = self.stores(data, config, profile)
        for name, parts in self.configs(config, profile).items():
            for part in parts:
                run_grid(part, paths[name], progress=progress)
        if measure:
            for timing in (False, True):
                self.measure(data, profile, overrides, progress=progress, timing=timing)

    def measure(self, data: str | Path = DATA, profile: str = "full", overrides: Mapping | None = None,
                names=None, progress: bool = True, timing: bool | None = None) -> list[str]:
        """Make the named measurements (default: those missing or stale; only the timings, or none of them, if
        `timing` says so) and save them; return the names made."""
        context = Context(Path(data), profile, base_config(profile, overrides))
        chosen = [self.measurement(name) for name in names] if names is not None else [
            m for m in self.measurements if self._state(context, m) != "up to date"
            and (timing is None or m.timing == timing)]
        for measurement in tqdm(chosen, desc=f"{self.name}: measurements", disable=not progress or not chosen):
            began = time.perf_counter()
            data_made = measurement.compute(context, **measurement.settings(profile))
            stores.save_measurement(self._folder(context), measurement.name, data_made, self._key(context, measurement),
                                    time.perf_counter() - began)
        return [m.name for m in chosen]

    def load(self, data: str | Path = DATA, name: str = "", profile: str = "full",
             overrides: Mapping | None = None) -> dict:
        """Return a saved measurement; raise Unfinished (naming the command that makes it) if it is missing or
        was made from other runs or parameters."""
        context = Context(Path(data), profile, base_config(profile, overrides))
        measurement = self.measurement(name)
        state = self._state(context, measurement)
        if state != "up to date":
            raise Unfinished(f"study {self.name!r}: measurement {name!r} is {state}; make it with: "
                             f"{self.command(data, profile)}")
        return json.loads(stores.measurement_path(self._folder(context), name).read_text())

    def status(self, data: str | Path = DATA, profile: str = "full", overrides: Mapping | None = None) -> dict:
        """Return the study's state: per store its cells finished, partial and missing (by name), trials and wall
        time; per measurement "up to date", "missing" or "stale"."""
        config = base_config(profile, overrides)
        paths = self.stores(data, config, profile)
        result = {"stores": {}, "measurements": {}}
        for name, parts in self.configs(config, profile).items():
            path = paths[name]
            row = {"path": path, "finished": [], "partial": [], "missing": [], "trials": 0, "minutes": 0.0}
            stored = set(stores.stored_cells(path)) if (path / stores.CONFIG_FILE).exists() else set()
            for cell in stored:
                _, trials, seconds = stores.cell_summary(path, cell)
                row["trials"] += trials
                row["minutes"] = max(row["minutes"], seconds / 60)
            for part in parts:
                for cell in cells(part):
                    iterations = stores.cell_summary(path, cell)[0] if cell in stored else -1
                    state = ("missing" if iterations < 0 else "finished" if iterations >= part.search.iterations
                             else "partial")
                    row[state].append(cell)
            result["stores"][name] = row
        context = Context(Path(data), profile, config)
        result["measurements"] = {m.name: self._state(context, m) for m in self.measurements}
        return result

    def finished(self, data: str | Path = DATA, profile: str = "full", overrides: Mapping | None = None) -> bool:
        """Return whether every cell has run to its iteration count and every measurement is up to date."""
        state = self.status(data, profile, overrides)
        return (all(not row["partial"] and not row["missing"] for row in state["stores"].values())
                and all(value == "up to date" for value in state["measurements"].values()))

    def command(self, data: str | Path = DATA, profile: str = "full") -> str:
        """Return the command line that finishes this study."""
        where = "" if Path(data).resolve() == DATA.resolve() else f" --data {data}"
        return f"python -m quadlearn run {self.name}{where}{' --profile quick' if profile == 'quick' else ''}"

    def _folder(self, context: Context) -> Path:
        return context.data / self.folder

    def _key(self, context: Context, measurement: Measurement) -> dict:
        """Return what a measurement is made from: its parameters, the config and the state of the stores it reads."""
        state = {}
        for study in (self.name, *measurement.reads):
            for name, path in STUDIES[study].stores(context.data, context.config, context.profile).items():
                state[f"{study}/{name}"] = stores.store_state(path)
        used = stores.measurement_keys(self._folder(context))
        return {"profile": context.profile, "parameters": measurement.settings(context.profile),
                "config": _digest(key_settings(context.config)), "stores": _digest(state),
                "uses": _digest({name: used.get(name, {}).get("key") for name in measurement.uses})}

    def _state(self, context: Context, measurement: Measurement) -> str:
        record = stores.measurement_keys(self._folder(context)).get(measurement.name)
        if record is None or not stores.measurement_path(self._folder(context), measurement.name).exists():
            return "missing"
        return "up to date" if record["key"] == _json(self._key(context, measurement)) else "stale"


@dataclass(frozen=True)
class StudyData:
    """A study under one data folder, profile and overrides: what a notebook reads."""

    study: Study
    data: Path
    profile: str
    overrides: dict

    @property
    def config(self) -> Config:
        """Return the base config (the profile's and the overrides' changes applied)."""
        return base_config(self.profile, self.overrides)

    def run(self, progress: bool = False) -> None:
        """Run (or resume) the study's grids and make its missing measurements."""
        self.study.run(self.data, self.profile, self.overrides, progress=progress)

    def load(self, name: str) -> dict:
        """Return a saved measurement (raise Unfinished if it is missing or stale)."""
        return self.study.load(self.data, name, self.profile, self.overrides)

    def source(self, name: str) -> Path:
        """Return where a measurement is saved."""
        return stores.measurement_path(self.data / self.study.folder, self.study.measurement(name).name)

    def stores(self) -> dict[str, Path]:
        """Return the study's stores that exist, by name."""
        return Context(self.data, self.profile, self.config).stores(self.study.name)

    def store(self, name: str = "") -> Path:
        """Return one of the study's stores (its only one by default)."""
        return self.study.stores(self.data, self.config, self.profile)[name]


def _digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _json(value):
    return json.loads(json.dumps(value, default=str))


def base_config(profile: str = "full", overrides: Mapping | None = None) -> Config:
    """Return the chapter-5 config with a profile's overrides, then `overrides` (dotted names)."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {list(PROFILES)}, got {profile!r}")
    return override(override(default_config(), PROFILES[profile]), dict(overrides or {}))


def in_profile(parts, config: Config, profile: str) -> tuple[Config, ...]:
    """Return a study's configs (its overrides of the base `config`) with the profile's overrides, then the settings
    in which `config` differs from the profile's base (a user's overrides win)."""
    mine = _overrides_of(config, profile)
    return tuple(override(override(part, PROFILES[profile]), mine) for part in parts)


def _overrides_of(config: Config, profile: str) -> dict:
    """Return the settings in which `config` differs from the profile's base config."""
    base = settings(base_config(profile))
    return {name: value for name, value in settings(config).items() if value != base[name]}


_REGISTRY: dict[str, Study] = {}
STUDIES = MappingProxyType(_REGISTRY)  # name -> Study, in the order the modules register them


def register(study: Study) -> Study:
    """Add a study to STUDIES (each name once) and return it."""
    if study.name in _REGISTRY:
        raise ValueError(f"a study named {study.name!r} is registered already")
    _REGISTRY[study.name] = study
    return study


def study(name: str) -> Study:
    """Return the registered study `name`, or raise ValueError naming the studies there are."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown study {name!r}; the studies are {list(_REGISTRY)}")
    return _REGISTRY[name]


def in_reading_order() -> list[str]:
    """Return every study's name, each after the studies its measurements read."""
    order: list[str] = []

    def visit(name: str) -> None:
        if name not in order:
            for measurement in _REGISTRY[name].measurements:
                for other in measurement.reads:
                    visit(other)
            order.append(name)

    for name in _REGISTRY:
        visit(name)
    return order


def unowned_stores(data: str | Path = DATA) -> list[Path]:
    """Return the stores under `data` (folders with a config file) that belong to no registered study: a study owns
    its grids' stores and any store in its folder (one a measurement runs, as robot_budget's fine-tuning)."""
    owned = {path.resolve() for entry in _REGISTRY.values() for path in entry.stores(data).values()}
    folders = [(Path(data) / entry.folder).resolve() for entry in _REGISTRY.values()]
    return sorted(path.parent for path in Path(data).rglob(stores.CONFIG_FILE)
                  if path.parent.resolve() not in owned and not any(folder in path.parent.resolve().parents
                                                                    for folder in folders))


def status_table(data: str | Path = DATA):
    """Return one row per study and store: cells finished, partial and missing, trials, wall time, measurements
    (and a row for each store that belongs to no study)."""
    import pandas as pd

    rows = []
    for name in in_reading_order():
        state = _REGISTRY[name].status(data)
        made = ", ".join(f"{m} ({s})" for m, s in state["measurements"].items())
        for row in state["stores"].values():
            rows.append({"study": name, "store": Path(row["path"]).relative_to(Path(data)).as_posix(),
                         "finished": len(row["finished"]), "partial": len(row["partial"]),
                         "missing": len(row["missing"]), "trials": row["trials"],
                         "wall time [min]": round(row["minutes"], 1), "measurements": made})
            made = ""
        if not state["stores"]:
            rows.append({"study": name, "store": "(no grid)", "measurements": made})
    for path in unowned_stores(data):
        rows.append({"study": "(none: belongs to no study)", "store": path.relative_to(Path(data)).as_posix()})
    return pd.DataFrame(rows)
