"""How far the torso lags its commanded sway, in the space where the dynamics set the optimum (the defaults), blind
on flat ground: for three policies at cycle rates from 0.6 to 1.8 Hz, the lag of the torso's sideways motion behind
the sway the gait aims for (`quadlearn.analysis.gait_design.sway_lag`), in cycles and in milliseconds, and its
amplitude as a share of the commanded one; first with no lag made up (`GaitDesign.sway_lag` 0), then with
`quadlearn.simulation.gait.SWAY_LAG` made up (its residual lag should be near 0).

    python benchmarks/sway_lag.py
"""

from __future__ import annotations

import numpy as np

import quadlearn as ql
from quadlearn.analysis.gait_design import sway_lag
from quadlearn.simulation.gait import SWAY_LAG

POLICIES = {"start": (0.63, 1.0, 0.15, 0.11, 0.09, 0.30),  # the thesis's hand-tuned start
            "chapter 5's optimum": (0.58, 1.65, 0.09, 0.29, 0.30, 0.30),  # the rerun's best HC1 crawl
            "between them": (0.70, 1.4, 0.25, 0.18, 0.16, 0.36)}
RATES = (0.6, 0.8, 1.0, 1.2, 1.4, 1.65, 1.8)  # [Hz]


def main() -> None:
    for made_up in (0.0, SWAY_LAG):
        print(f"sway_lag {made_up} s made up: the torso's lag behind the aimed sway [cycles, ms] and its amplitude share")
        lags = []
        for name, policy in POLICIES.items():
            policies = np.repeat(np.array([policy]), len(RATES), axis=0)
            policies[:, 1] = RATES
            lag, gain = sway_lag(ql.SimulatorConfig(gait=ql.GaitDesign(sway_lag=made_up)), policies)
            lags.append(lag / np.array(RATES))
            print(f"  {name:20s} " + "  ".join(f"{f:4.2f} Hz {c:+.3f} {1000 * c / f:+4.0f} ms x{g:.2f}"
                                                for f, c, g in zip(RATES, lag, gain)))
        print(f"  median lag over the policies and rates: {1000 * np.median(lags):.0f} ms "
              f"(from {1000 * np.min(lags):.0f} to {1000 * np.max(lags):.0f})")


if __name__ == "__main__":
    main()
