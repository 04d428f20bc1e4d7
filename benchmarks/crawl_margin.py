"""How much margin does the crawl have? The start and chapter 5's optimum, blind on flat ground, their trials run
whole (no crawl limit), over any settings of the servos and the controller (every combination of the `--vary`
values; by default the servos' stiffness, `robot.stiffness_factor`, kp 1000 at 1, and the controller's timing,
`gait.command_lead` and `gait.swing_pause`, around today's defaults): the measurements issue 44 asks for before the
servo model and the timing are chosen by a physical rule.

    python benchmarks/crawl_margin.py [--seeds 8] [--profile margin] [--vary simulator.gait.sway=None,0.05 simulator.robot.damping_factor=1,0.7]

Prints per policy and setting, over fresh trials (the same seeds for every setting: paired): the share of trials
that stay a crawl to the end (the config's crawl rule, `Outcome.crawled`), the mean share of time with
two or more feet up and its worst trial, and what those moments are made of (the share of the time a foot the plan
has standing is up: within a step after its planned touch-down, a late landing, or later in its stance, a lifted
stance foot), the least foot rise as a share of the plan's lift (mean and worst), the torso's roll RMS, the toes'
tracking RMS, the
saturated share of control samples and the speed (reported beside, not a criterion); then the same trials under
the config's crawl rule (`simulator.crawl_limit`, a trial ending where it leaves the crawl): the single-trial spread
of the speed run whole and under the rule, and the share the rule cut short.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from quadlearn.experiments.config import base_config, default_config, override
from quadlearn.simulation.gait import gait_cycles, in_swing, leg_phase
from quadlearn.simulation.kinematics import TOE_RADIUS
from quadlearn.simulation.robot import torso_roll
from quadlearn.simulation.trial import AIR_GAP, CRAWL_SHARE, Simulator
from quadlearn.studies import STUDIES

DEFAULT_VARY = ("simulator.robot.stiffness_factor=1,1.5,2", "simulator.gait.command_lead=0,0.035,0.07",
                "simulator.gait.swing_pause=0.06,0.12,0.18")


def policies() -> dict[str, np.ndarray]:
    """Return the start and chapter 5's optimum (from the committed trials measurement)."""
    trials = STUDIES["chapter5"].bind().load("trials")
    return {"start": np.array(default_config().search.start, dtype=float),
            f"optimum ({trials.optimum_run})": np.array(trials.optimum)}


def standing_feet_up(out, params: np.ndarray, design) -> tuple[np.ndarray, np.ndarray]:
    """Return per trial the share of time, among the moments two or more feet are up, that a foot the plan has
    standing is up within one step after its planned touch-down (a late landing) and later in its stance (lifted)."""
    recording = out.recording
    up = recording.toe_position[..., 2] - TOE_RADIUS > AIR_GAP  # (P, T, 4), flat ground
    cycles = gait_cycles(params, recording.time)
    standing = ~in_swing(cycles, design, params)
    since = (leg_phase(cycles, design) - design.swing_share(params)[:, None, None]) % 1.0  # cycles since touch-down
    two = (up.sum(axis=-1) >= 2)[..., None]
    late = (up & standing & two & (since < design.swing_fraction)).any(axis=-1).mean(axis=1)
    lifted = (up & standing & two & (since >= design.swing_fraction)).any(axis=-1).mean(axis=1)
    return late, lifted


def parse_vary(texts: list[str]) -> dict[str, list]:
    """Return the settings to vary from `name=v1,v2` texts (`None` for None, numbers as floats)."""
    varied = {}
    for text in texts:
        name, _, values = text.partition("=")
        if not values:
            raise SystemExit(f"--vary {text!r}: expected a setting and its values, as simulator.gait.sway=None,0.05")
        varied[name] = [None if value == "None" else float(value) for value in values.split(",")]
    return varied


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--profile", default="full", help="the controller varied around: a profile's (default: %(default)s)")
    parser.add_argument("--vary", nargs="+", default=list(DEFAULT_VARY), metavar="SETTING=V1,V2",
                        help="settings to vary, every combination (default: %(default)s)")
    args = parser.parse_args()
    varied = parse_vary(args.vary)
    seeds = np.arange(args.seeds) + 200
    named = policies()
    batch = np.repeat(np.array(list(named.values())), len(seeds), axis=0)
    lift = batch[:, 2]
    print(f"{len(seeds)} fresh trials per policy and setting (seeds {seeds[0]}-{seeds[-1]}), trials run whole; a crawl: "
          f"the config's crawl rule held to the end (Outcome.crawled; today every foot steps and two or more feet up "
          f"under {CRAWL_SHARE:.0%} of the time)\n")
    print("policy | " + " | ".join(name.removeprefix("simulator.") for name in varied) + " | crawls to the end | "
          "two feet up, mean / worst | a standing foot up: late landing / lifted | least rise / lift, mean / worst | "
          "roll RMS [deg] | tracking RMS [mm] | saturated | speed [mm/s] | single-trial sd [mm/s], run whole / "
          "under the crawl rule | cut short by it")
    print("|".join(["---"] * (len(varied) + 11)))
    began = time.perf_counter()
    for values in itertools.product(*varied.values()):
        kept = override(base_config(args.profile), dict(zip(varied, values)))
        config = override(kept, {"simulator.crawl_limit": None}).simulator
        with Simulator(config) as sim:
            out = sim.run(batch, np.tile(seeds, len(named)), record=True)
        with Simulator(kept.simulator) as sim:  # the same trials, ended where they leave the crawl
            ruled = sim.run(batch, np.tile(seeds, len(named)))
        late, lifted = standing_feet_up(out, batch, config.gait)
        roll = np.sqrt((np.degrees(torso_roll(out.recording.torso_quaternion)) ** 2).mean(axis=1))
        for k, name in enumerate(named):
            part = slice(k * len(seeds), (k + 1) * len(seeds))
            rise, up = out.least_foot_rise[part] / lift[part], out.airborne_fraction[part]
            print(f"{name} | " + " | ".join(f"{value:g}" if value is not None else "None" for value in values) +
                  f" | {out.crawled[part].mean():.2f} | "
                  f"{up.mean():.3f} / {up.max():.3f} | {late[part].mean():.3f} / {lifted[part].mean():.3f} | "
                  f"{rise.mean():.2f} / {rise.min():.2f} | {roll[part].mean():.1f} | "
                  f"{out.tracking_rms_mm[part].mean():.1f} | {out.saturated[part].mean():.3f} | "
                  f"{out.speed_mm_s[part].mean():.0f} | {out.speed_mm_s[part].std(ddof=1):.1f} / "
                  f"{ruled.speed_mm_s[part].std(ddof=1):.1f} | {ruled.cut_short[part].mean():.2f}")
    print(f"\n{time.perf_counter() - began:.0f} s")


if __name__ == "__main__":
    main()
