"""The thesis grid (4 algorithms x 2 models x 1 seed) at a reduced iteration count, projected to 200 iterations.

    python benchmarks/grid_throughput.py [--iterations 20] [any setting flag of python -m quadlearn run]

Runs the grid twice into temporary stores: all cells at once on one simulator with every core's thread, their
trials gathered into common batches (run_grid's local mode), and cells in parallel on a process pool of one
single-threaded simulator per core (what a Dask cluster does). Prints wall time, trials simulated (search and
measurement), trials/s against two bare mujoco.rollout references measured in the same run, and the projected
wall time of the full 200-iteration single-seed grid:
- the same trials the batched grid simulated, replayed bare in batches of 64 (controls prepared untimed): the
  physics limit of exactly this work; and
- 64 trials near the initial gait (throughput.py's reference), before, between and after the grids.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from typing import ClassVar

import mujoco
import numpy as np
from mujoco import rollout
from throughput import bare_rollout, distinct_policies, round_times

import quadlearn as ql
from quadlearn.__main__ import add_setting_flags
from quadlearn.experiments import grid
from quadlearn.experiments.config import Config, base_config, override

FULL_ITERATIONS = 200
BARE_BATCH = 64


class RecordingSimulator(ql.Simulator):
    """A Simulator that keeps every (policies, seeds) it was asked to run, for the bare replay."""

    asked: ClassVar[list] = []

    def run(self, policies, seeds, record: bool = False):
        RecordingSimulator.asked.append((np.array(policies, dtype=float), np.asarray(seeds)))
        return super().run(policies, seeds, record)


def timed_grid(config: Config, iterations: int, executor=None, threads=None) -> tuple[float, int]:
    """Return (wall seconds, trials simulated) of one grid run of `config` into a fresh temporary store."""
    config = override(config, {"grid.seeds": [0], "search.iterations": iterations})
    with tempfile.TemporaryDirectory() as store:
        start = time.perf_counter()
        ql.run_grid(config, store, executor, threads=threads, progress=False)
        seconds = time.perf_counter() - start
        table = ql.load_grid(store)
    return seconds, int(table.new_trials.sum() + table.measure_trials.sum())


def replay_seconds(sim: ql.Simulator, asked: list) -> float:
    """Return the wall time of a bare mujoco.rollout of the asked trials in batches of BARE_BATCH."""
    policies = np.concatenate([p for p, _ in asked])
    seeds = np.concatenate([s for _, s in asked])
    datas = [mujoco.MjData(sim.model) for _ in range(sim.nthread)]
    pool = rollout.Rollout(nthread=sim.nthread)
    batches = []
    for i in range(0, len(policies), BARE_BATCH):
        plan = sim.plan(policies[i : i + BARE_BATCH])
        controls = np.clip(plan.controls + sim.noise_for(seeds[i : i + BARE_BATCH]), *sim.model.actuator_ctrlrange.T)
        batches.append((plan.starts, controls))
    start = time.perf_counter()
    for starts, controls in batches:
        pool.rollout(sim.model, datas, starts, controls, chunk_size=1)
    seconds = time.perf_counter() - start
    pool.close()
    return seconds


def grid_arguments(description: str) -> tuple[Config, int]:
    """Return the config the command line's setting flags give (python -m quadlearn run's) and --iterations."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--iterations", type=int, default=20)
    add_setting_flags(parser)
    args = parser.parse_args()
    flags = {name: value for name, value in vars(args).items() if "." in name and value is not None}
    return base_config("full", flags), args.iterations


def main() -> None:
    config, iterations = grid_arguments(__doc__.splitlines()[0])
    cores = os.cpu_count() or 1
    policies = distinct_policies(64)
    with ql.Simulator(config.simulator) as sim:
        bare = bare_rollout(sim, policies)
        rates = [len(policies) / round_times([bare], 3).min()]
        grid.Simulator = RecordingSimulator
        runs = {"all cells batched, one simulator": timed_grid(config, iterations)}
        grid.Simulator = ql.Simulator
        replay = replay_seconds(sim, RecordingSimulator.asked)
        rates.append(len(policies) / round_times([bare], 3).min())
        spawn = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(cores, mp_context=spawn) as pool:
            runs[f"{cores} processes, 1 thread each"] = timed_grid(config, iterations, pool, threads=1)
        rates.append(len(policies) / round_times([bare], 3).min())
    low, high = min(rates), max(rates)
    seconds, trials = runs["all cells batched, one simulator"]
    print(f"bare mujoco.rollout near the initial gait, before, between and after: {low:.1f} to {high:.1f} trials/s "
          f"({cores} threads, 64 trials of 10.5 s)")
    print(f"bare replay of the batched grid's own {trials} trials: {trials / replay:.1f} trials/s; "
          f"the batched grid reaches {replay / seconds:.3f} of it")
    for name, (seconds, trials) in runs.items():
        rate = trials / seconds
        projected = seconds * FULL_ITERATIONS / iterations / 60
        print(f"{name:34s} {iterations} iterations: {seconds:6.1f} s, {trials} trials, {rate:5.1f} trials/s "
              f"({rate / high:.2f} to {rate / low:.2f} of the initial-gait rollout); 200 iterations projected: "
              f"{projected:.1f} min")


if __name__ == "__main__":
    main()
