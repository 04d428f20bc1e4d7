"""What the terrain-aware crawl costs: trials per second of the blind crawl, the terrain-aware crawl open loop and
the terrain-aware crawl replanned every half second (both with the sway's lag made up, `gait.SWAY_LAG`), on
flat ground and on a step, in one run, in alternation, with a bare mujoco.rollout of the blind crawl's trials on
flat ground as the yardstick.

    python benchmarks/terrain_aware_throughput.py [--policies 64] [--repeats 3] [--height 0.12]

The policies are distinct walking gaits near the start (throughput.distinct_policies); each design and ground gets
its own Simulator (the default space: soft control limits, derived sway and neutral point). Prints each one's best
round, its median ratio to the bare rollout over the rounds and, on the step, the share of trials whose torso got `quadlearn.analysis.rough_ground.PAST` beyond the step's face in the
ten-second trial.
"""

from __future__ import annotations

import argparse

import numpy as np
from throughput import bare_rollout, distinct_policies, round_times

import quadlearn as ql
from quadlearn.analysis.rough_ground import PAST
from quadlearn.simulation.gait import SWAY_LAG

DESIGNS = {"blind": {}, "terrain-aware, open loop": {"terrain_aware": True, "sway_lag": SWAY_LAG, "replan_every": None},
           "terrain-aware, replanned": {"terrain_aware": True, "sway_lag": SWAY_LAG}}


def simulator(design: dict, terrain: ql.Terrain) -> ql.Simulator:
    """Return a simulator of the new space with a gait design's changes, on `terrain`."""
    return ql.Simulator(ql.SimulatorConfig(gait=ql.GaitDesign(**design), terrain=terrain))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policies", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--height", type=float, default=0.12)
    args = parser.parse_args()

    policies = distinct_policies(args.policies)
    step = ql.Terrain("step", height=args.height, distance=1.0)
    grounds = {"flat": ql.Terrain(), f"step {args.height:g} m": step}
    sims = {(design, ground): simulator(changes, terrain) for design, changes in DESIGNS.items()
            for ground, terrain in grounds.items()}
    seeds = np.arange(len(policies))
    outcomes = {}

    def evaluate(key):
        def run():
            outcomes[key] = sims[key].run(policies, seeds)
        return run

    keys = list(sims)
    times = round_times([bare_rollout(sims[keys[0]], policies), *map(evaluate, keys)], args.repeats)
    rates = len(policies) / times.min(axis=0)
    print(f"{len(policies)} distinct walking gaits, {sims[keys[0]].nthread} threads, best of {args.repeats} "
          f"interleaved rounds")
    print(f"  bare mujoco.rollout (blind, flat): {rates[0]:7.2f} trials/s")
    for k, (design, ground) in enumerate(keys, start=1):
        ratio = np.median(times[:, 0] / times[:, k])
        line = f"  {design + ', ' + ground + ':':42s} {rates[k]:7.2f} trials/s  {ratio:5.2f} of bare"
        if ground != "flat":
            crossed = np.mean(outcomes[(design, ground)].distance >= step.far_edge + PAST)
            line += f"  crossed {crossed:.2f}"
        print(line)
    for sim in sims.values():
        sim.close()


if __name__ == "__main__":
    main()
