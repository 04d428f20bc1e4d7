"""Where the toes' tracking error comes from: the start (and chapter 5's optimum, where figures/studies has it
measured) in the uncompensated controller (`quadlearn.experiments.config.UNCOMPENSATED`) and in the walked one (the
default, its trials run whole), the error split into stance and swing and into the torso frame's axes (x forward,
y left, z up).

    python benchmarks/tracking_parts.py [--seeds 4] [--profile margin --data figures/stores]

Prints per policy, controller and part of the cycle (after the first SETTLED seconds): its share of the samples,
the RMS distance of the toes from their targets [mm] (`Outcome.tracking_rms_mm` pools both parts), the mean and RMS
of each axis's error [mm], and the torso's roll and pitch RMS [deg]: a stance foot on the ground moves in the torso
frame as the torso rolls and pitches, which the legs' servos cannot take out. Each policy's trials share their
seeds across the controllers (paired). `--profile` sets the controller both are made from (a profile's, the
studies' `--profile`), `--data` the folder whose chapter-5 study names the optimum.
"""

from __future__ import annotations

import argparse

import numpy as np

from quadlearn.analysis.registry import DATA
from quadlearn.experiments.config import PROFILES, UNCOMPENSATED, base_config, override
from quadlearn.simulation.gait import gait_cycles, in_swing
from quadlearn.simulation.robot import torso_roll
from quadlearn.simulation.trial import Simulator, _in_torso_frame
from quadlearn.studies import STUDIES

SETTLED = 2.0  # [s]: the walk's first cycles, from standing, are left out
CONTROLLERS = {"before": UNCOMPENSATED, "walked": {"simulator.crawl_limit": None}}


def policies(profile: str, data: str) -> dict[str, np.ndarray]:
    """Return the profile's start and, where chapter 5's trials measurement is up to date under it, its optimum."""
    named = {"start": np.array(base_config(profile).search.start, dtype=float)}
    chapter5 = STUDIES["chapter5"].bind(data, profile)
    if "up to date" == chapter5.status()["measurements"]["trials"]:
        trials = chapter5.load("trials")
        named[f"chapter 5's optimum ({trials.optimum_run})"] = np.array(trials.optimum)
    return named


def roll_pitch(quaternion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the roll and pitch [deg] of unit quaternions (..., 4), w first."""
    w, x, y, z = np.moveaxis(quaternion, -1, 0)
    roll = torso_roll(quaternion)
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return np.degrees(roll), np.degrees(pitch)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--profile", default="full", choices=list(PROFILES), help="the controller (default: %(default)s)")
    parser.add_argument("--data", default=str(DATA), help="the studies' folder (default: figures/studies)")
    args = parser.parse_args()
    seeds = np.arange(args.seeds) + 100
    named = policies(args.profile, args.data)
    batch = np.repeat(np.array(list(named.values())), len(seeds), axis=0)
    print("policy | controller | part | share | RMS [mm] | mean x, y, z [mm] | RMS x, y, z [mm] | roll, pitch RMS [deg]")
    for controller, changes in CONTROLLERS.items():
        config = override(base_config(args.profile), changes)
        with Simulator(config.simulator) as sim:
            rec = sim.run(batch, np.tile(seeds, len(named)), record=True).recording
            kept = rec.time > SETTLED
            cycles = gait_cycles(batch, rec.time[kept])
            targets = sim.targets(batch, cycles, None)
        toes = rec.toe_position[:, kept] - rec.torso_position[:, kept, None, :]
        error = 1000 * (_in_torso_frame(rec.torso_quaternion[:, kept], toes) - targets)  # (P, T, 4, 3)
        swinging = np.broadcast_to(in_swing(cycles, config.simulator.gait, batch), error.shape[:-1])
        roll, pitch = roll_pitch(rec.torso_quaternion[:, kept])
        for k, name in enumerate(named):
            part = slice(k * len(seeds), (k + 1) * len(seeds))
            tilt = f"{np.sqrt(np.mean(roll[part] ** 2)):.2f}, {np.sqrt(np.mean(pitch[part] ** 2)):.2f}"
            for label, mask in (("stance", ~swinging[part]), ("swing", swinging[part])):
                chosen = error[part][mask]
                print(f"{name} | {controller} | {label} | {mask.mean():.2f} | "
                      f"{np.sqrt((chosen ** 2).sum(axis=-1).mean()):.1f} | "
                      f"{', '.join(f'{v:.1f}' for v in chosen.mean(axis=0))} | "
                      f"{', '.join(f'{v:.1f}' for v in np.sqrt((chosen ** 2).mean(axis=0)))} | {tilt}")


if __name__ == "__main__":
    main()
