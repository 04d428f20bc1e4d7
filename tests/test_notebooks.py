"""Every notebook runs headless under the quick profile, writing into a temporary folder (one test each)."""

import json
import shutil

import nbformat
import papermill
import pytest

from quadlearn import notebook_runner as notebooks
from quadlearn.experiments.config import PROFILES
from quadlearn.reporting.artifacts import MANIFEST
from quadlearn.simulation.trial import NO_SIMULATION
from quadlearn.studies import DATA, STUDIES
from tests.tolerance import assert_same_table

READERS = sorted({name for study in STUDIES.values() for name in study.notebooks})  # notebooks 03 to 08
EXECUTED_SIZE = 20e6  # bytes: the committed executed copies together stay under this


def test_every_notebook_has_a_committed_executed_copy_with_outputs_no_traceback_and_nothing_of_the_machine():
    copies = sorted(notebooks.EXECUTED.glob("*.ipynb"))
    assert [p.name for p in copies] == [p.name for p in notebooks.notebook_paths()]
    for path in copies:
        text, notebook = path.read_text(), json.loads(path.read_text())
        outputs = [o for c in notebook["cells"] if c["cell_type"] == "code" for o in c["outputs"]]
        assert outputs, f"{path.name} has no outputs"
        assert not [o for o in outputs if o["output_type"] == "error"], f"{path.name} holds a traceback"
        assert str(notebooks.ROOT) not in text and "/tmp/" not in text, f"{path.name} names a path of the machine"
        assert "papermill" not in notebook["metadata"] and '"execution"' not in text, f"{path.name} holds timings"
    assert sum(p.stat().st_size for p in copies) < EXECUTED_SIZE


def test_a_readable_copy_drops_timings_widgets_and_pages_and_keeps_unchanged_images(tmp_path):
    import base64
    import io

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def png(shift):
        figure, axis = plt.subplots(figsize=(2, 2))
        axis.plot([0, 1], [0, 1 + shift])
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", metadata={"Software": f"test {shift}"})  # other bytes, same pixels
        plt.close(figure)
        return base64.b64encode(buffer.getvalue()).decode()

    def executed(image):
        cell = nbformat.v4.new_code_cell("plot()", metadata={"papermill": {"duration": 1.5},
                                                            "execution": {"iopub.status.idle": "2026-12-21"}})
        cell.outputs = [nbformat.v4.new_output("display_data", {"image/png": image, "text/plain": "<Figure>"}),
                        nbformat.v4.new_output("display_data", {
                            "application/vnd.jupyter.widget-view+json": {"model_id": "abc"}, "text/plain": "slider"}),
                        nbformat.v4.new_output("display_data", {"text/html": '<div><iframe srcdoc="page">',
                                                                "text/plain": "playback page"})]
        notebook = nbformat.v4.new_notebook(cells=[cell])
        notebook.metadata["papermill"] = {"input_path": str(tmp_path)}
        return notebook

    before = notebooks.readable(executed(png(0)))
    assert "papermill" not in before.metadata and not before.cells[0].metadata
    assert [list(o.data) for o in before.cells[0].outputs] == [["image/png", "text/plain"], ["text/plain"],
                                                                ["text/plain"]]
    same = notebooks.readable(executed(png(0.0000001)), before)
    assert same.cells[0].outputs[0].data["image/png"] == before.cells[0].outputs[0].data["image/png"]
    moved = notebooks.readable(executed(png(0.5)), before)
    assert moved.cells[0].outputs[0].data["image/png"] != before.cells[0].outputs[0].data["image/png"]


@pytest.mark.slow
def test_the_main_job_writes_an_executed_copy_again_byte_for_byte(tmp_path, monkeypatch, capfd):
    """Notebook 02 (it simulates nothing) run again under the full profile beside its committed copy: the same bytes
    but for the parameters papermill injects (here another output folder), and no kernel warning on the way."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    path = notebooks.NOTEBOOK_DIR / "02_background_mdp.ipynb"
    (tmp_path / "executed").mkdir()
    shutil.copy(notebooks.EXECUTED / path.name, tmp_path / "executed" / path.name)
    again = notebooks.run_notebook(path, tmp_path / "figures", "full", executed_dir=tmp_path / "executed")
    cells = [nbformat.read(p, as_version=4).cells for p in (again, notebooks.EXECUTED / path.name)]
    assert len(cells[0]) == len(cells[1])
    for new, old in zip(*cells):
        if "injected-parameters" not in new.metadata.get("tags", []):
            assert new == old, new.source[:60]
    assert "Kernel is running over TCP" not in capfd.readouterr().err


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


def test_every_profiles_changes_to_a_notebook_are_its_parameters():
    for name, profile in PROFILES.items():
        for stem, changes in profile.notebooks.items():
            parameters = papermill.inspect_notebook(str(notebooks.NOTEBOOK_DIR / f"{stem}.ipynb"))
            assert set(changes) <= set(parameters), (name, stem, set(changes) - set(parameters))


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
        assert_same_table((tmp_path / "figures" / table).read_text(), (notebooks.FIGURES / table).read_text(), table)
