"""Where a batched grid's time goes outside mujoco.rollout: CPU time per stage, and the batches' sizes.

    python benchmarks/grid_profile.py [--iterations 20] [any setting flag of python -m quadlearn run]

Runs the thesis grid (4 algorithms x 2 models x 1 seed) once into a temporary store, all cells batched on one
simulator (run_grid's local mode), with each stage below timed in the thread that runs it (`time.thread_time`, so
a second program on the machine inflates the wall time but hardly these): the searches' checks of their candidates
(`Simulator.reachable`, then `Simulator.demands`: the inverse kinematics of each new candidate's whole cycle,
`Simulator._path`), the plan of each batch, its noise and saturation, its scoring, and the wall time inside
`mujoco.rollout`. While the searches compute and a batch is planned or scored, one core works and the rollout's
others wait, so a stage's CPU time over the grid's wall time is about the share a faster stage could win back.
Also printed: the sizes of the rollout batches and how many of the threads' trial slots a batch's last round
leaves idle.
"""

from __future__ import annotations

import collections
import functools
import tempfile
import time

import numpy as np
from grid_throughput import grid_arguments

import quadlearn as ql
from quadlearn.experiments.config import override
from quadlearn.simulation import trial

STAGES = ("reachable", "demands", "_path", "plan", "add_noise", "_saturated", "_score")
ROLLOUT = "mujoco.rollout (wall)"


def timed(owner, name: str, cpu: collections.Counter, calls: collections.Counter) -> None:
    """Wrap `owner.name` so that each call adds its thread's CPU time to cpu[name]."""
    function = getattr(owner, name)

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        began = time.thread_time()
        try:
            return function(*args, **kwargs)
        finally:
            cpu[name] += time.thread_time() - began
            calls[name] += 1

    setattr(owner, name, wrapper)


def main() -> None:
    config, iterations = grid_arguments(__doc__.splitlines()[0])
    config = override(config, {"grid.seeds": [0], "search.iterations": iterations})
    cpu, calls, sizes = collections.Counter(), collections.Counter(), []
    for name in STAGES:
        timed(trial.Simulator, name, cpu, calls)
    bare = trial.rollout.Rollout.rollout

    def rollout(self, model, data, starts, *rest, **kwargs):
        sizes.append(len(starts))
        began = time.perf_counter()
        try:
            return bare(self, model, data, starts, *rest, **kwargs)
        finally:
            cpu[ROLLOUT] += time.perf_counter() - began
            calls[ROLLOUT] += 1

    trial.rollout.Rollout.rollout = rollout
    with tempfile.TemporaryDirectory() as store:
        began, process = time.perf_counter(), time.process_time()
        ql.run_grid(config, store, progress=False)
        wall, process = time.perf_counter() - began, time.process_time() - process
    print(f"grid of {iterations} iterations: {wall:.1f} s wall, {process:.1f} s CPU of the process")
    print(f"{'stage':24s} {'calls':>7s} {'CPU s':>8s} {'of the wall':>12s}")
    for name in (*STAGES, ROLLOUT):
        print(f"{name:24s} {calls[name]:7d} {cpu[name]:8.2f} {cpu[name] / wall:12.1%}")
    print("  (a stage's CPU includes the stages it calls: reachable calls demands, demands and plan call _path)")
    sizes = np.array(sizes)
    with trial.Simulator(config.simulator) as sim:
        threads = sim.nthread
    rounds = -(-sizes // threads)
    idle = (rounds * threads - sizes).sum() / (rounds * threads).sum()
    print(f"rollout batches: {len(sizes)}, trials per batch median {np.median(sizes):.0f} (min {sizes.min()}, "
          f"max {sizes.max()}); a batch's last round leaves {idle:.1%} of the {threads} threads' trial slots idle")


if __name__ == "__main__":
    main()
