"""The learners past the thesis (issue 11) on chapter 5's grid: CMA-ES and TPE on both models, CMA-ES with
pycma's noise handling on the nondeterministic model only (on the deterministic model a re-evaluation is the
memo table's answer, so there is no noise to measure). Each runs chapter 5's config (200 iterations of 10 trials,
the same start, box and seeds) into a store of its own beside the grid, so the thesis's four come from the grid
and all six compare at equal trial budgets.

    python -m quadlearn.experiments.modern_learners [store]   # run (or resume) into figures/data/learners
"""

from __future__ import annotations

from pathlib import Path

from quadlearn.experiments.config import PROFILES, Config, override
from quadlearn.experiments.grid import run_grid

ON_BOTH_MODELS = ("CMA", "TPE")
NONDETERMINISTIC_ONLY = ("CMA-NH",)
MODERN_LEARNERS = ON_BOTH_MODELS + NONDETERMINISTIC_ONLY


def modern_configs(config: Config, profile: str = "full") -> list[Config]:
    """Return the configs of the learners past the thesis: the chapter-5 `config` with their learners and
    models, then the profile's overrides."""
    parts = [{"grid.learners": list(ON_BOTH_MODELS)},
             {"grid.learners": list(NONDETERMINISTIC_ONLY), "grid.models": ["nondeterministic"]}]
    return [override(override(config, part), PROFILES[profile]) for part in parts]


def run_modern_learners(config: Config, store: str | Path, profile: str = "full", progress: bool = True) -> Path:
    """Run (or resume) every learner past the thesis into `store` (one store; cells differ by learner)."""
    for part in modern_configs(config, profile):
        run_grid(part, store, progress=progress)
    return Path(store)


if __name__ == "__main__":
    import sys

    from quadlearn.experiments.config import default_config

    run_modern_learners(default_config(), sys.argv[1] if len(sys.argv) > 1 else "figures/data/learners")
