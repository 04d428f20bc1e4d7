"""What resuming a windowed TPE run costs: from its records with the points it evaluated (rebuilt, no asks) against
the same records without them (every recorded generation asked again), on an analytic bowl that costs next to
nothing to score, so the time is TPE's own.

    python benchmarks/tpe_resume.py [--generations 150] [--window 100] [--redraws 20]

Runs TPE (10 proposals a generation) for `generations`, keeps its records, then resumes each way once and prints
the seconds from the resume to its first new generation, and whether both resumed runs end where the uninterrupted
one does.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import DEFAULT
from quadlearn.learning.tpe import tpe
from quadlearn.simulation.gait import GaitParams

START = GaitParams.initial().to_array()
PEAK = START + np.array(DEFAULT.epsilon) * np.array([3, -4, 2, 5, -3, 2])


def bowl() -> FunctionModel:
    return FunctionModel(lambda x: 900 - (((x - PEAK) / np.array(DEFAULT.epsilon)) ** 2).sum(axis=1))


class Stop(Exception):
    """Ends a run from its checkpoint callback."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=150)
    parser.add_argument("--window", type=int, default=100)
    parser.add_argument("--redraws", type=int, default=20)
    args = parser.parse_args()
    batch, total = 10, 10 * (args.generations + 5)

    def run(**options):
        return tpe(bowl(), START, total, batch, 1, window=args.window, redraws=args.redraws, **options)

    records = []

    def keep(trace, record):
        records.append(json.loads(json.dumps(record)))
        if record["iteration"] == args.generations:
            raise Stop

    try:
        run(on_iteration=keep)
    except Stop:
        pass
    whole = run().policies
    for label, kept in (("points kept", records), ("replayed", [{k: v for k, v in r.items() if k != "points"}
                                                                  for r in records])):
        seconds, trace = resumed(run, kept)
        print(f"{label}: {seconds:.2f} s to the first new generation after {args.generations}; "
              f"ends as the uninterrupted run: {trace.policies == whole}")


def resumed(run, records: list[dict]):
    """Return the seconds from resuming `run` on `records` to its first new generation, and the finished trace."""
    began, first = time.perf_counter(), []
    trace = run(resume=records, on_iteration=lambda trace, record: first or first.append(time.perf_counter()))
    return first[0] - began, trace


if __name__ == "__main__":
    main()
