"""The main job: run the numbered notebooks headless with papermill (`python -m quadlearn`, or `report`).

    python -m quadlearn                          # every notebook, full profile, products into figures/
    python -m quadlearn --profile quick          # small loops, products into a temporary folder
    python -m quadlearn report 04_controller     # only the named notebooks

Each notebook has a cell tagged `parameters` with `profile`, `output_dir` and its own sizes at the full profile's
values; a profile's changes to them are handed to papermill (`Profile.notebooks`, quadlearn.experiments.config).
Only a full-profile run writes into `figures/`: its executed copies, outputs in, go to `figures/notebooks/` for
reading on the code host, and it then refreshes the result tables in README.md (`quadlearn.reporting.readme`). A committed copy holds only what the
notebook shows: no timestamps, no paths of the machine, no widget ids, playback pages left to `figures/playback/`,
and a figure whose pixels did not change keeps its committed bytes (`artifacts.same_image`); other profiles' copies
go to `build/notebooks/` (ignored by git).
"""

from __future__ import annotations

import base64
import contextlib
import os
import tempfile
import time
from pathlib import Path

import nbformat
import pandas as pd
import papermill

from quadlearn.analysis import registry
from quadlearn.experiments import store
from quadlearn.experiments.config import PROFILES, check_profile
from quadlearn.provenance import ROOT
from quadlearn.reporting import readme
from quadlearn.reporting.artifacts import Artifacts, prune_manifest, same_image, write_if_changed
from quadlearn.studies import DATA, STUDIES, Unfinished

NOTEBOOK_DIR = ROOT / "notebooks"
FIGURES = ROOT / "figures"
EXECUTED = FIGURES / "notebooks"  # the full profile's executed copies, committed
INLINE = "module://matplotlib_inline.backend_inline"  # the kernel's matplotlib: figures into the outputs, headless
PLAYBACK_PAGE = "<iframe srcdoc="  # the start of an output that embeds a playback page (quadlearn.reporting.playback)
# The kernel logs errors only: ipykernel warns at every start that it talks over TCP on this machine's loopback, which
# says nothing of a notebook (a cell's own warnings are its outputs, as before).
KERNEL_ARGUMENTS = ["--IPKernelApp.log_level=ERROR"]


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
    """Execute one notebook with papermill and return the path of the executed copy (under the full profile a
    committed copy, `readable`)."""
    check_profile(profile)
    executed_dir = Path(executed_dir or (EXECUTED if profile == "full" else ROOT / "build" / "notebooks"))
    executed_dir.mkdir(parents=True, exist_ok=True)
    executed = executed_dir / path.name
    with tempfile.TemporaryDirectory() as scratch, _environment(MPLBACKEND=INLINE):
        papermill.execute_notebook(str(path), str(Path(scratch) / path.name), cwd=str(path.parent),
                                   kernel_name="python3", progress_bar=False, extra_arguments=KERNEL_ARGUMENTS,
                                   parameters={"profile": profile,
                                               "output_dir": os.path.relpath(Path(output_dir).resolve(), path.parent),
                                               **PROFILES[profile].notebooks.get(path.stem, {})})
        notebook = readable(nbformat.read(Path(scratch) / path.name, as_version=4),
                            nbformat.read(executed, as_version=4) if executed.is_file() else None)
    write_if_changed(executed, nbformat.writes(notebook) + "\n")
    return executed


@contextlib.contextmanager
def _environment(**variables: str):
    """Set environment variables (the kernel inherits them) for the time of a `with` block."""
    saved = {name: os.environ.get(name) for name in variables}
    os.environ.update(variables)
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name)
            else:
                os.environ[name] = value


def readable(notebook, before=None):
    """Return an executed notebook as it is committed: papermill's timings and paths, widget state and embedded
    playback pages removed; an image whose pixels match the same output of the copy `before` keeps its bytes."""
    notebook.metadata.pop("papermill", None)
    notebook.metadata.pop("widgets", None)
    old_cells = before.cells if before is not None and len(before.cells) == len(notebook.cells) else []
    for k, cell in enumerate(notebook.cells):
        for key in ("papermill", "execution"):
            cell.metadata.pop(key, None)
        if "injected-parameters" in cell.metadata.get("tags", []):
            cell.id = "injected-parameters"  # papermill draws a new id each run
        if cell.cell_type != "code":
            continue
        cell.outputs = [_shown(output) for output in cell.outputs]
        cell.outputs = [output for output in cell.outputs if output.get("data", True)]
        old = old_cells[k].get("outputs", []) if old_cells and old_cells[k].source == cell.source else []
        for output, previous in zip(cell.outputs, old if len(old) == len(cell.outputs) else []):
            new_png, old_png = output.get("data", {}).get("image/png"), previous.get("data", {}).get("image/png")
            if new_png and old_png and same_image(base64.b64decode(old_png), base64.b64decode(new_png)):
                output.data["image/png"] = old_png
    return notebook


def _shown(output):
    """Return an output without what changes from run to run: widget views (their ids) and embedded pages."""
    data = output.get("data")
    if data is not None:
        data.pop("application/vnd.jupyter.widget-view+json", None)
        if PLAYBACK_PAGE in str(data.get("text/html", "")):
            data.pop("text/html")
    return output


def main(names: list[str] | None = None, profile: str = "full") -> None:
    """Run the named notebooks (default: all, the main job) under a profile; the full profile writes figures/ and
    first checks that every study the notebooks read is finished (raising Unfinished with the commands if not)."""
    check_profile(profile)
    paths = notebook_paths(names)
    if profile == "full":
        check_studies([path.stem for path in paths])
    output_dir = FIGURES if profile == "full" else Path(tempfile.mkdtemp(prefix="quadlearn-quick-"))
    seconds = {}
    for path in paths:
        start = time.perf_counter()
        executed = run_notebook(path, output_dir, profile)
        seconds[path.stem] = time.perf_counter() - start
        if profile == "full":
            Artifacts(FIGURES, "quadlearn.notebook_runner", {"profile": "full"}).record(executed)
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
        study = STUDIES[name].bind(data)
        if not set(study.study.notebooks) & set(notebooks):
            continue
        state = study.status()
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
            problems.append(f"  finish it with: {study.command()}")
    if problems:
        raise Unfinished("the notebooks read unfinished studies:\n" + "\n".join(problems))


def write_run_times(seconds: dict[str, float]) -> None:
    """Record the main job's wall times per notebook, and every registered study's own: per store and learner the
    runs' wall time (all cells of a run batched together) and trials, per measurement the time it took when made,
    in figures/run_times.*."""
    rows = [{"what": f"notebook {name}", "wall time [min]": s / 60, "trials": ""} for name, s in seconds.items()]
    rows.append({"what": "main job, all notebooks", "wall time [min]": sum(seconds.values()) / 60, "trials": ""})
    for name in registry.in_reading_order():
        study = STUDIES[name].bind()
        for path in study.stores().values():
            where = path.relative_to(FIGURES.parent).as_posix()
            for learner, runs in store.load_grid(path).groupby("algorithm", sort=False):
                last = runs.sort_values("iteration").groupby(["model", "seed"]).seconds.last()
                rows.append({"what": f"study {name}: {learner} runs ({where}), batched together",
                             "wall time [min]": last.max() / 60,
                             "trials": int(runs.new_trials.sum() + runs.measure_trials.sum())})
        for measurement, record in store.measurement_keys(study.folder).items():
            rows.append({"what": f"study {name}: measurement {measurement}", "wall time [min]": record["seconds"] / 60,
                         "trials": ""})
    Artifacts(FIGURES, "quadlearn.notebook_runner", {"profile": "full"}).table(pd.DataFrame(rows), "run_times")
