"""Throughput of DeterministicModel.evaluate against a bare mujoco.rollout of the same trials, in one run.

    python benchmarks/throughput.py [--policies 64] [--repeats 5]

Two sets of policies: walking gaits (one epsilon step around the start) and random policies of the box (many of
them stumble, fall or ask beyond the legs' reach). For each, both sides simulate the same 64 distinct ten-second
trials (same model, start states and noisy controls) on the same number of threads, timed in alternation. The printed rates are each side's best round; the ratio is
the median over rounds of the two timings taken side by side, which a drifting host speed does not bias. It
says how much of the time goes to the physics rather than to quadlearn's Python (gait, IK, noise, scoring), and
so does the share of evaluate's wall time that cProfile finds inside the rollout call.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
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


def random_policies(count: int, seed: int = 0) -> np.ndarray:
    """Return `count` policies drawn uniformly from the box (GaitParams.LOWER to UPPER)."""
    low, high = ql.GaitParams.LOWER.to_array(), ql.GaitParams.UPPER.to_array()
    return np.random.default_rng(seed).uniform(low, high, size=(count, len(low)))


def round_times(functions: list, repeats: int) -> np.ndarray:
    """Return wall times (repeats, len(functions)), calling the functions in turn in each round (interleaved).

    Interleaving keeps a drift in the machine's speed (a shared host) from favouring one side.
    """
    times = np.zeros((repeats, len(functions)))
    for r in range(repeats):
        for k, function in enumerate(functions):
            start = time.perf_counter()
            function()
            times[r, k] = time.perf_counter() - start
    return times


def bare_rollout(sim: ql.Simulator, policies: np.ndarray):
    """Return a function that runs a bare mujoco.rollout of these policies' trials (same states, noisy controls)."""
    seeds = np.repeat(ql.DeterministicModel(sim, seed=0, scenarios=1).scenario_seeds, len(policies))
    plan = sim.plan(policies)
    controls, starts = plan.controls, plan.starts
    controls = np.clip(controls + sim.noise_for(seeds), *sim.model.actuator_ctrlrange.T)
    datas = [mujoco.MjData(sim.model) for _ in range(sim.nthread)]
    pool = rollout.Rollout(nthread=sim.nthread)
    return lambda: pool.rollout(sim.model, datas, starts, controls)


def rollout_share(function, repeats: int) -> float:
    """Return the share of `function`'s wall time spent inside mujoco.rollout's C++ call (by cProfile)."""
    profile = cProfile.Profile()
    start = time.perf_counter()
    for _ in range(repeats):
        profile.runcall(function)
    wall = time.perf_counter() - start
    stats = pstats.Stats(profile).stats
    inside = sum(entry[2] for (_, _, name), entry in stats.items() if "mujoco._rollout.rollout" in name)
    return inside / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policies", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    sim = ql.Simulator(duration=10.0, noise=0.03)
    print(f"trials: {args.policies} distinct policies x 1 scenario, {sim.nstep} steps each "
          f"({sim.config.settle:.1f} s settle + {sim.duration:.0f} s trial at {sim.timestep * 1000:.0f} ms), "
          f"{sim.nthread} threads, best of {args.repeats} interleaved rounds")
    for name, policies in (("walking gaits", distinct_policies(args.policies)),
                           ("random policies of the box", random_policies(args.policies))):
        compare(sim, name, policies, args.repeats)
    sim.close()


def compare(sim: ql.Simulator, name: str, policies: np.ndarray, repeats: int) -> None:
    """Time evaluate against the bare rollout of the same trials and print the rates, their ratio and the share."""

    def evaluate() -> None:
        model = ql.DeterministicModel(sim, seed=0, scenarios=1)  # empty memo table: every policy is simulated
        model.evaluate(policies)
        assert model.trials_run == len(policies) and model.cache_hits == 0

    times = round_times([bare_rollout(sim, policies), evaluate], repeats)
    bare_rate, evaluate_rate = len(policies) / times.min(axis=0)
    ratios = times[:, 0] / times[:, 1]  # per round: the two measured side by side
    share = rollout_share(evaluate, 2)
    print(f"{name}:")
    print(f"  bare mujoco.rollout:         {bare_rate:7.2f} trials/s  {bare_rate * sim.nstep:9.0f} steps/s")
    print(f"  DeterministicModel.evaluate: {evaluate_rate:7.2f} trials/s  {evaluate_rate * sim.nstep:9.0f} steps/s")
    print(f"  ratio evaluate / bare:       {np.median(ratios):7.3f}  median of {repeats} rounds "
          f"(range {ratios.min():.3f} to {ratios.max():.3f}; target >= 0.9)")
    print(f"  share of evaluate's wall time inside mujoco.rollout: {share:.3f} (the rest is quadlearn's Python; "
          f"target >= 0.95)")
    print(f"  thesis grid ({THESIS_GRID_TRIALS} trials) projected: {THESIS_GRID_TRIALS / evaluate_rate / 60:.1f} min")


if __name__ == "__main__":
    main()
