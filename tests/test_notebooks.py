"""Every notebook runs headless under the quick profile, writing into a temporary folder (one test each)."""

import json

import papermill
import pytest

from quadlearn.reporting import notebook_runner as notebooks
from quadlearn.reporting.artifacts import MANIFEST
from quadlearn.simulation.trial import NO_SIMULATION
from quadlearn.studies import DATA, STUDIES

READERS = sorted({name for study in STUDIES.values() for name in study.notebooks})  # notebooks 03 to 08


@pytest.mark.slow
@pytest.mark.parametrize("path", notebooks.notebook_paths(), ids=lambda p: p.stem)
def test_notebook_runs_under_the_quick_profile(path, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebooks.run_notebook(path, tmp_path / "figures", profile="quick", executed_dir=tmp_path / "executed")
    manifest = json.loads((tmp_path / "figures" / MANIFEST).read_text())
    assert manifest, "the notebook wrote no artifact"
    for name, entry in manifest.items():
        assert (tmp_path / "figures" / name).is_file()
        assert entry["notebook"] == path.stem and entry["parameters"]["profile"] == "quick"


def test_every_committed_notebook_has_a_parameters_cell_and_no_outputs():
    for path in notebooks.notebook_paths():
        cells = json.loads(path.read_text())["cells"]
        assert any("parameters" in c.get("metadata", {}).get("tags", []) for c in cells), path.name
        assert not any(c.get("outputs") for c in cells if c["cell_type"] == "code"), path.name


def test_unknown_notebook_names_and_profiles_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="no notebook named"):
        notebooks.notebook_paths(["99_nothing"])
    with pytest.raises(ValueError, match="profile must be one of"):
        notebooks.run_notebook(notebooks.notebook_paths()[0], tmp_path, profile="medium")


def test_ci_runs_exactly_the_readmes_test_command():
    readme = (notebooks.ROOT / "README.md").read_text()
    commands = [line for line in readme.splitlines() if "python3 -m venv .venv" in line]
    assert len(commands) == 2, "README.md must give exactly two set-up-and-go commands"
    test_command = next(c for c in commands if c.endswith("-m pytest"))
    assert test_command in (notebooks.ROOT / ".ci" / "run").read_text().splitlines()


@pytest.mark.slow
@pytest.mark.parametrize("name", READERS)
def test_the_reading_notebooks_read_the_committed_studies_without_simulating(name, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv(NO_SIMULATION, "1")  # the kernel inherits it: any Simulator.run there raises
    path = notebooks.NOTEBOOK_DIR / f"{name}.ipynb"
    papermill.execute_notebook(str(path), str(tmp_path / path.name), cwd=str(path.parent), kernel_name="python3",
                               parameters={"output_dir": str(tmp_path / "figures"), "data_dir": str(DATA)},
                               progress_bar=False)
    written = {p.name for p in (tmp_path / "figures").glob("*.csv")}
    assert written and written <= {p.name for p in notebooks.FIGURES.glob("*.csv")}
    for table in written - {"run_times.csv"}:
        assert (tmp_path / "figures" / table).read_text() == (notebooks.FIGURES / table).read_text(), table
