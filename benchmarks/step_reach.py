"""How far the terrain-aware crawl's plan asks beyond the legs' reach on a step, without physics: the start and
a grid of 3^6 = 729 policies around it (each parameter at -3, 0 and +3 epsilon), whole 10 s trials planned over
each step (`Simulator.demands`, the default space), and the shoulder height at which `space.reachable_start`
makes the start reachable there.

    python benchmarks/step_reach.py [--heights 0.12 0.18 0.24] [--spread 3]

Prints per ground (flat, then each step 1 m ahead) the start's excess beyond reach [mm], how many of the grid's
policies are reachable (within REACH_TOLERANCE over the whole trial) and the reachable start's shoulder height.
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

import quadlearn as ql
from quadlearn.analysis.space import reachable_start
from quadlearn.simulation.gait import GaitParams


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--heights", type=float, nargs="+", default=[0.12, 0.18, 0.24])
    parser.add_argument("--spread", type=float, default=3.0, help="the grid's offsets, in epsilons")
    args = parser.parse_args()

    start = GaitParams.initial().to_array()
    offsets = np.array(list(itertools.product((-args.spread, 0.0, args.spread), repeat=len(start))))
    policies = np.vstack([start, start + offsets * GaitParams.EPSILON.to_array()])
    grounds = {"flat": ql.Terrain()} | {f"step {h:g} m": ql.Terrain("step", height=h, distance=1.0)
                                        for h in args.heights}
    print(f"the terrain-aware start {start.tolist()} and {len(offsets)} policies at -{args.spread:g}, 0, "
          f"+{args.spread:g} epsilon around it, 10 s trials, no physics")
    for name, ground in grounds.items():
        config = ql.SimulatorConfig(gait=ql.GaitDesign(terrain_aware=True), terrain=ground)
        with ql.Simulator(config) as sim:
            demands = sim.demands(policies)
        try:
            shoulder = f"{reachable_start(config, tuple(start.tolist()))[0]:.2f} m"
        except ValueError:
            shoulder = "none in the box"
        print(f"  {name:12s} start beyond reach {1000 * demands.reach_excess[0]:5.1f} mm, "
              f"grid reachable {np.count_nonzero(demands.reachable[1:]):3d} of {len(offsets)}, "
              f"reachable start's shoulder height {shoulder}")


if __name__ == "__main__":
    main()
