"""The main job: run the numbered notebooks headless with papermill.

    python -m quadlearn.reporting.notebook_runner                  # every notebook, full profile, products into figures/
    python -m quadlearn.reporting.notebook_runner --profile quick  # small loops, products into a temporary folder
    python -m quadlearn.reporting.notebook_runner 04_controller    # only the named notebooks

Each notebook has a cell tagged `parameters` with `profile` and `output_dir`; the executed copies go to
`build/notebooks/` (ignored by git). Only a full-profile run writes into `figures/`, and it then refreshes the
result tables in README.md (`quadlearn.reporting.readme`).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
import papermill

from quadlearn.experiments.store import load_grid
from quadlearn.provenance import ROOT
from quadlearn.reporting import readme
from quadlearn.reporting.artifacts import Artifacts, prune_manifest
from quadlearn.studies import STUDIES, Unfinished, registry

NOTEBOOK_DIR = ROOT / "notebooks"
FIGURES = ROOT / "figures"
PROFILES = ("full", "quick")


def notebook_paths(names: list[str] | None = None) -> list[Path]:
    """Return the notebooks to run, in order: all of them, or those whose file stem is in `names`."""
    paths = sorted(NOTEBOOK_DIR.glob("[0-9A-Z]*.ipynb"))
    if names:
        unknown = set(names) - {p.stem for p in paths}
        if unknown:
            raise ValueError(f"no notebook named {sorted(unknown)}; there are {[p.stem for p in paths]}")
        paths = [p for p in paths if p.stem in names]
    return paths


def run_notebook(path: Path, output_dir: Path, profile: str = "full", executed_dir: Path | None = None) -> Path:
    """Execute one notebook with papermill and return the path of the executed copy."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    executed_dir = Path(executed_dir or ROOT / "build" / "notebooks")
    executed_dir.mkdir(parents=True, exist_ok=True)
    executed = executed_dir / path.name
    papermill.execute_notebook(str(path), str(executed), cwd=str(path.parent), kernel_name="python3",
                               parameters={"profile": profile, "output_dir": str(Path(output_dir).resolve())},
                               progress_bar=False)
    return executed


def main(names: list[str] | None = None, profile: str = "full") -> None:
    """Run the named notebooks (default: all, the main job) under a profile; the full profile writes figures/ and
    first checks that every study the notebooks read is finished (raising Unfinished with the commands if not)."""
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    paths = notebook_paths(names)
    if profile == "full":
        check_studies([path.stem for path in paths])
    output_dir = FIGURES if profile == "full" else Path(tempfile.mkdtemp(prefix="quadlearn-quick-"))
    seconds = {}
    for path in paths:
        start = time.perf_counter()
        run_notebook(path, output_dir, profile)
        seconds[path.stem] = time.perf_counter() - start
        print(f"{path.name}: {seconds[path.stem]:.0f} s -> {output_dir}", flush=True)
    if profile == "full" and not names:
        write_run_times(seconds)
        prune_manifest(FIGURES)
        readme.main()  # the README's result tables follow figures/


def check_studies(notebooks: list[str]) -> None:
    """Raise Unfinished naming every unfinished cell and stale measurement of the studies these notebooks read,
    with the command that finishes each study."""
    problems = []
    for name in registry.in_reading_order():
        study = STUDIES[name]
        if not set(study.notebooks) & set(notebooks):
            continue
        state = study.status()
        for store, row in state["stores"].items():
            for kind in ("partial", "missing"):
                if row[kind]:
                    problems.append(f"{name}: {len(row[kind])} {kind} cells in {store or study.folder} "
                                    f"({', '.join('/'.join(map(str, c)) for c in row[kind][:4])}"
                                    f"{', ...' if len(row[kind]) > 4 else ''})")
        for measurement, value in state["measurements"].items():
            if value != "up to date":
                problems.append(f"{name}: measurement {measurement} is {value}")
        if problems and problems[-1].startswith(f"{name}:"):
            problems.append(f"  finish it with: {study.command()}")
    if problems:
        raise Unfinished("the notebooks read unfinished studies:\n" + "\n".join(problems))


def write_run_times(seconds: dict[str, float]) -> None:
    """Record the main job's wall times per notebook, and the stores' own (the chapter-5 grid, the sweeps, the fall
    regime; the modern learners' and the rough-ground grids' per learner, as some learners ran after the others),
    in figures/run_times.*."""
    rows = [{"what": f"notebook {name}", "wall time [min]": s / 60, "trials": ""} for name, s in seconds.items()]
    rows.append({"what": "main job, all notebooks", "wall time [min]": sum(seconds.values()) / 60, "trials": ""})
    data = FIGURES / "data"
    stores = {"chapter-5 grid": data / "grid", "fall regime": data / "fall_regime"}
    stores |= {f"sweep {path.name}": path for path in sorted((data / "sweeps").glob("*")) if path.is_dir()}
    parts = [(what, store, load_grid(store)) for what, store in stores.items() if store.is_dir()]
    per_learner = {"learner": data / "learners"}
    per_learner |= {f"terrain {path.name},": path for path in sorted((data / "terrain").glob("*")) if path.is_dir()}
    for what, store in per_learner.items():
        if store.is_dir():
            parts += [(f"{what} {name}", store, runs) for name, runs in load_grid(store).groupby("algorithm")]
    for what, store, grid in parts:
        if len(grid):
            last = grid.sort_values("iteration").groupby(["algorithm", "model", "seed"]).seconds.last()
            rows.append({"what": f"{what} ({store.relative_to(FIGURES.parent).as_posix()}), all runs batched together",
                         "wall time [min]": last.max() / 60,
                         "trials": int(grid.new_trials.sum() + grid.measure_trials.sum())})
    Artifacts(FIGURES, "quadlearn.reporting.notebook_runner", {"profile": "full"}).table(pd.DataFrame(rows), "run_times")


if __name__ == "__main__":
    main(sys.argv[1:])
