import dataclasses
import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from quadlearn.__main__ import main
from quadlearn.experiments import grid, store
from quadlearn.experiments.config import default_config, from_dict, override, setting_help, settings, to_dict
from quadlearn.experiments.grid import DamagedCells, run_grid
from quadlearn.experiments.store import Journal, load_grid, load_traces, stored_cells

CONFIG = override(default_config(), {"grid.learners": ["HC2", "PG1"], "grid.seeds": [0], "search.iterations": 3,
                                     "simulator.duration": 1.0})


def table(path):
    return load_grid(path).drop(columns="seconds")


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """CONFIG's grid run once (its store and its traces); a test that changes it works on a copy."""
    path = tmp_path_factory.mktemp("finished")
    return path, run_grid(CONFIG, path, progress=False)


def copy_of(finished, path):
    shutil.copytree(finished[0], path, dirs_exist_ok=True)
    return path


def test_overrides_change_exactly_the_named_settings():
    base = settings(default_config())
    changed = settings(override(default_config(), {"simulator.noise": "0.05", "grid.seeds": "1 2",
                                                   "simulator.robot.toe_friction": 1}))
    assert {k for k in base if base[k] != changed[k]} == {"simulator.noise", "grid.seeds",
                                                          "simulator.robot.toe_friction"}
    assert changed["simulator.noise"] == 0.05 and changed["grid.seeds"] == (1, 2)
    assert changed["simulator.robot.toe_friction"] == 1.0
    assert from_dict(json.loads(json.dumps(to_dict(default_config())))) == default_config()


@pytest.mark.parametrize("overrides, message", [
    ({"simulator.nois": 0.1}, "unknown setting 'simulator.nois'; the settings are simulator.duration"),
    ({"simulator.noise": "lots"}, "simulator.noise must be a number, got 'lots'"),
    ({"simulator.noise": -1}, "noise must be a non-negative fraction"),
    ({"grid.learners": ["HC3"]}, "unknown learner 'HC3'; the learners are"),
    ({"grid.models": ["stochastic"]}, "unknown model 'stochastic'; the models are"),
    ({"search.iterations": 0}, "iterations must be a positive integer"),
    ({"search.start": [0.6] * 5}, r"start must give 6 values \('shoulder_height'"),
    ({"grid.seeds": []}, "grid.seeds must name at least one"),
])
def test_bad_settings_name_the_value_and_what_is_allowed(overrides, message):
    with pytest.raises(ValueError, match=message):
        override(default_config(), overrides)


def test_grid_interrupted_and_resumed_equals_the_uninterrupted_grid(tmp_path, monkeypatch, finished):
    original, writes = store.Journal.append, []

    def interrupting(self, record):
        original(self, record)
        writes.append(record)
        if len(writes) == 6:
            raise KeyboardInterrupt

    monkeypatch.setattr(store.Journal, "append", interrupting)
    with pytest.raises(KeyboardInterrupt):
        run_grid(CONFIG, tmp_path / "resumed", progress=False)
    monkeypatch.setattr(store.Journal, "append", original)
    assert 0 < len(load_grid(tmp_path / "resumed")) < len(load_grid(finished[0]))
    run_grid(CONFIG, tmp_path / "resumed", progress=False)
    pd.testing.assert_frame_equal(table(tmp_path / "resumed"), table(finished[0]))


@pytest.mark.slow
def test_growing_the_iterations_continues_every_cell_bit_for_bit(tmp_path, finished):
    longer = override(CONFIG, {"search.iterations": 5})
    run_grid(longer, tmp_path / "long", progress=False)
    copy_of(finished, tmp_path / "grown")
    run_grid(longer, tmp_path / "grown", progress=False)
    pd.testing.assert_frame_equal(table(tmp_path / "grown"), table(tmp_path / "long"))
    fewer = run_grid(override(CONFIG, {"search.iterations": 2}), tmp_path / "grown", progress=False)
    assert all(trace.iterations == 2 for trace in fewer.values())


@pytest.mark.slow
def test_dask_executor_gives_the_same_traces_as_the_local_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    run_grid(CONFIG, tmp_path / "local", progress=False)
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
          distributed.Client(cluster) as client):
        run_grid(CONFIG, tmp_path / "dask", client.get_executor(), threads=1, progress=False)
    pd.testing.assert_frame_equal(table(tmp_path / "dask"), table(tmp_path / "local"))


def test_a_store_of_another_config_is_refused_and_left_untouched(tmp_path, finished):
    copy_of(finished, tmp_path)
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    assert store.store_key(CONFIG) == store.store_key(override(CONFIG, {"grid.seeds": [4], "search.iterations": 9}))
    with pytest.raises(ValueError, match=r"made by another config \(differs in simulator.noise: 0.03 there, 0.05 here"):
        run_grid(override(CONFIG, {"simulator.noise": 0.05}), tmp_path, progress=False)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_a_finished_grid_runs_no_more_trials(tmp_path, monkeypatch, finished):
    copy_of(finished, tmp_path)
    monkeypatch.setattr(grid, "Simulator", None)  # building a simulator would now fail
    assert run_grid(CONFIG, tmp_path, progress=False) == finished[1]


def test_an_unfinished_last_line_is_dropped_and_that_iteration_runs_again(tmp_path, finished):
    copy_of(finished, tmp_path / "torn")
    path = store.cell_path(tmp_path / "torn", ("HC2", "deterministic", 0))
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(lines[:-1]) + lines[-1][:40])  # the last write stopped half-way
    again = run_grid(CONFIG, tmp_path / "torn", progress=False)
    assert [t.scores for t in again.values()] == [t.scores for t in finished[1].values()]


def test_a_damaged_cell_is_reported_with_its_path_and_rebuild_command_and_the_others_run(tmp_path):
    run_grid(override(CONFIG, {"search.iterations": 1}), tmp_path, progress=False)
    path = store.cell_path(tmp_path, ("PG1", "nondeterministic", 0))
    path.write_text(path.read_text().replace('"perturbation_scores": [', '"perturbation_scores": [1'))  # an edited score
    with pytest.raises(DamagedCells) as error:
        run_grid(CONFIG, tmp_path, progress=False)
    message = str(error.value)
    assert str(path) in message and "does not match its digest" in message
    assert "python -m quadlearn grid --store" in message and "--grid.learners PG1 --grid.models nondeterministic" in message
    healthy = store.Journal(tmp_path, ("HC2", "deterministic", 0), "").read()
    assert len(healthy) == CONFIG.search.iterations + 1
    with pytest.raises(store.DamagedCell, match="--grid.seeds 0"):
        load_grid(tmp_path)


def test_load_grid_is_a_tidy_table_with_one_row_per_iteration(finished):
    tmp_path = finished[0]
    frame = load_grid(tmp_path)
    assert len(frame) == 4 * (CONFIG.search.iterations + 1)
    assert {"algorithm", "model", "seed", "iteration", "score", "best_score", "shoulder_height"} <= set(frame.columns)
    assert store.store_config(tmp_path) == CONFIG
    runs = [json.loads(line) for line in (tmp_path / store.RUNS_FILE).read_text().splitlines()]
    assert len(runs) == 1 and {"started", "commit", "command"} <= set(runs[0])


@pytest.mark.parametrize("arguments, message", [
    (["--grid.learners", "HC3"], "unknown learner 'HC3'; the learners are ['HC1', 'HC2', 'PG1', 'PG2', 'CMA', 'CMA-NH', 'TPE', 'GP']"),
    (["--simulator.noise", "-0.1"], "noise must be a non-negative fraction of the control range, got -0.1"),
    (["--simulator.nois", "0.1"], "unrecognized arguments: --simulator.nois"),
    (["--search.iterations", "many"], "search.iterations must be an integer, got 'many'"),
])
def test_the_command_line_reports_a_bad_setting_in_one_line_and_exits_2(tmp_path, capsys, arguments, message):
    with pytest.raises(SystemExit) as stop:
        main(["grid", "--store", str(tmp_path / "s"), "--no-progress", *arguments])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err


@pytest.mark.slow
def test_the_command_line_refuses_a_store_of_another_config_and_lists_every_setting(tmp_path, finished):
    copy_of(finished, tmp_path)
    command = [sys.executable, "-m", "quadlearn", "grid", "--store", str(tmp_path), "--no-progress",
               "--simulator.duration", "2.0", "--grid.learners", "HC2", "PG1", "--grid.seeds", "0"]
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert "differs in simulator.duration: 1.0 there, 2.0 here" in result.stderr
    helped = subprocess.run([sys.executable, "-m", "quadlearn", "grid", "--help"], capture_output=True,
                            text=True, check=True).stdout
    meanings = setting_help()
    for name in settings(default_config()):
        assert meanings[name], f"{name} has no comment beside its field to explain it"
        if name not in ("search.learner", "model.kind"):
            assert f"--{name}" in helped


def test_a_setting_added_after_the_stores_leaves_their_keys_alone_at_the_value_that_reproduces_them():
    from quadlearn.experiments.config import key_settings

    earlier = override(default_config(), {"search.redraws": 0, "simulator.control_limit": 0.0})  # their first values
    base = key_settings(earlier)
    assert "search.redraws" not in base and "simulator.control_limit" not in base
    changed = key_settings(override(earlier, {"search.redraws": 20, "simulator.control_limit": None}))
    assert changed == base | {"search.redraws": 20, "simulator.control_limit": None}


@dataclasses.dataclass(frozen=True)
class _Row:
    seed: int
    scores: list[float]  # [mm/s]
    limit: float | None = None


@dataclasses.dataclass(frozen=True)
class _Record:
    rows: list[_Row]
    by_run: dict[str, _Row]
    cells: list[tuple[str, str, int]]


def test_a_measurement_record_is_saved_and_read_back_as_its_type_and_a_misfit_names_its_field(tmp_path):
    from quadlearn.experiments.store import load_measurement, measurement_path, save_measurement

    record = _Record([_Row(0, [1.5, 2.0]), _Row(1, [3.0], 0.2)], {"HC1/0": _Row(2, [])}, [("HC1", "deterministic", 0)])
    save_measurement(tmp_path, "made", record, {"key": 1}, 0.0)
    assert load_measurement(tmp_path, "made", _Record) == record  # nested records and tuples rebuilt
    with pytest.raises(TypeError, match="a record is a dataclass instance, got dict"):
        save_measurement(tmp_path, "untyped", {"rows": []}, {"key": 1}, 0.0)
    saved = json.loads(measurement_path(tmp_path, "made").read_text())
    saved["rows"][0]["score"] = saved["rows"][0].pop("scores")  # a field renamed in the file
    measurement_path(tmp_path, "made").write_text(json.dumps(saved))
    with pytest.raises(ValueError, match=r"measurement 'made' .* is not a _Record: .*score"):
        load_measurement(tmp_path, "made", _Record)


def test_a_store_without_a_crawl_limit_reads_as_cutting_nothing_short_where_its_records_predate_the_share(tmp_path):
    path = tmp_path
    finished = (path, run_grid(override(CONFIG, {"simulator.crawl_limit": None}), path, progress=False))
    for cell in stored_cells(path):
        journal = Journal(path, cell, "")
        records = journal.read()
        journal.path.unlink()
        older = Journal(path, cell, "")
        for record in records:
            assert record["entry"].pop("perturbation_cut_short") is not None
            older.append(record)
    for cell, trace in load_traces(path).items():
        assert trace.perturbation_cut_short == finished[1][cell].perturbation_cut_short
        assert trace.perturbation_cut_short[1] == [0.0] * len(trace.perturbation_scores[1])


def test_another_studys_runs_are_read_at_the_seeds_asked_for(finished):
    from quadlearn.analysis.rescoring import finished_runs, finished_traces

    path, traces = finished
    assert set(finished_traces(path, seeds=(0, 5))) == set(traces) and finished_traces(path, seeds=(1,)) == {}
    assert finished_runs(path, seeds=(1,)).empty and len(finished_runs(path, seeds=(0,))) == len(finished_runs(path))


def test_a_saved_config_reads_as_it_was_made_a_setting_it_lacks_at_its_before_value_or_it_is_refused():
    saved = to_dict(default_config())
    del saved["simulator"]["crawl_limit"], saved["simulator"]["gait"]["load_feedforward"]  # added after it was saved
    made = from_dict(saved)
    assert made.simulator.crawl_limit is None and made.simulator.gait.load_feedforward is False  # their `before`
    assert default_config().simulator.crawl_limit is not None and default_config().simulator.gait.load_feedforward
    del saved["simulator"]["noise"], saved["search"]["epsilon"]  # there from the start: no value before them
    with pytest.raises(ValueError, match=r"lacks simulator\.noise, search\.epsilon, which have no value from before"):
        from_dict(saved)


def test_the_searches_step_by_the_epsilon_that_gait_params_names():
    from quadlearn.simulation.gait import GaitParams

    assert default_config().search.epsilon == tuple(GaitParams.EPSILON.to_array())
