"""Throughput of DeterministicModel.evaluate against a bare mujoco.rollout of the same trials, in one run.

    python benchmarks/throughput.py [--policies 64] [--repeats 3]

Both sides simulate the same 64 distinct ten-second trials (same model, start states and noisy controls) on
the same number of threads; the ratio says how much of the time goes to the physics rather than to quadlearn's
Python (gait, IK, noise, scoring). The best of `repeats` timings is kept for each side.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from mujoco import rollout

import quadlearn as ql

THESIS_GRID_TRIALS = 24_000  # 4 algorithms x 2 models x 200 iterations x ~15 trials (thesis chapter 5)


def distinct_policies(count: int, seed: int = 0) -> np.ndarray:
    """Return `count` distinct policies near the initial gait (one epsilon step in random directions)."""
    rng = np.random.default_rng(seed)
    steps = rng.integers(-1, 2, size=(count, 6)) * ql.GaitParams.EPSILON.to_array()
    steps[:, 1] += np.arange(count) * 1e-4  # distinct even where the random steps coincide
    return ql.GaitParams.initial().to_array() + steps


def best_time(function, repeats: int) -> float:
    """Return the shortest wall time of `repeats` calls of `function`."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policies", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    sim = ql.Simulator(duration=10.0, noise=0.03)
    policies = distinct_policies(args.policies)
    scenario_seed = ql.DeterministicModel(sim, seed=0, scenarios=1).scenario_seeds

    def evaluate() -> None:
        model = ql.DeterministicModel(sim, seed=0, scenarios=1)  # empty memo table: every policy is simulated
        model.evaluate(policies)
        assert model.trials_run == len(policies) and model.cache_hits == 0

    controls, starts, _ = sim.plan(policies)
    controls = np.clip(controls + sim.noise_for(np.repeat(scenario_seed, len(policies))),
                       *sim.model.actuator_ctrlrange.T)
    datas = [mujoco.MjData(sim.model) for _ in range(sim.nthread)]
    with rollout.Rollout(nthread=sim.nthread) as pool:
        bare_time = best_time(lambda: pool.rollout(sim.model, datas, starts, controls), args.repeats)
    evaluate_time = best_time(evaluate, args.repeats)
    sim.close()

    trials = len(policies)
    evaluate_rate, bare_rate = trials / evaluate_time, trials / bare_time
    print(f"trials: {trials} distinct policies x 1 scenario, {sim.nstep} steps each "
          f"({sim.settle:.1f} s settle + {sim.duration:.0f} s trial at {sim.timestep * 1000:.0f} ms), "
          f"{sim.nthread} threads, best of {args.repeats}")
    print(f"bare mujoco.rollout:        {bare_rate:7.2f} trials/s  {bare_rate * sim.nstep:9.0f} steps/s")
    print(f"DeterministicModel.evaluate:{evaluate_rate:7.2f} trials/s  {evaluate_rate * sim.nstep:9.0f} steps/s")
    print(f"ratio evaluate / bare:      {evaluate_rate / bare_rate:7.3f}  (target >= 0.9)")
    print(f"thesis grid ({THESIS_GRID_TRIALS} trials) projected: {THESIS_GRID_TRIALS / evaluate_rate / 60:.1f} min")


if __name__ == "__main__":
    main()
