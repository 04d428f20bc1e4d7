"""Run (or resume) a grid into a store from the command line; every setting of the config is a flag.

    python -m quadlearn.experiments --store figures/studies/grid            # chapter 5's grid
    python -m quadlearn.experiments --store runs/noise5 --simulator.noise 0.05 --grid.seeds 0 1 2
    python -m quadlearn.experiments --help                               # every setting, with its default

A bad setting, or a store made by another config, prints one line naming it and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
import typing

from quadlearn.experiments.config import (
    CELL_SETTINGS,
    PROFILES,
    base_config,
    default_config,
    setting_help,
    setting_types,
    settings,
)
from quadlearn.experiments.grid import DamagedCells, run_grid


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_setting_flags(parse: argparse.ArgumentParser) -> None:
    """Add one flag per setting of the config (but those a grid sets per cell), with its meaning and default."""
    defaults, meanings = settings(default_config()), setting_help()
    for name, kind in setting_types().items():
        if name in CELL_SETTINGS:
            continue  # the grid sets them per cell (--grid.learners, --grid.models)
        many = typing.get_origin(kind) is tuple
        shown = " ".join(map(str, defaults[name])) if many else defaults[name]
        parse.add_argument(f"--{name}", nargs="+" if many else None, default=None, metavar="VALUE",
                           help=f"{meanings[name]} (default: {shown})".lstrip())


def parser() -> argparse.ArgumentParser:
    """Return the command line's parser: --store, --profile, --threads and one flag per setting."""
    parse = Parser(prog="python -m quadlearn.experiments", description=__doc__.splitlines()[0], allow_abbrev=False)
    parse.add_argument("--store", required=True, help="the store folder (created, or resumed if it exists)")
    parse.add_argument("--profile", choices=list(PROFILES), default="full",
                       help="'quick' shrinks the trial length, iterations and seeds (its overrides come first)")
    parse.add_argument("--threads", type=int, default=None, help="simulation threads (default: every core)")
    parse.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_setting_flags(parse)
    return parse


def main(argv: list[str] | None = None) -> None:
    """Parse the command line, run the grid, and report a bad setting in one line (exit status 2)."""
    parse = parser()
    args = parse.parse_args(argv)
    chosen = {name: value for name, value in vars(args).items() if "." in name and value is not None}
    try:
        config = base_config(args.profile, chosen)
        run_grid(config, args.store, threads=args.threads, progress=not args.no_progress)
    except DamagedCells as error:
        sys.exit(f"{parse.prog}: damaged cells (the others have run):\n{error}")
    except ValueError as error:
        parse.error(str(error))


if __name__ == "__main__":
    main()
