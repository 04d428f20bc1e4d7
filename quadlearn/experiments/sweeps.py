"""Chapter 5's sweeps around the grid (issue 10): Policy Gradient 1's learning rate and its evaluations per
policy, each a small grid of its own in a store of its own (so it resumes and is committed like the grid).

Each sweep is a set of overrides of the chapter-5 config, on SWEEP_SEEDS seeds of one model. The learning rate
runs on the deterministic model (its memo table makes a run cheap). The evaluations per policy run on the
nondeterministic model, where repeats are fresh trials, at an equal trial budget: 6000 search trials, so 1, 3
and 5 evaluations run 600, 200 and 120 iterations. A sweep's setting that equals the grid's (eta 2, repeats 3)
is not run again: its runs are the grid's cells with the same seeds.
"""

from __future__ import annotations

from pathlib import Path

from quadlearn.experiments.config import PROFILES, Config, override
from quadlearn.experiments.grid import run_grid

SWEEP_SEEDS = 5  # seeds per setting of a sweep (5 on one model, as the issue sizes it)
_BASE = {"grid.learners": ["PG1"], "grid.seeds": list(range(SWEEP_SEEDS))}
SWEEPS = {  # in the order they run: the learning rates the rules judge first
    "eta=4": _BASE | {"grid.models": ["deterministic"], "search.eta": 4.0},
    "eta=8": _BASE | {"grid.models": ["deterministic"], "search.eta": 8.0},
    "eta=1": _BASE | {"grid.models": ["deterministic"], "search.eta": 1.0},
    "repeats=1": _BASE | {"grid.models": ["nondeterministic"], "search.repeats": 1, "search.iterations": 600},
    "repeats=5": _BASE | {"grid.models": ["nondeterministic"], "search.repeats": 5, "search.iterations": 120},
}
# The grid's own cells that stand for a sweep's reference setting: (learner, model, seeds).
GRID_REFERENCES = {"eta=2": ("PG1", "deterministic", tuple(range(SWEEP_SEEDS))),
                   "repeats=3": ("PG1", "nondeterministic", tuple(range(SWEEP_SEEDS)))}


def sweep_config(config: Config, name: str, profile: str = "full") -> Config:
    """Return the config of the named sweep: the chapter-5 `config` with the sweep's overrides, then the
    profile's (so "quick" shrinks a sweep as it shrinks the grid)."""
    if name not in SWEEPS:
        raise ValueError(f"unknown sweep {name!r}; the sweeps are {list(SWEEPS)}")
    return override(override(config, SWEEPS[name]), PROFILES[profile])


def run_sweeps(config: Config, folder: str | Path, profile: str = "full", progress: bool = True,
               run: bool = True, names=None) -> dict[str, Path]:
    """Run (or resume) the named sweeps (default: all) into `folder`/<name> and return the stores by name; with
    `run` False, only return the stores that exist (a caller then reads their finished runs)."""
    unknown = sorted(set(names or ()) - set(SWEEPS))
    if unknown:
        raise ValueError(f"unknown sweep {unknown[0]!r}; the sweeps are {list(SWEEPS)}")
    stores = {name: Path(folder) / name for name in (SWEEPS if names is None else names)}
    if not run:
        return {name: path for name, path in stores.items() if path.is_dir()}
    for name, path in stores.items():
        run_grid(sweep_config(config, name, profile), path, progress=progress)
    return stores


if __name__ == "__main__":  # python -m quadlearn.experiments.sweeps [folder [name ...]]: run (or resume) sweeps
    import sys

    from quadlearn.experiments.config import default_config

    run_sweeps(default_config(), sys.argv[1] if len(sys.argv) > 1 else "figures/data/sweeps",
               names=sys.argv[2:] or None)
