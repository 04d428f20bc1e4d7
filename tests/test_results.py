"""The committed results are what the committed data and code give: nothing in figures/ is edited by hand."""

import json

import pandas as pd

import quadlearn as ql
from quadlearn.experiments.grid import load_grid
from quadlearn.reporting import readme, results
from quadlearn.reporting.notebook_runner import FIGURES, ROOT

DATA = FIGURES / "data"


def committed(name):
    return pd.read_csv(FIGURES / f"{name}.csv")


def test_tables_5_1_to_5_3_recompute_from_the_committed_data():
    trials = json.loads((DATA / "chapter5_trials.json").read_text())
    grid = load_grid(DATA / "grid")
    recomputed = {
        "table5-1_best_scores": results.table_5_1(grid, trials["start"], trials["reevaluated"]),
        "table5-2_parameters": results.table_5_2(grid, ql.GaitParams.initial()),
        "table5-3_transfer_to_proxy": results.table_5_3(trials["proxy"]),
    }
    for name, table in recomputed.items():
        pd.testing.assert_frame_equal(table.reset_index(drop=True), committed(name), check_dtype=False, rtol=1e-12,
                                      obj=name)


def test_the_claims_table_recomputes_from_the_committed_data():
    grid = load_grid(DATA / "grid")
    claims = results.claims(grid, committed("table5-1_best_scores"), ql.GaitParams.initial())
    pd.testing.assert_frame_equal(claims, committed("claims"), check_dtype=False)


def test_the_manifest_and_the_artifacts_match_one_to_one():
    manifest = json.loads((FIGURES / "manifest.json").read_text())
    for name, entry in manifest.items():
        assert (FIGURES / name).is_file(), f"manifest names a missing file: {name}"
        assert {"notebook", "parameters", "seeds", "commit", "seconds_since_start"} <= set(entry)
        assert entry["parameters"]["profile"] == "full"
    on_disk = {p.relative_to(FIGURES).as_posix() for p in FIGURES.rglob("*") if p.is_file()}
    store_cells = {name for name in on_disk if name.startswith("data/grid/cells/")}  # described by data/grid/*
    assert on_disk - store_cells - {"manifest.json"} == set(manifest)


def test_the_readme_tables_are_the_committed_ones():
    text = (ROOT / "README.md").read_text()
    assert "<!-- figures/table5-1_best_scores.md -->" in text
    assert readme.refresh(text) == text, "README.md differs from figures/: run python -m quadlearn.reporting.readme"
