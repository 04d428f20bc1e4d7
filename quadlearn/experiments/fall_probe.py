"""Looking for a regime where perturbations fall (issue 10): the thesis explains policy gradient's lag by fallen
perturbations, so we look for a documented condition in which at least 5% of them fall. Each condition is a
set of overrides of the chapter-5 config (more noise, a slippery floor, a heavier torso, weaker servos, rough
ground); in each, perturbations of named policies are drawn as the searches draw them (one epsilon per
parameter, kept inside the reachable space) and walked once each.

None of the conditions on our splayed legs makes 5% fall. `FALL_REGIME` does: an Aibo-like narrow track (the
feet at most 14 cm outside the hips, as the Aibo's legs stand under its body) on 30 cm bumps, searched from a
slow narrow gait. `run_fall_regime` runs Hill Climbing 1 and Policy Gradient 1 there, on the deterministic
model, 10 seeds, into a store of its own."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments.config import PROFILES, Config, override
from quadlearn.experiments.grid import run_grid
from quadlearn.learning.models import FunctionModel
from quadlearn.learning.search import SearchLoop
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.trial import Simulator

FALL_REGIME_SHARE = 0.05  # the share of perturbation trials that must fall for a condition to be a fall regime
CONDITIONS = {
    "chapter 5 (3% noise, flat)": {},
    "noise 10%": {"simulator.noise": 0.10},
    "noise 30%": {"simulator.noise": 0.30},
    "toe friction 0.3": {"simulator.robot.toe_friction": 0.3},
    "toe friction 0.1": {"simulator.robot.toe_friction": 0.1},
    "torso mass x2": {"simulator.robot.torso_mass_factor": 2.0},
    "torso mass x4": {"simulator.robot.torso_mass_factor": 4.0},
    "servo stiffness x0.5": {"simulator.robot.stiffness_factor": 0.5},
    "bumps 15 cm": {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.15},
    "bumps 30 cm": {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.30},
    "bumps 30 cm, noise 10%, toe friction 0.3": {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.30,
                                                 "simulator.noise": 0.10, "simulator.robot.toe_friction": 0.3},
}


NARROW_START = (0.70, 0.6, 0.15, 0.13, -0.10, 0.14)  # a slow gait on a narrow track (reachable; it walks)
FALL_REGIME = {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.30,
               "search.upper": [*GaitParams.UPPER.to_array()[:-1].tolist(), 0.14], "search.start": list(NARROW_START),
               "grid.learners": ["HC1", "PG1"], "grid.models": ["deterministic"], "grid.seeds": list(range(10))}


def fall_regime_config(config: Config, profile: str = "full") -> Config:
    """Return the fall regime's config: the chapter-5 `config` with FALL_REGIME, then the profile's overrides."""
    return override(override(config, FALL_REGIME), PROFILES[profile])


def run_fall_regime(config: Config, store: str | Path, profile: str = "full", progress: bool = True) -> Path:
    """Run (or resume) the fall regime's grid into `store`; return the store."""
    run_grid(fall_regime_config(config, profile), store, progress=progress)
    return Path(store)


def fall_probe(config: Config, policies: dict[str, np.ndarray], perturbations: int = 32, seed: int = 0,
               conditions: dict[str, dict] | None = None) -> dict:
    """Return, per condition and named policy, how many of `perturbations` perturbed policies (drawn as a search
    draws them, inside the reachable space) fell in one trial each, and their mean speed."""
    rng = np.random.default_rng(seed)
    rows = []
    for name, changes in (CONDITIONS if conditions is None else conditions).items():
        with Simulator(override(config, changes).simulator) as sim:
            space = FunctionModel(lambda x: np.zeros(len(x)), demands=sim.demands)
            for label, policy in policies.items():
                draw = SearchLoop(space, policy, 1, perturbations, int(rng.integers(2**32)), config.search.epsilon,
                                  config.search.lower, config.search.upper)
                candidates, _ = draw.perturb(np.asarray(policy, dtype=float))
                out = sim.run(candidates, rng.integers(0, 2**63, size=len(candidates)))
                rows.append({"condition": name, "policy": label, "perturbations": len(candidates),
                             "fell": int(out.fell.sum()), "speed_mm_s": float(out.speed_mm_s.mean())})
    return {"rows": rows, "threshold": FALL_REGIME_SHARE}


def fall_probe_table(data: dict) -> pd.DataFrame:
    """Return, per condition and policy, the share of perturbations that fell and whether that makes it a fall
    regime (at least FALL_REGIME_SHARE)."""
    table = pd.DataFrame(data["rows"])
    table["fell (share)"] = table.fell / table.perturbations
    table["a fall regime"] = table["fell (share)"] >= data["threshold"]
    return table.rename(columns={"speed_mm_s": "speed, mean [mm/s]"})


if __name__ == "__main__":  # python -m quadlearn.experiments.fall_probe [store]: run (or resume) the fall regime
    import sys

    from quadlearn.experiments.config import default_config

    run_fall_regime(default_config(), sys.argv[1] if len(sys.argv) > 1 else "figures/data/fall_regime")
