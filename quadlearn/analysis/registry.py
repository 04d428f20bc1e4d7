"""The registry of studies: one entry per experiment of the project, each declared in a module of quadlearn.studies.

A study is what one experiment needs in one place: the grids it runs (overrides of the chapter-5 config, each
into a store of its own under the study's folder), the measurements its tables are made of (fresh trials of the
runs' optima, re-scored curves, timings: simulated once when the runs finish and saved beside the stores, keyed
by what they were made from) and the notebooks that read them. A new study is one module that calls `register`.
A `Study` only declares; `bind` puts it under a data folder, a profile and overrides, and the bound study does
the work:

    study = STUDIES["chapter5"].bind()                  # figures/studies, the full profile, no overrides
    study.run()                                         # run (resume) its grids, then its missing measurements
    study.status()                                      # cells finished / partial / missing, measurements
    study.load("trials")                                # a saved measurement's record (Unfinished if stale)
    STUDIES["chapter5"].bind("runs/quick", "quick")     # the same study elsewhere, under the quick profile

A bound study's config is resolved once (`base_config`): the defaults, then the study's own settings, then the
profile's, then the user's overrides. Its grids are made from that config; where a grid sets a setting itself, the
profile's value wins (a profile shrinks every loop), a user's choice of cells (`grid.*`) wins, and any other user
override of it is refused with a message naming it. `python -m quadlearn run STUDY` and `status` are the same on
the command line.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
import time
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from tqdm.auto import tqdm

from quadlearn.experiments import store as stores
from quadlearn.experiments.config import PROFILES, Config, base_config, check_profile, key_settings, override, settings
from quadlearn.experiments.grid import cells, run_grid
from quadlearn.provenance import ROOT
from quadlearn.reporting.decisions import Definition, Rule, rules_digest

DATA = ROOT / "figures" / "studies"  # the committed studies' folders
# Where the studies rerun in the next controller (`--profile margin`, issue 44) until its stores replace DATA's and
# it becomes the home of every study's stores (committed as the runs grow).
NEXT_DATA = ROOT / "figures" / "stores"


class Unfinished(RuntimeError):
    """A study's cells or measurements that a reader needs are not there (or were made from other runs)."""


@dataclass(frozen=True)
class Measurement:
    """Fresh simulation a study's tables are made of: `compute(study, **parameters)` returns its record, an instance
    of the dataclass its return annotation names (fields with their units), where `study` is the bound study it
    belongs to; `Bound.load` reads the record back."""

    name: str
    compute: Callable[..., dict]
    parameters: Mapping[str, object] = field(default_factory=dict)  # the full profile's (a profile's changes to them:
    # its `measurements` under "study/measurement", quadlearn.experiments.config.PROFILES)
    reads: tuple[str, ...] = field(default=(), kw_only=True)  # other studies whose stores it reads, beside its own
    uses: tuple[str, ...] = field(default=(), kw_only=True)  # measurements of its own study it reads (made before it)
    timing: bool = field(default=False, kw_only=True)  # a wall-time measurement: the host's numbers when it ran

    def __post_init__(self):
        """Check the parameters against `compute`'s signature (each of its keyword parameters given once) and that
        `compute` returns a record (a dataclass)."""
        if not dataclasses.is_dataclass(self.record):
            raise ValueError(f"measurement {self.name!r}: {self.compute.__name__} must be annotated to return a "
                             f"dataclass (its record), got {self.record!r}")
        wanted = list(inspect.signature(self.compute).parameters)[1:]  # after the bound study
        if sorted(self.parameters) != sorted(wanted):
            raise ValueError(f"measurement {self.name!r}: parameters {sorted(self.parameters)} are not those of "
                             f"{self.compute.__name__}, {sorted(wanted)}")

    def check_profiles(self, study: str) -> None:
        """Raise ValueError where a profile changes a parameter this measurement (of `study`) does not have, or to a
        value not of the full profile's kind."""
        for profile, entry in PROFILES.items():
            for name, value in entry.measurements.get(f"{study}/{self.name}", {}).items():
                if name not in self.parameters:
                    raise ValueError(f"measurement {study}/{self.name}: the {profile} profile changes {name!r}, which "
                                     f"is not one of its parameters {sorted(self.parameters)}")
                full = self.parameters[name]
                if full is not None and value is not None and not isinstance(value, type(full)):
                    raise ValueError(f"measurement {study}/{self.name}: the {profile} profile's {name} = {value!r} "
                                     f"is not of the full profile's kind ({type(full).__name__})")

    @property
    def record(self) -> type:
        """Return the record type `compute` returns (its return annotation)."""
        return typing.get_type_hints(self.compute).get("return")

    def settings(self, profile: str, study: str) -> dict[str, object]:
        """Return the parameters under a profile, as a measurement of `study`."""
        return dict(self.parameters) | dict(PROFILES[check_profile(profile)].measurements.get(f"{study}/{self.name}",
                                                                                             {}))


@dataclass(frozen=True)
class Study:
    """One experiment, declared: its grids (store name -> configs run into it), its measurements and its notebooks."""

    name: str
    title: str
    folder: str  # under the data folder
    grids: Callable[[Config], Mapping[str, tuple[Config, ...]]]  # store ("" is the folder itself) -> its configs
    measurements: tuple[Measurement, ...] = ()
    notebooks: tuple[str, ...] = ()  # the notebooks that read it (`report` checks it is finished first)
    rules: tuple[Rule, ...] = ()  # the decision rules of its claims (their groups may name other studies' runs)
    definitions: tuple[Definition, ...] = ()  # what else decides its verdicts (the optimum, scoring, a fall)
    # The rules and definitions a profile judges it by instead: the next controller's, fixed before its runs begin
    # and made the study's own when its stores replace these.
    under: Mapping[str, tuple[tuple[Rule, ...], tuple[Definition, ...]]] = field(default_factory=dict)
    # The study's own settings over the defaults (chapter 5's seeds), under a profile's and a user's overrides.
    settings: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        """Check every profile's changes to the study's measurements."""
        for measurement in self.measurements:
            measurement.check_profiles(self.name)

    def bind(self, data: str | Path = DATA, profile: str = "full", overrides: Mapping | None = None) -> Bound:
        """Return the study under a data folder, a profile and overrides (dotted settings): what runs and reads it."""
        return Bound(self, Path(data), check_profile(profile), dict(overrides or {}))

    def configs(self, config: Config, profile: str = "full", overrides: Mapping | None = None
                ) -> dict[str, tuple[Config, ...]]:
        """Return each store's configs: the study's grids made from the resolved `config` (the profile's and the
        user's `overrides` in it), with the profile's values and the user's choice of cells (`grid.*`) over the
        settings a grid sets itself; a user's override of any other setting a grid sets is refused (ValueError)."""
        return {store: in_profile(parts, config, profile, overrides, f"study {self.name!r}, store {store!r}")
                for store, parts in self.grids(config).items()}

    def measurement(self, name: str) -> Measurement:
        """Return the named measurement, or raise ValueError naming those there are."""
        for measurement in self.measurements:
            if measurement.name == name:
                return measurement
        raise ValueError(f"study {self.name!r} has no measurement {name!r}; it has "
                         f"{[m.name for m in self.measurements]}")


@dataclass(frozen=True)
class Bound:
    """A study under one data folder, profile and overrides, with its base config (`base_config` of the two over the
    study's own settings): it runs, measures, reads and reports the study, and hands its measurements the other
    studies they read (`other`). A measurement is given the study bound `measuring` it: it may reach only the
    studies its `reads` names and load only the measurements its `uses` names (what its key is made of)."""

    study: Study
    data: Path
    profile: str = "full"
    overrides: Mapping = field(default_factory=dict)
    measuring: Measurement | None = field(default=None, repr=False, compare=False)
    config: Config = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "config", base_config(self.profile, self.overrides, self.study.settings))

    def other(self, name: str) -> Bound:
        """Return a registered study under the same data folder, profile and overrides (during a measurement, its own
        or one that its `reads` names, else ValueError)."""
        if self.measuring is not None and name not in (self.study.name, *self.measuring.reads):
            raise ValueError(f"measurement {self.measuring.name!r} of study {self.study.name!r} reads study {name!r}, "
                             f"which its reads {list(self.measuring.reads)} do not name: declare it, so that its key "
                             f"holds that study's stores")
        return study(name).bind(self.data, self.profile, self.overrides)

    def defines(self, definition: Definition) -> bool:
        """Return whether `definition` is among those that judge the study under its profile (`verdict_rules`): a
        measurement made under the next controller's definitions follows them, one under today's its own."""
        return definition in verdict_rules(self.study, self.profile)[1]

    def configs(self) -> dict[str, tuple[Config, ...]]:
        """Return each store's configs under the base config (`Study.configs`)."""
        return self.study.configs(self.config, self.profile, self.overrides)

    def store_paths(self) -> dict[str, Path]:
        """Return where each of the study's grids' stores lies, by name, whether it exists or not."""
        return {name: self.folder / name if name else self.folder for name in self.configs()}

    def stores(self) -> dict[str, Path]:
        """Return the study's grids' stores that exist, by name."""
        return {name: path for name, path in self.store_paths().items() if (path / stores.CONFIG_FILE).exists()}

    def store(self, name: str = "") -> Path:
        """Return one of the study's grids' stores (its only one by default)."""
        return self.store_paths()[name]

    @property
    def folder(self) -> Path:
        """Return the study's folder under the data folder."""
        return self.data / self.study.folder

    def run(self, progress: bool = True, measure: bool = True) -> None:
        """Run (or resume) every grid of the study into its stores, then make its missing or stale measurements
        (the timings last, when nothing else of the study runs beside them)."""
        paths = self.store_paths()
        record = {"rules": rules_digest(rules_judging(self.study.name, self.profile))}
        for name, parts in self.configs().items():
            for part in parts:
                run_grid(part, paths[name], progress=progress, record=record)
        if measure:
            for timing in (False, True):
                self.measure(progress=progress, timing=timing)

    def measure(self, names=None, progress: bool = True, timing: bool | None = None) -> list[str]:
        """Make the named measurements (default: those missing or stale; only the timings, or none of them, if
        `timing` says so) and save them; return the names made."""
        chosen = [self.study.measurement(name) for name in names] if names is not None else [
            m for m in self.study.measurements if self._state(m) != "up to date"
            and (timing is None or m.timing == timing)]
        for measurement in tqdm(chosen, desc=f"{self.study.name}: measurements", disable=not progress or not chosen):
            began = time.perf_counter()
            made = measurement.compute(dataclasses.replace(self, measuring=measurement),
                                       **measurement.settings(self.profile, self.study.name))
            if not isinstance(made, measurement.record):
                raise TypeError(f"measurement {measurement.name!r} returned a {type(made).__name__}, not its record "
                                f"{measurement.record.__name__}")
            stores.save_measurement(self.folder, measurement.name, made, self._key(measurement),
                                    time.perf_counter() - began)
        return [m.name for m in chosen]

    def load(self, name: str):
        """Return a saved measurement's record (its dataclass); raise Unfinished (naming the command that makes it)
        if it is missing or was made from other runs or parameters."""
        if self.measuring is not None and name not in self.measuring.uses:
            raise ValueError(f"measurement {self.measuring.name!r} of study {self.study.name!r} loads its study's "
                             f"measurement {name!r}, which its uses {list(self.measuring.uses)} do not name: declare "
                             f"it, so that its key holds that measurement's")
        measurement = self.study.measurement(name)
        state = self._state(measurement)
        if state != "up to date":
            raise Unfinished(f"study {self.study.name!r}: measurement {name!r} is {state}; make it with: "
                             f"{self.command()}")
        return stores.load_measurement(self.folder, name, measurement.record)

    def source(self, name: str) -> Path:
        """Return where a measurement is saved."""
        return stores.measurement_path(self.folder, self.study.measurement(name).name)

    def status(self) -> dict:
        """Return the study's state: per store its cells finished, partial and missing (by name), trials and wall
        time (a store in its folder that a measurement made: every cell it holds, as finished); per measurement
        "up to date", "missing" or "stale"."""
        paths = self.store_paths()
        result = {"stores": {}, "measurements": {}}
        for name, parts in self.configs().items():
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
        for name, path in self.made_stores().items():  # all a store a measurement made holds
            stored = stores.stored_cells(path)
            summaries = [stores.cell_summary(path, cell) for cell in stored]
            result["stores"][name] = {
                "path": path, "finished": stored, "partial": [], "missing": [],
                "trials": sum(s[1] for s in summaries), "minutes": max((s[2] for s in summaries), default=0) / 60}
        result["measurements"] = {m.name: self._state(m) for m in self.study.measurements}
        return result

    def made_stores(self) -> dict[str, Path]:
        """Return the stores in the study's folder that a measurement made (as robot_budget's fine-tuning), by their
        path under the folder."""
        grid_stores = {path.resolve() for path in self.store_paths().values()}
        return {path.relative_to(self.folder).as_posix(): path
                for path in (config_file.parent for config_file in sorted(self.folder.rglob(stores.CONFIG_FILE)))
                if path.resolve() not in grid_stores}

    def rules_state(self) -> dict[str, str]:
        """Return per existing store (a measurement's too) whether the rules that judge its runs (`rules_judging`)
        were fixed before they began: "fixed before its runs" where its first run recorded their digest as it is now,
        "changed after its runs began" where it recorded another, "not recorded" for a store begun before runs
        recorded it."""
        digest = rules_digest(rules_judging(self.study.name, self.profile))
        states = {}
        for name, path in (self.stores() | self.made_stores()).items():
            recorded = stores.first_run(path).get("rules")
            states[name] = ("not recorded" if recorded is None else "fixed before its runs" if recorded == digest
                            else "changed after its runs began")
        return states

    def finished(self) -> bool:
        """Return whether every cell has run to its iteration count and every measurement is up to date."""
        state = self.status()
        return (all(not row["partial"] and not row["missing"] for row in state["stores"].values())
                and all(value == "up to date" for value in state["measurements"].values()))

    def command(self) -> str:
        """Return the command line that finishes this study."""
        where = "" if self.data.resolve() == DATA.resolve() else f" --data {self.data}"
        return (f"python -m quadlearn{'' if self.profile == 'full' else f' --profile {self.profile}'} run "
                f"{self.study.name}{where}")

    def _key(self, measurement: Measurement) -> dict:
        """Return what a measurement is made from: its parameters, the config and the state of the stores it reads."""
        state = {}
        for name in (self.study.name, *measurement.reads):  # as declared (not `other`: this may be a measurement's)
            for store_name, path in study(name).bind(self.data, self.profile, self.overrides).store_paths().items():
                state[f"{name}/{store_name}"] = stores.store_state(path)
        used = stores.measurement_keys(self.folder)
        return {"profile": self.profile, "parameters": measurement.settings(self.profile, self.study.name),
                "config": _digest(key_settings(self.config)), "stores": _digest(state),
                "uses": _digest({name: used.get(name, {}).get("key") for name in measurement.uses})}

    def _state(self, measurement: Measurement) -> str:
        record = stores.measurement_keys(self.folder).get(measurement.name)
        if record is None or not stores.measurement_path(self.folder, measurement.name).exists():
            return "missing"
        return "up to date" if record["key"] == _json(self._key(measurement)) else "stale"


def _digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _json(value):
    return json.loads(json.dumps(value, default=str))


def in_profile(parts, config: Config, profile: str, overrides: Mapping | None = None, where: str = "a grid"
               ) -> tuple[Config, ...]:
    """Return grid configs made from the resolved `config` with the profile's values and the user's choice of cells
    (`grid.*` of `overrides`) over the settings a part sets itself; raise ValueError naming a user's override of any
    other setting a part sets (it is neither applied nor dropped: `where` names the grid in the message)."""
    profile_settings, overrides = PROFILES[check_profile(profile)].settings, dict(overrides or {})
    given = settings(config)
    chosen = []
    for part in parts:
        own = {name: value for name, value in settings(part).items() if value != given[name]}
        refused = sorted(name for name in own if not name.startswith("grid.")
                         and any(name == given_name or name.startswith(f"{given_name}.") for given_name in overrides))
        if refused:
            raise ValueError(f"{where} sets {', '.join(f'{name} = {own[name]!r}' for name in refused)} itself; the "
                             f"override of {'it' if len(refused) == 1 else 'them'} is refused (run the other studies "
                             f"without it)")
        chosen.append(override(part, {name: value for name, value in (profile_settings | overrides).items()
                                      if name in own}))
    return tuple(chosen)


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
    owned = {path.resolve() for entry in _REGISTRY.values() for path in entry.bind(data).store_paths().values()}
    folders = [(Path(data) / entry.folder).resolve() for entry in _REGISTRY.values()]
    return sorted(path.parent for path in Path(data).rglob(stores.CONFIG_FILE)
                  if path.parent.resolve() not in owned and not any(folder in path.parent.resolve().parents
                                                                    for folder in folders))


def verdict_rules(study: Study, profile: str = "full") -> tuple[tuple[Rule, ...], tuple[Definition, ...]]:
    """Return a study's rules and definitions under a profile (`Study.under`, else its own)."""
    return study.under.get(check_profile(profile), (study.rules, study.definitions))


def rules_judging(name: str, profile: str = "full") -> tuple[Rule | Definition, ...]:
    """Return every registered study's rules that compare runs of study `name` (a group of theirs names it, and
    under a profile it declares rules for, every rule of a study that is `name` or reads it), with those studies'
    definitions, under a profile."""
    judging = []
    for entry in _REGISTRY.values():
        rules, definitions = verdict_rules(entry, profile)
        # under a profile a study declares rules for, all its rules judge its own stores and those its measurements
        # read (a group may read another study's runs: a sweep's reference, the fall regime's blind crawl)
        judges = profile in entry.under and (entry.name == name or name in _reads(entry))
        mine = [rule for rule in rules if judges or name in (rule.a.study, rule.b.study)]
        judging += mine + (list(definitions) if mine or entry.name == name else [])
    return tuple(judging)


def _reads(study: Study) -> set[str]:
    """Return the studies a study's measurements read."""
    return {name for measurement in study.measurements for name in measurement.reads}


def status_table(data: str | Path = DATA, profile: str = "full"):
    """Return one row per study and store: cells finished, partial and missing, trials, wall time, whether the
    rules that judge it were fixed before its runs, measurements (and a row for each store that belongs to no study)."""
    import pandas as pd

    rows = []
    for name in in_reading_order():
        bound = _REGISTRY[name].bind(data, profile)
        state, rules = bound.status(), bound.rules_state()
        made = ", ".join(f"{m} ({s})" for m, s in state["measurements"].items())
        for store, row in state["stores"].items():
            rows.append({"study": name, "store": Path(row["path"]).relative_to(Path(data)).as_posix(),
                         "finished": len(row["finished"]), "partial": len(row["partial"]),
                         "missing": len(row["missing"]), "trials": row["trials"],
                         "wall time [min]": round(row["minutes"], 1), "rules": rules.get(store, ""),
                         "measurements": made})
            made = ""
        if not state["stores"]:
            rows.append({"study": name, "store": "(no grid)", "measurements": made})
    for path in unowned_stores(data):
        rows.append({"study": "(none: belongs to no study)", "store": path.relative_to(Path(data)).as_posix()})
    return pd.DataFrame(rows)
