"""Which rough ground makes the blind crawl fall, in the space where the dynamics set the optimum (runs/README.md's
settings): the share of perturbations (drawn as a search draws them) that fall in one 10 s trial, on each ground,
around three policies: the thesis's start, the rerun's chapter-5 optimum (its best Hill Climbing 1 crawl) and a
best held Hill Climbing 1 policy of any gait (two or more feet up a quarter of the time); then each ground's
roughness (RMS height, slopes, dominant wavelength).

    python benchmarks/fall_terrains.py [--perturbations 32] [--seed 1]

A fall regime needs at least quadlearn.analysis.fall_regime.FALL_REGIME_SHARE of them to fall.
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from quadlearn.analysis.fall_regime import fall_probe, fall_probe_table
from quadlearn.experiments.config import default_config
from quadlearn.simulation.terrain import Terrain, roughness

POLICIES = {"start": (0.63, 1.0, 0.15, 0.11, 0.09, 0.30),
            "the rerun's chapter-5 optimum (a crawl)": (0.58, 1.65, 0.09, 0.29, 0.30, 0.30),
            "a best held HC1 policy (HC1/deterministic/4, not a crawl)": (0.78, 1.8, 0.28, 0.22, 0.23, 0.32)}
GROUNDS = {f"{kind} {height:.2f} m, scale {scale} m": {"kind": kind, "height": height, "scale": scale}
           for kind, height, scale in (("blocks", 0.15, 0.3), ("blocks", 0.25, 0.2), ("blocks", 0.30, 0.2),
                                       ("bumps", 0.15, 0.15), ("bumps", 0.40, 0.2))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--perturbations", type=int, default=32)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    config = default_config()
    conditions = {name: {f"simulator.terrain.{k}": v for k, v in ground.items()} for name, ground in GROUNDS.items()}
    data = fall_probe(config, {name: np.array(p) for name, p in POLICIES.items()}, args.perturbations, args.seed,
                      conditions)
    with pd.option_context("display.width", 200, "display.max_colwidth", 60, "display.max_columns", 10):
        print(fall_probe_table(data).to_string(index=False))
        print(pd.DataFrame({name: roughness(Terrain(**ground)) for name, ground in GROUNDS.items()}).T.round(3))


if __name__ == "__main__":
    main()
