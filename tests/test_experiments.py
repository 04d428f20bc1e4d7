import json

import pandas as pd
import pytest

from quadlearn.experiments import grid as experiments
from quadlearn.experiments.grid import load_grid, run_grid

GRID = {"algorithms": ["HC2", "PG1"], "models": ["deterministic", "nondeterministic"], "seeds": [0], "iterations": 3}
SETTINGS = {"duration": 1.0, "progress": False}


def table(store):
    return load_grid(store).drop(columns="seconds")


def test_grid_interrupted_and_resumed_equals_the_uninterrupted_grid(tmp_path, monkeypatch):
    run_grid(**GRID, store=tmp_path / "whole", **SETTINGS)
    original, writes = experiments.write_atomically, []

    def interrupting(path, text):
        original(path, text)
        if "cells" in str(path):
            writes.append(path)
            if len(writes) == 4:  # after the first cell and one iteration of the second
                raise KeyboardInterrupt

    monkeypatch.setattr(experiments, "write_atomically", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run_grid(**GRID, store=tmp_path / "resumed", **SETTINGS)
    monkeypatch.setattr(experiments, "write_atomically", original)
    partial = load_grid(tmp_path / "resumed")
    assert 0 < len(partial) < len(load_grid(tmp_path / "whole"))
    run_grid(**GRID, store=tmp_path / "resumed", **SETTINGS)
    pd.testing.assert_frame_equal(table(tmp_path / "resumed"), table(tmp_path / "whole"))


def test_dask_executor_gives_the_same_traces_as_the_local_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    run_grid(**GRID, store=tmp_path / "local", **SETTINGS)
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
          distributed.Client(cluster) as client):
        run_grid(**GRID, store=tmp_path / "dask", executor=client.get_executor(), threads=1, **SETTINGS)
    pd.testing.assert_frame_equal(table(tmp_path / "dask"), table(tmp_path / "local"))


def test_a_store_of_another_grid_is_refused_and_left_untouched(tmp_path):
    run_grid(**GRID, store=tmp_path, **SETTINGS)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*.json")}
    with pytest.raises(ValueError, match=r"another grid definition \(differs in \['iterations'\]\)"):
        run_grid(**{**GRID, "iterations": 4}, store=tmp_path, **SETTINGS)
    with pytest.raises(ValueError, match=r"differs in \['noise'\]"):
        run_grid(**GRID, store=tmp_path, **{**SETTINGS, "noise": 0.05})
    assert {p: p.read_bytes() for p in tmp_path.rglob("*.json")} == before


def test_a_finished_grid_runs_no_more_trials(tmp_path, monkeypatch):
    first = run_grid(**GRID, store=tmp_path, **SETTINGS)
    monkeypatch.setattr(experiments, "Simulator", None)  # building a simulator would now fail
    again = run_grid(**GRID, store=tmp_path, **SETTINGS)
    assert again == first


@pytest.mark.parametrize("change, message", [({"algorithms": ["HC3"]}, "unknown algorithm or model names"),
                                             ({"models": ["stochastic"]}, "unknown algorithm or model names"),
                                             ({"iterations": 0}, "iterations must be a positive integer"),
                                             ({"seeds": []}, "at least one algorithm")])
def test_bad_grids_are_rejected(tmp_path, change, message):
    with pytest.raises(ValueError, match=message):
        run_grid(**{**GRID, **change}, store=tmp_path, **SETTINGS)
    assert not (tmp_path / experiments.GRID_FILE).exists()


def test_bad_settings_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="eta must be a positive"):
        run_grid(**GRID, store=tmp_path, eta=-1.0, **SETTINGS)
    with pytest.raises(ValueError, match="perturbations must be a positive integer"):
        run_grid(**GRID, store=tmp_path, perturbations=0, **SETTINGS)


def test_load_grid_is_a_tidy_table_with_one_row_per_iteration(tmp_path):
    run_grid(**GRID, store=tmp_path, **SETTINGS)
    frame = load_grid(tmp_path)
    assert len(frame) == 4 * (GRID["iterations"] + 1)
    assert {"algorithm", "model", "seed", "iteration", "score", "best_score", "shoulder_height"} <= set(frame.columns)
    definition = json.loads((tmp_path / experiments.GRID_FILE).read_text())
    assert definition["iterations"] == 3 and definition["duration"] == 1.0
    runs = [json.loads(line) for line in (tmp_path / experiments.RUNS_FILE).read_text().splitlines()]
    assert len(runs) == 1 and {"started", "commit", "command"} <= set(runs[0])
