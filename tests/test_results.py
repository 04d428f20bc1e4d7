"""The committed results are what the committed data and code give: nothing in figures/ is edited by hand."""

import importlib
import io
import json

import pandas as pd
import pytest

from quadlearn.experiments.config import override
from quadlearn.experiments.grid import run_cell
from quadlearn.experiments.store import load_traces, open_store, store_config
from quadlearn.provenance import ROOT
from quadlearn.reporting import readme, results
from quadlearn.reporting.notebook_runner import FIGURES
from quadlearn.simulation.gait import BOUND_REASONS

DATA = FIGURES / "data"
TRIALS = results.load_trials(FIGURES)
FALL_REGIME = DATA / "fall_regime" if (DATA / "fall_regime" / "config.json").exists() else None
CHAPTER5 = results.chapter5_tables(DATA / "grid", TRIALS) | results.analysis_tables(
    DATA / "grid", TRIALS, results.load_trials(FIGURES, "store_trials"), results.load_trials(FIGURES, "memo_wall_time"),
    FALL_REGIME)


@pytest.mark.parametrize("name", sorted(CHAPTER5))
def test_every_chapter_5_table_recomputes_from_the_committed_data(name):
    committed = pd.read_csv(FIGURES / f"{name}.csv")
    recomputed = pd.read_csv(io.StringIO(CHAPTER5[name].to_csv(index=False)))  # as a CSV reads it back
    pd.testing.assert_frame_equal(recomputed, committed, check_dtype=False, rtol=1e-12, obj=name)


MANIFEST = json.loads((FIGURES / "manifest.json").read_text())
DERIVED = {name: entry for name, entry in MANIFEST.items() if "computed_by" in entry}


@pytest.mark.parametrize("name", sorted(DERIVED))
def test_every_table_of_chapters_1_to_4_recomputes_from_its_saved_data(name):
    module, function = DERIVED[name]["computed_by"].split(":")
    data = json.loads((FIGURES / DERIVED[name]["source"]).read_text())
    table = getattr(importlib.import_module(module), function)(data)
    assert table.to_csv(index=False) == (FIGURES / name).read_text(), f"{name} differs from what its data gives"


def test_every_committed_table_is_recomputed_by_a_test():
    tables = {name.removesuffix(".csv") for name in MANIFEST if name.endswith(".csv")}
    recomputed = {name.removesuffix(".csv") for name in DERIVED} | set(CHAPTER5)
    assert tables - recomputed == {"run_times"}  # wall times of the main job: a measurement, not derived


def test_the_manifest_and_the_artifacts_match_one_to_one():
    manifest = json.loads((FIGURES / "manifest.json").read_text())
    for name, entry in manifest.items():
        assert (FIGURES / name).is_file(), f"manifest names a missing file: {name}"
        assert {"notebook", "parameters", "seeds", "commit", "seconds_since_start"} <= set(entry)
        assert entry["parameters"]["profile"] == "full"
    on_disk = {p.relative_to(FIGURES).as_posix() for p in FIGURES.rglob("*") if p.is_file()}
    store_cells = {name for name in on_disk if "/cells/" in name}  # each store's cells: described by its config and runs
    assert on_disk - store_cells - {"manifest.json"} == set(manifest)


def test_no_chapter_5_optimum_sits_at_a_bound_that_is_not_physical():
    for run, limits in TRIALS["limits"].items():
        for field, sides in limits.items():
            for direction, stop in sides.items():
                bound = {"down": "lower", "up": "upper"}[direction]
                assert stop != "the box" or (field, bound) in BOUND_REASONS, f"{run} sits at the box's {bound} {field}"


def test_every_chapter_5_optimum_is_a_crawl_with_two_feet_up_less_than_5_percent_of_the_time():
    worst = {run: sum(up) / len(up) for run, up in TRIALS["two_feet_up"].items()}
    assert max(worst.values()) < 0.05, max(worst.items(), key=lambda item: item[1])


def test_the_readme_tables_are_the_committed_ones():
    text = (ROOT / "README.md").read_text()
    assert "<!-- figures/table5-1_best_scores.md -->" in text
    assert readme.refresh(text) == text, "README.md differs from figures/: run python -m quadlearn.reporting.readme"


def test_the_current_code_reproduces_the_committed_store_bit_for_bit(tmp_path):
    config = override(store_config(DATA / "grid"), {"search.iterations": 2})
    open_store(tmp_path, config)
    for cell in [("HC1", "deterministic", 0), ("PG2", "nondeterministic", 1)]:
        again = run_cell(tmp_path, config, cell)
        stored = load_traces(DATA / "grid", iterations=2)[cell]
        assert again.policies == stored.policies and again.scores == stored.scores
        assert again.perturbation_scores == stored.perturbation_scores
