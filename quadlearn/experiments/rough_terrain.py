"""Rough ground and obstacles (issue 12, notebook 08): the thesis designs its crawl "for future use in rough
terrain"; here we measure it there.

- `bump_sweep`: named gaits on bumps of increasing height, over held-out terrains and noise seeds.
- `ROUGH_GRIDS`: learning on rough ground, and the diagonal trot beside the crawl, each a grid of chapter 5's
  config (iterations of 10 trials, 10 seeds, the nondeterministic model) in a store of its own, at ITERATIONS,
  half chapter 5's 200, which is what this project's 2 cores allow. The crawl on bumps is learned by
  BUMP_LEARNERS, the trot by Hill Climbing 1. On bumps the training ground is TRAINING_BUMPS: 16 fields, a trial
  walking on the one its fresh seed picks, so a search cannot learn one field by heart. The crawl on flat ground
  is the runs of the chapter-5 grid and of the learners' store (issue 11), read to the same iteration, so every
  group has the same budget. "crawl on a step" learns to climb TRAINING_STEP, the lowest step that no gait of
  the first obstacle sweep crossed, to tell whether the limit there is the learner's or the gait space's.
- `transfer`: learned optima walked on flat ground and on held-out bumps (fields the searches never saw); which
  optima, and the tables and claims made of them, are quadlearn.reporting.terrain_results's.
- `obstacle_sweep`: the highest step and bar each gait crosses, and what stops it at the next height.

    python -m quadlearn.experiments.rough_terrain [folder [name ...]]   # run (or resume) into figures/data/terrain
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments.config import PROFILES, Config, override
from quadlearn.experiments.grid import run_grid
from quadlearn.simulation.gait import FIELDS, TROT
from quadlearn.simulation.reach import project_along
from quadlearn.simulation.robot import LEG_LENGTH
from quadlearn.simulation.terrain import Terrain
from quadlearn.simulation.trial import Simulator

_SEED_BOUND = 2**63
BUMP_HEIGHTS = (0.05, 0.10, 0.15, 0.20, 0.25)  # [m]: 0.07 to 0.36 leg lengths
TRAINING_BUMPS = Terrain("bumps", height=0.15, variants=16, seed=0)  # 0.21 leg lengths, issue 12's target height
HELD_OUT_SEED = 1000  # evaluation fields start at this seed: none of them is a training field
_BUMPS = {"simulator.terrain.kind": "bumps", "simulator.terrain.height": TRAINING_BUMPS.height,
          "simulator.terrain.variants": TRAINING_BUMPS.variants, "simulator.terrain.seed": TRAINING_BUMPS.seed}
_TROT = {"simulator.gait.swing_order": list(TROT.swing_order), "simulator.gait.sway": TROT.sway}
OBSTACLE_DISTANCE = 1.0  # [m] from the start to the near face
TRAINING_STEP = Terrain("step", height=0.12, distance=OBSTACLE_DISTANCE)  # 0.17 leg lengths
_STEP = {"simulator.terrain.kind": "step", "simulator.terrain.height": TRAINING_STEP.height,
         "simulator.terrain.distance": TRAINING_STEP.distance}
ITERATIONS = 100  # per run: 1000 trials
_BASE = {"grid.models": ["nondeterministic"], "grid.learners": ["HC1"], "search.iterations": ITERATIONS}
# Chapter 5's best two (Policy Gradient 1 does not lag Hill Climbing 1 there) and the best learner past the thesis
# (TPE: nearest Hill Climbing 1's score on both models, notebook 07).
BUMP_LEARNERS = ("HC1", "PG1", "TPE")
ROUGH_GRIDS = {  # name -> overrides of the chapter-5 config
    "crawl on bumps": _BASE | _BUMPS | {"grid.learners": list(BUMP_LEARNERS)},
    "trot on flat": _BASE | _TROT,
    "trot on bumps": _BASE | _TROT | _BUMPS,
    "crawl on a step": _BASE | _STEP,
}
STORE_NAMES = {name: name.replace(" ", "_") for name in ROUGH_GRIDS}  # folder names under the terrain folder


def rough_config(config: Config, name: str, profile: str = "full") -> Config:
    """Return the config of the named rough-ground grid: chapter 5's with its overrides, then the profile's."""
    if name not in ROUGH_GRIDS:
        raise ValueError(f"unknown rough-ground grid {name!r}; they are {list(ROUGH_GRIDS)}")
    return override(override(config, ROUGH_GRIDS[name]), PROFILES[profile])


def run_rough_grids(config: Config, folder: str | Path, profile: str = "full", progress: bool = True,
                    run: bool = True, names=None) -> dict[str, Path]:
    """Run (or resume) the named rough-ground grids (default: all) into `folder`; return the stores by name
    (with `run` False, only those that exist)."""
    unknown = sorted(set(names or ()) - set(ROUGH_GRIDS))
    if unknown:
        raise ValueError(f"unknown rough-ground grid {unknown[0]!r}; they are {list(ROUGH_GRIDS)}")
    stores = {name: Path(folder) / STORE_NAMES[name] for name in (names or ROUGH_GRIDS)}
    if not run:
        return {name: path for name, path in stores.items() if (path / "config.json").exists()}
    for name, path in stores.items():
        run_grid(rough_config(config, name, profile), path, progress=progress)
    return stores


def held_out(height: float, fields: int) -> Terrain:
    """Return `fields` bump fields of peak `height` that no search trained on."""
    return Terrain("bumps", height=height, variants=fields, seed=HELD_OUT_SEED)


def _walk(config: Config, ground: Terrain, policies: np.ndarray, trials: int, rng: np.random.Generator,
          gait=None) -> dict[str, list]:
    """Return `trials` fresh trials of each policy (P, 6) on `ground`: speed [mm/s], fell, heading drift [deg],
    distance [m], per policy."""
    simulator = dataclasses.replace(config.simulator, terrain=ground, gait=gait or config.simulator.gait)
    with Simulator(simulator) as sim:
        out = sim.run(np.repeat(policies, trials, axis=0), rng.integers(0, _SEED_BOUND, size=len(policies) * trials))
    return {name: getattr(out, field).reshape(len(policies), trials).tolist()
            for name, field in (("speed", "speed_mm_s"), ("fell", "fell"), ("drift", "heading_drift"),
                                ("distance", "distance"))}


def bump_sweep(config: Config, policies: dict[str, np.ndarray], heights=BUMP_HEIGHTS, fields: int = 8,
               trials: int = 16, seed: int = 0) -> dict:
    """Return `trials` fresh trials of each named policy on flat ground and on `fields` held-out bump fields of
    each height (a trial's fresh seed picks its field)."""
    rng = np.random.default_rng(seed)
    array = np.array(list(policies.values()), dtype=float)
    grounds = {0.0: Terrain()} | {h: held_out(h, fields) for h in heights}
    rows = []
    for height, ground in grounds.items():
        walked = _walk(config, ground, array, trials, rng)
        for k, name in enumerate(policies):
            rows.append({"policy": name, "height": height, **{key: value[k] for key, value in walked.items()}})
    return {"rows": rows, "fields": fields, "trials": trials, "seed": seed}


def bump_sweep_table(data: dict) -> pd.DataFrame:
    """Return, per policy and bump height, the mean speed, its share of the same policy's flat speed, the falls
    and the mean absolute heading drift."""
    rows = []
    flat = {row["policy"]: np.mean(row["speed"]) for row in data["rows"] if row["height"] == 0.0}
    for row in data["rows"]:
        speed = np.array(row["speed"])
        rows.append({"policy": row["policy"], "bump height [m]": row["height"],
                     "bump height [leg lengths]": row["height"] / LEG_LENGTH, "trials": len(speed),
                     "speed, mean [mm/s]": speed.mean(), "sd": speed.std(ddof=1),
                     "share of its flat speed": speed.mean() / flat[row["policy"]],
                     "fell (share)": np.mean(row["fell"]), "|heading drift|, mean [deg]": np.abs(row["drift"]).mean()})
    return pd.DataFrame(rows)


def transfer(config: Config, optima: dict[str, dict[str, list]], fields: int = 16, trials: int = 8,
             seed: int = 0) -> dict:
    """Return fresh trials of learned optima on flat ground and on `fields` held-out bump fields of the training
    height. `optima` maps a group ("<gait> on <ground>, <learner>") to its runs' policies by seed; a trot
    group's trials walk the trot."""
    rng = np.random.default_rng(seed)
    rows = []
    for group, runs in optima.items():
        gait = TROT if group.startswith("trot") else None
        policies = np.array(list(runs.values()), dtype=float)
        for ground_name, ground in (("flat", Terrain()), ("bumps", held_out(TRAINING_BUMPS.height, fields))):
            walked = _walk(config, ground, policies, trials, rng, gait)
            for k, run in enumerate(runs):
                rows.append({"group": group, "seed": int(run), "ground": ground_name,
                             **{key: value[k] for key, value in walked.items()}})
    return {"rows": rows, "policies": optima, "fields": fields, "trials": trials, "seed": seed}


def highest_lift(config: Config, policy: np.ndarray) -> np.ndarray:
    """Return `policy` with its lift height raised as far as the box and the reachable space allow (to 1/4096 of
    the way to the box's bound)."""
    policy = np.asarray(policy, dtype=float)
    raised = policy.copy()
    raised[FIELDS.index("lift_height")] = config.search.upper[FIELDS.index("lift_height")]
    with Simulator(config.simulator) as sim:
        return project_along(policy, raised[None], sim.demands, steps=4096)[0][0]


OBSTACLE_HEIGHTS = tuple(np.round(np.arange(0.04, 0.52, 0.04), 2))  # [m]: 0.06 to 0.68 leg lengths
BAR_DEPTH = 0.05  # [m]
PAST = 0.7  # [m] beyond the far face: the torso's centre this far on, its hind feet are past too


def farthest_on(config: Config, policies: dict[str, list], ground: Terrain, trials: int = 8, seed: int = 0
                ) -> np.ndarray:
    """Return the policy of `policies` (by name) that walks farthest on `ground`, mean over `trials` fresh trials."""
    array = np.array(list(policies.values()), dtype=float)
    distance = np.mean(_walk(config, ground, array, trials, np.random.default_rng(seed))["distance"], axis=1)
    return array[int(np.argmax(distance))]


def obstacle_sweep(config: Config, policies: dict[str, np.ndarray], heights=OBSTACLE_HEIGHTS, trials: int = 8,
                   seed: int = 0) -> dict:
    """Return `trials` fresh trials of each named policy against a step and a bar of each height, OBSTACLE_DISTANCE
    ahead: the distance walked, and whether it fell."""
    rng = np.random.default_rng(seed)
    array = np.array(list(policies.values()), dtype=float)
    rows = []
    for kind in ("step", "bar"):
        for height in heights:
            ground = Terrain(kind, height=float(height), distance=OBSTACLE_DISTANCE, depth=BAR_DEPTH)
            walked = _walk(config, ground, array, trials, rng)
            for k, name in enumerate(policies):
                rows.append({"policy": name, "kind": kind, "height": float(height),
                             "distance": walked["distance"][k], "fell": walked["fell"][k]})
    return {"rows": rows, "policies": {name: list(map(float, p)) for name, p in policies.items()}, "trials": trials,
            "seed": seed}


def obstacle_table(data: dict) -> pd.DataFrame:
    """Return, per policy and obstacle, the highest height at least half its trials crossed (in metres and leg
    lengths, against the thesis's goal of 2/3 of a leg length), and at the next height the shares of trials that
    stopped with the torso in front of it, that got the torso past its near face but not across (the front feet
    over, the hind feet not), and that fell."""
    frame = pd.DataFrame(data["rows"])
    far = OBSTACLE_DISTANCE + np.where(frame.kind == "bar", BAR_DEPTH, 0.0) + PAST
    frame["crossed"] = [np.mean(np.array(d) >= f) for d, f in zip(frame.distance, far)]
    frame["stopped"] = [np.mean(np.array(d) < OBSTACLE_DISTANCE) for d in frame.distance]
    frame["past near face"] = [np.mean((np.array(d) >= OBSTACLE_DISTANCE) & (np.array(d) < f))
                               for d, f in zip(frame.distance, far)]
    frame["fell share"] = frame.fell.map(np.mean)
    rows = []
    for (policy, kind), runs in frame.groupby(["policy", "kind"], sort=False):
        runs = runs.sort_values("height")
        passed = runs[runs.crossed >= 0.5]
        best = passed.height.max() if len(passed) else 0.0
        above = runs[runs.height > best].head(1)
        lift = data["policies"][policy][FIELDS.index("lift_height")]
        rows.append({"policy": policy, "obstacle": kind, "lift height [m]": lift, "highest crossed [m]": best,
                     "highest crossed [leg lengths]": best / LEG_LENGTH, "thesis goal [leg lengths]": 2 / 3,
                     "next height [m]": above.height.iloc[0] if len(above) else np.nan,
                     "next: stopped in front (share)": above.stopped.iloc[0] if len(above) else np.nan,
                     "next: past the near face only (share)": (above["past near face"].iloc[0] if len(above)
                                                               else np.nan),
                     "next: fell (share)": above["fell share"].iloc[0] if len(above) else np.nan})
    return pd.DataFrame(rows)


if __name__ == "__main__":
    import sys

    from quadlearn.experiments.config import default_config

    run_rough_grids(default_config(), sys.argv[1] if len(sys.argv) > 1 else "figures/data/terrain",
                    names=sys.argv[2:] or None)
