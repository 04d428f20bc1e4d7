"""The main job: run the numbered notebooks headless with papermill (`python -m quadlearn`, or `report`).

    python -m quadlearn                          # every notebook, full profile, products into figures/
    python -m quadlearn --profile quick          # small loops, products into a temporary folder
    python -m quadlearn report 04_controller     # only the named notebooks

Each notebook has a cell tagged `parameters` with `profile` and `output_dir`; the executed copies go to
`build/notebooks/` (ignored by git). Only a full-profile run writes into `figures/`, and it then refreshes the
result tables in README.md (`quadlearn.reporting.readme`).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import pandas as pd
import papermill

from quadlearn.experiments import store
from quadlearn.experiments.config import PROFILES
from quadlearn.provenance import ROOT
from quadlearn.reporting import readme
from quadlearn.reporting.artifacts import Artifacts, prune_manifest
from quadlearn.studies import DATA, STUDIES, Unfinished, registry

NOTEBOOK_DIR = ROOT / "notebooks"
FIGURES = ROOT / "figures"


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
        raise ValueError(f"profile must be one of {list(PROFILES)}, got {profile!r}")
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
        raise ValueError(f"profile must be one of {list(PROFILES)}, got {profile!r}")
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


def check_studies(notebooks: list[str], data: str | Path = DATA) -> None:
    """Raise Unfinished naming every unfinished cell and stale measurement of the studies these notebooks read
    (in the data folder `data`), with the command that finishes each study."""
    problems = []
    for name in registry.in_reading_order():
        study = STUDIES[name]
        if not set(study.notebooks) & set(notebooks):
            continue
        state = study.status(data)
        for row in state["stores"].values():
            for kind in ("partial", "missing"):
                if row[kind]:
                    problems.append(f"{name}: {len(row[kind])} {kind} cells in {row['path']} "
                                    f"({', '.join('/'.join(map(str, c)) for c in row[kind][:4])}"
                                    f"{', ...' if len(row[kind]) > 4 else ''})")
        for measurement, value in state["measurements"].items():
            if value != "up to date":
                problems.append(f"{name}: measurement {measurement} is {value}")
        if problems and problems[-1].startswith(f"{name}:"):
            problems.append(f"  finish it with: {study.command(data)}")
    if problems:
        raise Unfinished("the notebooks read unfinished studies:\n" + "\n".join(problems))


def write_run_times(seconds: dict[str, float]) -> None:
    """Record the main job's wall times per notebook, and every registered study's own: per store and learner the
    runs' wall time (all cells of a run batched together) and trials, per measurement the time it took when made,
    in figures/run_times.*."""
    rows = [{"what": f"notebook {name}", "wall time [min]": s / 60, "trials": ""} for name, s in seconds.items()]
    rows.append({"what": "main job, all notebooks", "wall time [min]": sum(seconds.values()) / 60, "trials": ""})
    for name in registry.in_reading_order():
        study = STUDIES[name]
        for path in study.stores().values():
            if not (path / store.CONFIG_FILE).exists():
                continue
            where = path.relative_to(FIGURES.parent).as_posix()
            for learner, runs in store.load_grid(path).groupby("algorithm", sort=False):
                last = runs.sort_values("iteration").groupby(["model", "seed"]).seconds.last()
                rows.append({"what": f"study {name}: {learner} runs ({where}), batched together",
                             "wall time [min]": last.max() / 60,
                             "trials": int(runs.new_trials.sum() + runs.measure_trials.sum())})
        for measurement, record in store.measurement_keys(DATA / study.folder).items():
            rows.append({"what": f"study {name}: measurement {measurement}", "wall time [min]": record["seconds"] / 60,
                         "trials": ""})
    Artifacts(FIGURES, "quadlearn.reporting.notebook_runner", {"profile": "full"}).table(pd.DataFrame(rows), "run_times")
