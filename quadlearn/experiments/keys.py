"""How measurements name a grid's runs: typed keys, and their text, which the saved records hold as JSON keys.

    RunKey("HC1", "deterministic", 13)          "HC1/deterministic/13"     a run of a grid (a store's Cell)
    JournalName("HC1", "deterministic", 13)     "HC1__deterministic__13"   the file name of its journal
    BudgetKey("HC1", 13, 100)                   "HC1/13/100"               a run's pick at a budget of trials
    GridRun("crawl on a step", 13)              "crawl on a step, seed 13" a run of a named grid (one learner)

`str(key)` is a key's text; `parse` (`Key.parse`, the one place text becomes a key) is its inverse.
"""

from __future__ import annotations

import dataclasses
import re
from string import Formatter
from typing import ClassVar, Self, get_type_hints


class Key:
    """A run's name: a frozen dataclass's fields, written as FORM (a str.format pattern of its fields)."""

    FORM: ClassVar[str]

    def __str__(self) -> str:
        return self.FORM.format(**dataclasses.asdict(self))

    @classmethod
    def parse(cls, text: str) -> Self:
        """Return the key whose text is `text`; raise ValueError naming it and the form where it is not one."""
        pattern = "".join(re.escape(literal) + (f"(?P<{name}>.+?)" if name else "")
                          for literal, name, _, _ in Formatter().parse(cls.FORM))
        match, types = re.fullmatch(pattern, text), get_type_hints(cls)
        try:
            key = cls(**{name: types[name](value) for name, value in match.groupdict().items()}) if match else None
        except ValueError:
            key = None
        if key is None or str(key) != text:
            form = cls.FORM.format(**{field.name: f"<{field.name}>" for field in dataclasses.fields(cls)})
            raise ValueError(f"{text!r} is not a {cls.__name__}: expected {form!r}")
        return key


@dataclasses.dataclass(frozen=True)
class RunKey(Key):
    """A run of a grid: its learner, model kind and seed (a store's Cell)."""

    FORM: ClassVar[str] = "{learner}/{model}/{seed}"

    learner: str
    model: str
    seed: int


@dataclasses.dataclass(frozen=True)
class BudgetKey(Key):
    """A run's pick at a budget of trials (the robot-budget study's runs, all of one model)."""

    FORM: ClassVar[str] = "{learner}/{seed}/{budget}"

    learner: str
    seed: int
    budget: int


@dataclasses.dataclass(frozen=True)
class GridRun(Key):
    """A run of a named grid of one learner, by seed (the terrain-aware study's swept optima)."""

    FORM: ClassVar[str] = "{grid}, seed {seed}"

    grid: str
    seed: int


@dataclasses.dataclass(frozen=True)
class JournalName(RunKey):
    """A run's journal's file name in its store (quadlearn.experiments.store: `<name>.journal` under `cells/`)."""

    FORM: ClassVar[str] = "{learner}__{model}__{seed}"
