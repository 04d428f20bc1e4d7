"""The project's command line.

    python -m quadlearn                          # the main job: every notebook through papermill, writing figures/
    python -m quadlearn run STUDY [--setting V]  # run (resume) a study's grids, then make its missing measurements
    python -m quadlearn run all                  # every study, in the order they read each other
    python -m quadlearn run STUDY --measure NAME # its grids, then only the named measurements (made afresh)
    python -m quadlearn status                   # every study: cells finished / partial / missing, measurements
    python -m quadlearn report [NOTEBOOK ...]    # the notebooks through papermill (the main job names none)
    python -m quadlearn grid --store PATH        # one grid into one store, outside any study (a damaged cell's rebuild)
    python -m quadlearn --profile quick COMMAND  # the quick profile: short trials, few iterations, one seed

`run` and `grid` take every setting of the config as a flag (`--simulator.noise 0.05`); a study run with changed
settings needs its own data folder (`--data runs/noise5`): a store made by another config is refused. Bad input
prints one line naming it and exits with status 2.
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
    """Return the command line's parser: --profile, then the subcommands run, status, report and grid."""
    from quadlearn.studies import DATA, STUDIES

    top = Parser(prog="python -m quadlearn", description=__doc__.splitlines()[0], allow_abbrev=False)
    top.add_argument("--profile", choices=list(PROFILES), default="full",
                     help="'quick' shrinks the trial length, iterations and seeds of every command (its overrides "
                          "come before a command's settings)")
    commands = top.add_subparsers(dest="command", parser_class=Parser)
    run = commands.add_parser("run", help="run (resume) a study, then make its missing measurements",
                              allow_abbrev=False)
    run.add_argument("study", help=f"one of {', '.join(STUDIES)}, or all")
    run.add_argument("--data", default=str(DATA), help="the folder of the studies' stores (default: figures/studies)")
    run.add_argument("--no-progress", action="store_true", help="no progress bars")
    run.add_argument("--runs-only", action="store_true", help="run (resume) the grids only, no measurement")
    run.add_argument("--measure", nargs="+", metavar="NAME",
                     help="after the grids, make only these measurements of the study (afresh, even if up to date)")
    add_setting_flags(run)
    status = commands.add_parser("status", help="every study's cells and measurements")
    status.add_argument("--data", default=str(DATA), help="the folder of the studies' stores (default: figures/studies)")
    report = commands.add_parser("report", help="run notebooks through papermill")
    report.add_argument("names", nargs="*", help="notebook stems (default: all, the main job)")
    grid = commands.add_parser("grid", help="run (resume) one grid into a store, outside any study",
                               allow_abbrev=False)
    grid.add_argument("--store", required=True, help="the store folder (created, or resumed if it exists)")
    grid.add_argument("--threads", type=int, default=None, help="simulation threads (default: every core)")
    grid.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_setting_flags(grid)
    return top


def main(argv: list[str] | None = None) -> None:
    """Parse the command line and do what it says; bad input exits with status 2 and one line naming it."""
    from quadlearn.analysis import registry
    from quadlearn.studies import STUDIES, Unfinished

    parse = parser()
    args = parse.parse_args(argv)
    chosen = {name: value for name, value in vars(args).items() if "." in name and value is not None}
    try:
        if args.command == "run":
            names = registry.in_reading_order() if args.study == "all" else [registry.study(args.study).name]
            if args.measure and (args.runs_only or args.study == "all"):
                raise ValueError("--measure names measurements of one study; give a study, not 'all', and not "
                                 "--runs-only beside it")
            bound = {name: STUDIES[name].bind(args.data, args.profile, chosen) for name in names}
            for study in bound.values():
                study.configs()  # an override that a study's grid refuses fails here, before anything runs
            progress = not args.no_progress
            if args.measure:
                study = bound[names[0]]
                for name in args.measure:
                    study.study.measurement(name)  # an unknown name fails before anything runs
                study.run(progress=progress, measure=False)
                study.measure(names=args.measure, progress=progress)
                return
            for study in bound.values():  # every study's runs and fresh trials, then every timing on an idle machine
                study.run(progress=progress, measure=False)
                if not args.runs_only:
                    study.measure(progress=progress, timing=False)
            for study in [] if args.runs_only else bound.values():
                study.measure(progress=progress, timing=True)
        elif args.command == "status":
            print(registry.status_table(args.data, args.profile).to_markdown(index=False))
        elif args.command == "grid":
            run_grid(base_config(args.profile, chosen), args.store, threads=args.threads,
                     progress=not args.no_progress)
        else:
            from quadlearn import notebook_runner  # papermill: the "reports" extra

            notebook_runner.main(getattr(args, "names", None) or [], args.profile)
    except DamagedCells as error:
        sys.exit(f"{parse.prog}: damaged cells (the others have run):\n{error}")
    except Unfinished as error:
        sys.exit(f"{parse.prog}: {error}")
    except ValueError as error:
        parse.error(str(error))


if __name__ == "__main__":
    main()
