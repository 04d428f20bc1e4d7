"""Run keys: their text is what the committed measurements hold, and parsing it is their inverse."""

import pytest

from quadlearn.experiments.keys import BudgetKey, GridRun, RunKey


@pytest.mark.parametrize("key, text", [
    (RunKey("HC1", "deterministic", 13), "HC1/deterministic/13"),
    (RunKey("CMA-NH", "nondeterministic", 0), "CMA-NH/nondeterministic/0"),
    (BudgetKey("PG2", 3, 100), "PG2/3/100"),
    (GridRun("blind crawl on a step, lag made up", 7), "blind crawl on a step, lag made up, seed 7"),
])
def test_a_key_round_trips_through_its_text(key, text):
    assert str(key) == text and type(key).parse(text) == key
    assert hash(type(key).parse(text)) == hash(key)


@pytest.mark.parametrize("text", ["HC1/deterministic", "HC1/deterministic/x", "HC1/deterministic/013",
                                  "HC1/a/b/13", "HC1//13", "HC1/deterministic/ 13", ""])
def test_a_malformed_run_key_names_the_text_and_the_expected_form(text):
    with pytest.raises(ValueError, match=f"'{text}' is not a RunKey: expected '<learner>/<model>/<seed>'"):
        RunKey.parse(text)


def test_other_keys_name_their_own_form():
    with pytest.raises(ValueError, match="'HC1/deterministic/13' is not a BudgetKey: expected '<learner>/<seed>/<budget>'"):
        BudgetKey.parse("HC1/deterministic/13")
    with pytest.raises(ValueError, match="'start, blind' is not a GridRun: expected '<grid>, seed <seed>'"):
        GridRun.parse("start, blind")


def test_a_journals_file_name_is_its_runs_key_and_reads_back_as_its_cell(tmp_path):
    from quadlearn.experiments import store

    cell = ("CMA-NH", "nondeterministic", 12)
    path = store.cell_path(tmp_path, cell)
    assert path.name == "CMA-NH__nondeterministic__12.journal"
    path.parent.mkdir(parents=True)
    path.write_text("")
    assert store.stored_cells(tmp_path) == [cell]
