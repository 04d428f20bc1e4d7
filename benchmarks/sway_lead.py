"""What the sway's lead does to the feet's lift and to crossing a step, in the space where the dynamics set the
optimum (the defaults), blind and terrain-aware.

    python benchmarks/sway_lead.py [--seeds 6]

Prints, per lead (the derived one and fixed ones), each policy's highest toe lift per leg pair (the 99th percentile
of its height above resting, as a share of its lift_height), speed on flat ground and how far its foot targets
lie beyond reach (a search's space allows REACH_TOLERANCE); then, per design and STEP_LEADS, how many trials end with
all four toes on top of a 5 cm, a 12 cm and an 18 cm step (the step 1 m ahead, 10 s trials).
"""

from __future__ import annotations

import argparse

import numpy as np

from quadlearn.experiments.config import default_config, override
from quadlearn.simulation.kinematics import TOE_RADIUS
from quadlearn.simulation.trial import Simulator

POLICIES = {"start": (0.63, 1.0, 0.15, 0.11, 0.09, 0.30),  # the thesis's hand-tuned start
            "an HC1 optimum of the partial rerun grid": (0.74, 1.775, 0.29, 0.22, 0.22, 0.40),
            "between them": (0.70, 1.4, 0.25, 0.18, 0.16, 0.36), "the start, lift 0.10": (0.63, 1.0, 0.10, 0.11, 0.09, 0.30),
            "the start at a 0.65 m shoulder": (0.65, 1.0, 0.15, 0.11, 0.09, 0.30)}
LEADS = (None, 0.0625, 0.09, 0.125, 0.1875, 0.25)
STEP_LEADS = (None, 0.1875)  # the derived lead, and the one that lifts the start's hind feet nearly as planned


def run(overrides: dict, seeds: np.ndarray):
    config = override(default_config(), overrides | {"simulator.duration": 10.0})
    policies = np.array(list(POLICIES.values()))
    with Simulator(config.simulator) as sim:
        out = sim.run(np.repeat(policies, len(seeds), axis=0), np.tile(seeds, len(policies)), record=True)
        beyond = sim.demands(policies).reach_excess
    return policies, out, beyond


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6)
    seeds = np.arange(parser.parse_args().seeds) + 100
    print("flat ground: highest lift as a share of lift_height (front, hind), speed [mm/s], beyond reach [mm]")
    for lead in LEADS:
        policies, out, beyond = run({"simulator.gait.sway_lead": lead}, seeds)
        rise = np.percentile(out.recording.toe_position[..., 2] - TOE_RADIUS, 99, axis=1)  # (P x seeds, 4)
        share = (rise / np.repeat(policies[:, 2], len(seeds))[:, None]).reshape(len(policies), len(seeds), 4)
        speed = out.speed_mm_s.reshape(len(policies), -1).mean(axis=1)
        for k, name in enumerate(POLICIES):
            print(f"  lead {lead!s:6s} {name:42s} front {share[k, :, :2].mean():.2f} hind {share[k, :, 2:].mean():.2f}"
                  f"  {speed[k]:5.0f}  {1000 * beyond[k]:5.1f}")
    print("steps: trials ending with all four toes on top, of", len(POLICIES) * len(seeds))
    for height in (0.05, 0.12, 0.18):
        for aware in (False, True):
            for lead in STEP_LEADS:
                _, out, _ = run({"simulator.gait.sway_lead": lead, "simulator.gait.terrain_aware": aware,
                              "simulator.terrain.kind": "step", "simulator.terrain.height": height}, seeds)
                on_top = (out.recording.toe_position[:, -1, :, 2] > height).all(axis=-1).reshape(len(POLICIES), -1)
                print(f"  {height:.2f} m {'aware' if aware else 'blind'} lead {lead!s:6s} {on_top.sum():2d}, per policy "
                      f"{on_top.sum(axis=1).tolist()}")


if __name__ == "__main__":
    main()
