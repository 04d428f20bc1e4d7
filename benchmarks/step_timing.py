"""How late the feet lift off and land against their planned swings: the fixed choices behind
`GaitDesign.command_lead` (gait.COMMAND_LEAD) and `GaitDesign.swing_pause` (gait.SWING_PAUSE). Blind on flat ground,
every foot lifting at the same lean (gait.EQUAL_LEAN), the stance load fed forward and the torso's sway lag
(gait.SWAY_LAG) made up, for the start and chapter 5's optimum at cycle rates from 0.6 to 1.4 Hz: first with no
lead and no pause, then with COMMAND_LEAD (the sway's own lead less it), then with SWING_PAUSE as well. Per policy
and rate the median and 90th percentile of each foot's lift-off and touch-down lag over its whole swings
(`quadlearn.analysis.gait_design.step_lags`, 4 trials each) and the share of swings in which the foot did not rise
AIR_GAP; then the pooled median lift-off lag and 90th percentile touch-down lag.

    python benchmarks/step_timing.py
"""

from __future__ import annotations

import numpy as np

import quadlearn as ql
from quadlearn.analysis.gait_design import step_lags
from quadlearn.simulation.gait import COMMAND_LEAD, EQUAL_LEAN, SWAY_LAG, SWING_PAUSE

POLICIES = {"start": (0.63, 1.0, 0.15, 0.11, 0.09, 0.30),  # the thesis's hand-tuned start
            "chapter 5's optimum": (0.58, 1.65, 0.09, 0.29, 0.30, 0.30)}  # the rerun's best HC1 crawl
RATES = (0.6, 1.0, 1.4)  # [Hz]
TRIALS = 4


def main() -> None:
    for lead, pause in ((0.0, 0.0), (COMMAND_LEAD, 0.0), (COMMAND_LEAD, SWING_PAUSE)):
        design = ql.GaitDesign(sway_lead=EQUAL_LEAN, sway_lag=SWAY_LAG - lead, command_lead=lead,
                               load_feedforward=True, swing_pause=pause)
        print(f"command_lead {lead} s, swing_pause {pause} s: lift-off and touch-down lag [ms], median (90th "
              f"percentile); the share of swings not lifted")
        lift_offs, touch_downs = [], []
        for name, policy in POLICIES.items():
            for rate in RATES:
                policies = np.repeat(np.array([policy]), TRIALS, axis=0)
                policies[:, 1] = rate
                lift, land = step_lags(ql.SimulatorConfig(gait=design), policies, np.arange(TRIALS) + 100)
                lift_offs.append(lift[np.isfinite(lift)])
                touch_downs.append(land[np.isfinite(land)])
                print(f"  {name:20s} {rate:4.2f} Hz  lift-off {1000 * np.nanmedian(lift):4.0f} "
                      f"({1000 * np.nanpercentile(lift, 90):4.0f})  touch-down {1000 * np.nanmedian(land):4.0f} "
                      f"({1000 * np.nanpercentile(land, 90):4.0f})  not lifted {np.isnan(lift).mean():.2f}")
        print(f"  pooled: lift-off lag median {1000 * np.median(np.concatenate(lift_offs)):.0f} ms, touch-down lag "
              f"90th percentile {1000 * np.percentile(np.concatenate(touch_downs), 90):.0f} ms")


if __name__ == "__main__":
    main()
