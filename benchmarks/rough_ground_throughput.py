"""Trials per second on each kind of terrain against flat ground, measured in one run, in alternation, and what
the cheaper height fields and MuJoCo's collision settings buy.

    python benchmarks/rough_ground_throughput.py [--policies 64] [--repeats 3] [--store figures/studies/terrain/crawl_on_bumps]

Two sets of distinct policies: near the start (one epsilon step in random directions; they walk about 2 m, much of
it on the start patch) and near the crawls Hill Climbing 1 learned on bumps (the store's last policies, stepped
the same way; they walk about 5 m, most of it over the bumps). Each ground gets its own Simulator. Every round
runs, in turn, a bare mujoco.rollout of the trials on flat ground and on the 15 cm bumps (to tell MuJoCo's time
there from quadlearn's), then the nondeterministic model's evaluate of the set on every ground (the same trial
seeds on every ground, so with variants the trials spread over the fields). Prints each ground's best round, its
median ratio to flat over the rounds (issue 12's target: at least 0.9), its contacts per step, and, for the
cheaper variants of the 15 cm bumps, the mean change of a trial's score against the 5 cm field on the same seeds
(what the cheaper ground costs in fidelity).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from throughput import bare_rollout, distinct_policies, round_times

import quadlearn as ql
from quadlearn.experiments.store import load_grid
from quadlearn.simulation.gait import FIELDS

BUMPS = ql.Terrain("bumps", height=0.15)


@dataclass(frozen=True)
class Ground:
    """A ground to time: its terrain, and MuJoCo options set on the compiled model (`mjOption` field: value)."""

    terrain: ql.Terrain
    options: dict = field(default_factory=dict)


GROUNDS = {
    "flat": Ground(ql.Terrain()),
    "bumps 15 cm": Ground(BUMPS),
    "bumps 15 cm, 8 variants": Ground(replace(BUMPS, variants=8)),
    "bumps 15 cm, 10 cm grid": Ground(replace(BUMPS, resolution=0.10)),
    "bumps 15 cm, 20 cm grid": Ground(replace(BUMPS, resolution=0.20)),
    "bumps 15 cm, MPR (native CCD off)": Ground(BUMPS, {"disableflags": mujoco.mjtDisableBit.mjDSBL_NATIVECCD}),
    "bumps 15 cm, multi-CCD off": Ground(BUMPS, {"disableflags": mujoco.mjtDisableBit.mjDSBL_MULTICCD}),
    "bumps 15 cm, elliptic cones": Ground(BUMPS, {"cone": mujoco.mjtCone.mjCONE_ELLIPTIC}),
    "step 10 cm": Ground(ql.Terrain("step", height=0.10, distance=1.0)),
    "bar 10 cm": Ground(ql.Terrain("bar", height=0.10, distance=1.0)),
}
FIDELITY_REFERENCE = "bumps 15 cm"  # the same bumps on a coarser grid or other options are scored against it


def simulator(ground: Ground) -> ql.Simulator:
    """Return a Simulator on the ground, with its MuJoCo options set on its model (a ground of one variant)."""
    if ground.options and ground.terrain.variants > 1:
        raise ValueError("options are set on one model: give them a ground of one variant")
    sim = ql.Simulator(terrain=ground.terrain)
    for name, value in ground.options.items():
        setattr(sim.model.opt, name, int(value))
    return sim


def learned_policies(store: str, count: int) -> np.ndarray:
    """Return `count` distinct policies near the last policies of the store's Hill Climbing 1 runs (one epsilon
    step each)."""
    grid = load_grid(store)
    grid = grid[grid.algorithm == "HC1"]
    if grid.empty:
        raise ValueError(f"no runs in {store}; run python -m quadlearn run terrain first")
    last = grid[grid.iteration == grid.groupby("seed").iteration.transform("max")]
    finals = last[list(FIELDS)].to_numpy(float)
    steps = distinct_policies(count) - ql.GaitParams.initial().to_array()
    return finals[np.arange(count) % len(finals)] + steps


def contacts_per_step(sim: ql.Simulator, policy: np.ndarray) -> float:
    """Return the mean number of contacts per step of one noiseless trial of `policy` on the Simulator's ground."""
    plan = sim.plan(policy[None])
    data = mujoco.MjData(sim.model)
    mujoco.mj_setState(sim.model, data, plan.starts[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    counts = []
    for control in plan.controls[0]:
        data.ctrl[:] = control
        mujoco.mj_step(sim.model, data)
        counts.append(data.ncon)
    return float(np.mean(counts))


def benchmark(name: str, policies: np.ndarray, repeats: int) -> None:
    """Time the policies on every ground against flat ground and print the table."""
    sims = {ground_name: simulator(ground) for ground_name, ground in GROUNDS.items()}
    scores = {}

    def evaluate(ground_name):
        def run():
            scores[ground_name] = ql.NondeterministicModel(sims[ground_name], seed=0).evaluate(policies)
        return run

    bare = [bare_rollout(sims[name], policies) for name in ("flat", FIDELITY_REFERENCE)]
    times = round_times(bare + [evaluate(g) for g in GROUNDS], repeats)
    rates = len(policies) / times.min(axis=0)
    column = {ground_name: len(bare) + k for k, ground_name in enumerate(GROUNDS)}  # of times and rates
    print(f"\n{name}: {len(policies)} distinct policies, best of {repeats} interleaved rounds, "
          f"{sims['flat'].nthread} threads; flat ground's mean score {scores['flat'].mean():.0f} mm/s")
    print(f"{'ground':36s}{'trials/s':>9s}{'of flat':>9s}{'of bare':>9s}{'contacts':>10s}{'score change':>22s}")
    print(f"{'bare mujoco.rollout (flat)':36s}{rates[0]:9.2f}")
    print(f"{'bare mujoco.rollout (' + FIDELITY_REFERENCE + ')':36s}{rates[1]:9.2f}   (evaluate there: "
          f"{rates[column[FIDELITY_REFERENCE]] / rates[1]:.3f} of it)")
    reference = scores[FIDELITY_REFERENCE]
    for ground_name, k in column.items():
        ratio = np.median(times[:, column["flat"]] / times[:, k])
        change = scores[ground_name] - reference
        cheaper = (ground_name != FIDELITY_REFERENCE
                   and replace(GROUNDS[ground_name].terrain, resolution=BUMPS.resolution) == BUMPS)
        fidelity = f"{change.mean():+7.1f} sd {change.std(ddof=1):5.1f} mm/s" if cheaper else ""
        print(f"{ground_name:36s}{rates[k]:9.2f}{ratio:9.3f}{rates[k] / rates[0]:9.3f}"
              f"{contacts_per_step(sims[ground_name], policies[0]):10.1f}{fidelity:>22s}")
    for sim in sims.values():
        sim.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policies", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--store", default="figures/studies/terrain/crawl_on_bumps")
    args = parser.parse_args()
    benchmark("near the start", distinct_policies(args.policies), args.repeats)
    benchmark("near the crawls learned on bumps", learned_policies(args.store, args.policies), args.repeats)


if __name__ == "__main__":
    main()
