"""The committed results are what the committed data and code give: nothing in figures/ is edited by hand."""

import json

import pandas as pd
import pytest

import quadlearn as ql
from quadlearn.provenance import ROOT
from quadlearn.reporting import readme, results
from quadlearn.reporting.notebook_runner import FIGURES

DATA = FIGURES / "data"
CHAPTER5 = results.chapter5_tables(DATA / "grid", results.load_trials(FIGURES), ql.GaitParams.initial())


@pytest.mark.parametrize("name", sorted(CHAPTER5))
def test_every_chapter_5_table_recomputes_from_the_committed_data(name):
    committed = pd.read_csv(FIGURES / f"{name}.csv")
    pd.testing.assert_frame_equal(CHAPTER5[name].reset_index(drop=True), committed, check_dtype=False, rtol=1e-12,
                                  obj=name)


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
