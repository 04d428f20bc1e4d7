"""The thesis grid (4 algorithms x 2 models x 1 seed) at a reduced iteration count, projected to 200 iterations.

    python benchmarks/grid.py [--iterations 10]

Runs the grid twice into temporary stores: all cells at once on one simulator with every core's thread, their
trials gathered into common batches (run_grid's local mode), and cells in parallel on a process pool of one
single-threaded simulator per core (what a Dask cluster does). Prints wall time, trials
simulated (search and measurement), trials/s against a bare mujoco.rollout measured in the same run, and the
projected wall time of the full 200-iteration single-seed grid (target: under 10 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

from throughput import bare_rollout, distinct_policies, round_times

import quadlearn as ql
from quadlearn.experiments.config import default_config, override

FULL_ITERATIONS = 200


def timed_grid(iterations: int, executor=None, threads=None) -> tuple[float, int]:
    """Return (wall seconds, trials simulated) of one grid run into a fresh temporary store."""
    config = override(default_config(), {"grid.seeds": [0], "search.iterations": iterations})
    with tempfile.TemporaryDirectory() as store:
        start = time.perf_counter()
        ql.run_grid(config, store, executor, threads=threads, progress=False)
        seconds = time.perf_counter() - start
        table = ql.load_grid(store)
    return seconds, int(table.new_trials.sum() + table.measure_trials.sum())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=10)
    args = parser.parse_args()
    cores = os.cpu_count() or 1
    policies = distinct_policies(64)
    with ql.Simulator() as sim:
        bare = bare_rollout(sim, policies)
        rates = [len(policies) / round_times([bare], 3).min()]
        runs = {"all cells batched, one simulator": timed_grid(args.iterations)}
        rates.append(len(policies) / round_times([bare], 3).min())
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(cores, mp_context=spawn) as pool:
            runs[f"{cores} processes, 1 thread each"] = timed_grid(args.iterations, pool, threads=1)
        rates.append(len(policies) / round_times([bare], 3).min())
    low, high = min(rates), max(rates)
    print(f"bare mujoco.rollout limit, measured before, between and after: {low:.1f} to {high:.1f} trials/s "
          f"({cores} threads, 64 trials of 10.5 s)")
    for name, (seconds, trials) in runs.items():
        rate = trials / seconds
        projected = seconds * FULL_ITERATIONS / args.iterations / 60
        print(f"{name:34s} {args.iterations} iterations: {seconds:6.1f} s, {trials} trials, {rate:5.1f} trials/s "
              f"({rate / high:.2f} to {rate / low:.2f} of bare rollout); 200 iterations projected: {projected:.1f} min")


if __name__ == "__main__":
    main()
