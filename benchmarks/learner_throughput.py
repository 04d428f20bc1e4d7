"""Trials per second of each learner of the registry on the same budget, measured in one run, in alternation.

    python benchmarks/learner_throughput.py [--learners HC1 CMA CMA-NH TPE] [--iterations 8] [--seeds 4] [--rounds 2]

Each round runs, for every learner in turn, a batched grid of `seeds` cells on the nondeterministic model for
`iterations` iterations (generations) of 10 trials, into a temporary store, and prints its trials per second
and the ratio to the first learner's in the same round (issue 11's target: at least 0.9 of HC1's), beside a bare
mujoco.rollout of 64 trials near the initial gait measured in the same run.
"""

from __future__ import annotations

import argparse
import tempfile
import time

from throughput import bare_rollout, distinct_policies, round_times

import quadlearn as ql
from quadlearn.experiments.config import default_config, override


def rate(learner: str, iterations: int, seeds: int) -> float:
    """Return the trials per second of one batched grid of this learner."""
    config = override(default_config(), {"grid.learners": [learner], "grid.models": ["nondeterministic"],
                                         "grid.seeds": list(range(seeds)), "search.iterations": iterations})
    with tempfile.TemporaryDirectory() as store:
        start = time.perf_counter()
        traces = ql.run_grid(config, store, progress=False)
        seconds = time.perf_counter() - start
    return sum(sum(t.new_trials) + sum(t.measure_trials) for t in traces.values()) / seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--learners", nargs="+", default=["HC1", "CMA", "CMA-NH", "TPE"])
    parser.add_argument("--iterations", type=int, default=8)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    with ql.Simulator() as sim:
        bare = len(distinct_policies(64)) / round_times([bare_rollout(sim, distinct_policies(64))], 3).min()
    print(f"bare mujoco.rollout near the initial gait: {bare:.1f} trials/s")
    for r in range(args.rounds):
        rates = {learner: rate(learner, args.iterations, args.seeds) for learner in args.learners}
        first = rates[args.learners[0]]
        print(f"round {r + 1}: " + "; ".join(f"{name} {value:.1f} trials/s ({value / first:.2f} of "
                                             f"{args.learners[0]}, {value / bare:.2f} of bare)"
                                             for name, value in rates.items()))


if __name__ == "__main__":
    main()
