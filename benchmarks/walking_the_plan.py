"""Does the robot walk the gait the controller plans? The start and chapter 5's optimum, blind on flat ground, in
the uncompensated controller (`quadlearn.experiments.config.UNCOMPENSATED`), with the sway's lag made up
(`GaitDesign.sway_lag` = gait.SWAY_LAG), with the stance load fed forward (`GaitDesign.load_feedforward`,
quadlearn.simulation.load), with both, and walked as issue 34 plans it (the defaults: every foot lifting at the same
lean, the commands leading by the servos' lag, a pause before each lift-off, the load fed forward; its trials run in
full here).

    python benchmarks/walking_the_plan.py [--seeds 4]

Prints per policy and controller, means over the trials: the torso's height against the plan's shoulder height, the
least foot rise as a share of lift_height (the lowest-stepping foot's highest rise in a trial), the front and hind
feet's 99th-percentile rise as a share of it, the share of swings in which a foot did not step (`missed_steps`), the toes' tracking RMS, the saturated share of control samples, the
speed, the share of time with two or more feet up, and the falls. Each policy's trials share their seeds across the
controllers (paired).
"""

from __future__ import annotations

import argparse

import numpy as np

from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation.gait import SWAY_LAG
from quadlearn.simulation.kinematics import TOE_RADIUS
from quadlearn.simulation.trial import Simulator
from quadlearn.studies import STUDIES

CONTROLLERS = {"before": UNCOMPENSATED, "lag made up": UNCOMPENSATED | {"simulator.gait.sway_lag": SWAY_LAG},
               "load fed forward": UNCOMPENSATED | {"simulator.gait.load_feedforward": True},
               "both": UNCOMPENSATED | {"simulator.gait.sway_lag": SWAY_LAG, "simulator.gait.load_feedforward": True},
               "walked": {"simulator.crawl_limit": None}}  # whole trials, to measure what each foot does


def policies() -> dict[str, np.ndarray]:
    """Return the start and chapter 5's optimum (from the committed trials measurement)."""
    start = np.array(default_config().search.start, dtype=float)
    trials = STUDIES["chapter5"].bind().load("trials")
    return {"start": start, f"chapter 5's optimum ({trials.optimum_run})": np.array(trials.optimum)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    seeds = np.arange(parser.parse_args().seeds) + 100
    named = policies()
    batch = np.repeat(np.array(list(named.values())), len(seeds), axis=0)
    print("policy | controller | torso height / plan [m] | least rise | front, hind 99% rise | missed steps | "
          "tracking RMS [mm] | saturated | speed [mm/s] | two feet up | falls")
    for controller, changes in CONTROLLERS.items():
        with Simulator(override(default_config(), changes).simulator) as sim:
            out = sim.run(batch, np.tile(seeds, len(named)), record=True)
        height = out.recording.torso_position[..., 2].mean(axis=1)
        rise = np.percentile(out.recording.toe_position[..., 2] - TOE_RADIUS, 99, axis=1) / batch[:, 2, None]
        for k, (name, policy) in enumerate(named.items()):
            part = slice(k * len(seeds), (k + 1) * len(seeds))
            print(f"{name} | {controller} | {height[part].mean():.3f} / {policy[0]:.3f} | "
                  f"{np.mean(out.least_foot_rise[part]) / policy[2]:.2f} | {rise[part, :2].mean():.2f}, "
                  f"{rise[part, 2:].mean():.2f} | {out.missed_steps[part].mean():.2f} | "
                  f"{out.tracking_rms_mm[part].mean():.1f} | "
                  f"{out.saturated[part].mean():.3f} | {out.speed_mm_s[part].mean():.0f} | "
                  f"{out.airborne_fraction[part].mean():.3f} | {int(out.fell[part].sum())}")


if __name__ == "__main__":
    main()
