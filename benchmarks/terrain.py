"""Trials per second on each kind of terrain against flat ground, measured in one run, in alternation.

    python benchmarks/terrain.py [--policies 64] [--repeats 3]

Each terrain gets its own Simulator; every round runs, in turn, a bare mujoco.rollout of the flat trials and the
nondeterministic model's evaluate of the same 64 distinct policies on every terrain (fresh seeds, so with
variants the trials spread over the fields). Prints each terrain's best round, its median ratio to flat over
the rounds (issue 12's target: at least 0.9) and flat's ratio to the bare rollout.
"""

from __future__ import annotations

import argparse

import numpy as np
from throughput import bare_rollout, distinct_policies, round_times

import quadlearn as ql

TERRAINS = {
    "flat": ql.Terrain(),
    "bumps 15 cm": ql.Terrain("bumps", height=0.15),
    "bumps 15 cm, 8 variants": ql.Terrain("bumps", height=0.15, variants=8),
    "step 10 cm": ql.Terrain("step", height=0.10, distance=1.0),
    "bar 10 cm": ql.Terrain("bar", height=0.10, distance=1.0),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policies", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    policies = distinct_policies(args.policies)
    sims = {name: ql.Simulator(terrain=terrain) for name, terrain in TERRAINS.items()}

    def evaluate(sim):
        model = ql.NondeterministicModel(sim, seed=0)
        return lambda: model.evaluate(policies)

    times = round_times([bare_rollout(sims["flat"], policies)] + [evaluate(sim) for sim in sims.values()],
                        args.repeats)
    for sim in sims.values():
        sim.close()
    rates = len(policies) / times.min(axis=0)
    print(f"{len(policies)} distinct policies, best of {args.repeats} interleaved rounds, "
          f"{sims['flat'].nthread} threads")
    print(f"bare mujoco.rollout (flat): {rates[0]:7.2f} trials/s")
    for k, name in enumerate(TERRAINS, start=1):
        ratio = np.median(times[:, 1] / times[:, k])
        print(f"{name:26s}{rates[k]:7.2f} trials/s  {ratio:.3f} of flat  "
              f"({rates[k] / rates[0]:.3f} of the bare flat rollout)")


if __name__ == "__main__":
    main()
