"""The project's command line.

    python -m quadlearn                          # the main job: every notebook through papermill, writing figures/
    python -m quadlearn run STUDY [--setting V]  # run (resume) a study's grids, then make its missing measurements
    python -m quadlearn run all                  # every study, in the order they read each other
    python -m quadlearn run STUDY --measure NAME # its grids, then only the named measurements (made afresh)
    python -m quadlearn status                   # every study: cells finished / partial / missing, measurements
    python -m quadlearn report [NOTEBOOK ...]    # the notebooks through papermill (the main job names none)

`run` takes every setting of the config as a flag (`--simulator.noise 0.05`); a study run with changed settings
needs its own data folder (`--data runs/noise5`): a store made by another config is refused. Bad input prints one
line naming it and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys

from quadlearn.experiments.__main__ import Parser, add_setting_flags
from quadlearn.experiments.config import PROFILES
from quadlearn.experiments.grid import DamagedCells


def parser() -> argparse.ArgumentParser:
    """Return the command line's parser: the subcommands run, status and report."""
    from quadlearn.studies import DATA, STUDIES

    top = Parser(prog="python -m quadlearn", description=__doc__.splitlines()[0], allow_abbrev=False)
    commands = top.add_subparsers(dest="command", parser_class=Parser)
    run = commands.add_parser("run", help="run (resume) a study, then make its missing measurements",
                              allow_abbrev=False)
    run.add_argument("study", help=f"one of {', '.join(STUDIES)}, or all")
    run.add_argument("--data", default=str(DATA), help="the folder of the studies' stores (default: figures/studies)")
    run.add_argument("--profile", choices=list(PROFILES), default="full",
                     help="'quick' shrinks the trial length, iterations and seeds (its overrides come first)")
    run.add_argument("--no-progress", action="store_true", help="no progress bars")
    run.add_argument("--runs-only", action="store_true", help="run (resume) the grids only, no measurement")
    run.add_argument("--measure", nargs="+", metavar="NAME",
                     help="after the grids, make only these measurements of the study (afresh, even if up to date)")
    add_setting_flags(run)
    status = commands.add_parser("status", help="every study's cells and measurements")
    status.add_argument("--data", default=str(DATA), help="the folder of the studies' stores (default: figures/studies)")
    report = commands.add_parser("report", help="run notebooks through papermill")
    report.add_argument("names", nargs="*", help="notebook stems (default: all, the main job)")
    report.add_argument("--profile", choices=list(PROFILES), default="full")
    top.add_argument("--profile", choices=list(PROFILES), default="full", help="the main job's profile")
    return top


def main(argv: list[str] | None = None) -> None:
    """Parse the command line and do what it says; bad input exits with status 2 and one line naming it."""
    from quadlearn.studies import STUDIES, Unfinished, registry

    parse = parser()
    args = parse.parse_args(argv)
    try:
        if args.command == "run":
            chosen = {name: value for name, value in vars(args).items() if "." in name and value is not None}
            names = registry.in_reading_order() if args.study == "all" else [registry.study(args.study).name]
            if args.measure and (args.runs_only or args.study == "all"):
                raise ValueError("--measure names measurements of one study; give a study, not 'all', and not "
                                 "--runs-only beside it")
            bound = {name: STUDIES[name].bind(args.data, args.profile, chosen) for name in names}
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
            print(registry.status_table(args.data).to_markdown(index=False))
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
