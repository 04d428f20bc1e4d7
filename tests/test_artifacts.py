"""What the main job writes does not move with the CPU: numbers a few ulps apart give the same bytes, an unchanged
file keeps its manifest entry, and the committed-results checks allow exactly the stated tolerance."""

import io
import json

import numpy as np
import pandas as pd
import pytest

from quadlearn.reporting.artifacts import (
    ABSOLUTE,
    MANIFEST,
    SIGNIFICANT,
    TOLERANCE,
    Artifacts,
    csv_text,
    data_text,
    same_image,
)
from tests.tolerance import assert_same_table, close

VALUES = [788.6467235552777, 2.0808829739393326, 0.23275811659958573, 12.608171720998754, 1e-3, 42.0]


def nudged(values, ulps=3):
    """Return the values moved by a few units in the last place, as another CPU's SIMD path may give them."""
    return [float(v + ulps * np.spacing(v)) for v in values]


def test_a_table_from_numbers_a_few_ulps_apart_is_written_byte_for_byte_the_same():
    table = pd.DataFrame({"name": ["a", "b", "c", "d", "e", "f"], "value": VALUES, "cancelled": [0.0, 8.9e-16] * 3})
    again = table.assign(value=nudged(VALUES), cancelled=[2.8e-17, 0.0] * 3)
    assert csv_text(again) == csv_text(table)
    assert data_text({"x": nudged(VALUES)}) == data_text({"x": VALUES})
    assert csv_text(table.assign(value=[v * (1 + 10 ** -(SIGNIFICANT - 2)) for v in VALUES])) != csv_text(table)


def test_the_committed_checks_pass_within_the_tolerance_and_fail_past_it():
    assert close({"a": VALUES, "b": [1, "x"]}, {"a": nudged(VALUES), "b": [1, "x"]})
    assert close(0.0, 8.9e-16) and not close(0.0, 100 * ABSOLUTE)
    past = VALUES[:2] + [VALUES[2] * (1 + 10 * TOLERANCE)] + VALUES[3:]
    assert not close(VALUES, past)
    assert not close({"a": 1.0}, {"b": 1.0}) and not close([1.0], [1.0, 2.0]) and not close("x", "y")
    table = pd.DataFrame({"name": list("abcdef"), "value": VALUES})
    assert_same_table(table.assign(value=nudged(VALUES)).to_csv(index=False), table.to_csv(index=False), "nudged")
    with pytest.raises(AssertionError):
        assert_same_table(table.assign(value=past).to_csv(index=False), table.to_csv(index=False), "past")


def test_an_unchanged_file_keeps_its_bytes_and_its_manifest_entry(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def drawn(values):
        figure, axis = plt.subplots()
        axis.plot(values)
        return figure

    table = pd.DataFrame({"value": VALUES})
    first = Artifacts(tmp_path, "nb", {"profile": "full"})
    first.table(table, "t")
    first.figure(drawn(VALUES), "f")
    entries = json.loads((tmp_path / MANIFEST).read_text())
    pictures = (tmp_path / "f.png").read_bytes()
    second = Artifacts(tmp_path, "nb", {"profile": "full"})
    second.commit = "another commit"
    second.table(table.assign(value=nudged(VALUES)), "t")
    second.figure(drawn([v * (1 + 1e-12) for v in VALUES]), "f")  # a line a trillionth away: the same pixels
    assert json.loads((tmp_path / MANIFEST).read_text()) == entries
    assert (tmp_path / "f.png").read_bytes() == pictures
    second.table(table.assign(value=[v + 1 for v in VALUES]), "t")
    assert json.loads((tmp_path / MANIFEST).read_text())["t.csv"]["commit"] == "another commit"
    plt.close("all")


def test_images_count_as_the_same_only_within_the_pixel_tolerance():
    from PIL import Image

    def png(pixels):
        buffer = io.BytesIO()
        Image.fromarray(pixels.astype(np.uint8)).save(buffer, format="PNG")
        return buffer.getvalue()

    base = np.full((20, 20, 3), 200)
    speck = base.copy()
    speck[0, 0] = 190
    assert same_image(png(base), png(speck))
    assert not same_image(png(base), png(base - 40))
    assert not same_image(png(base), png(np.full((20, 21, 3), 200)))


def test_replayed_trials_count_as_the_same_within_the_trial_tolerance_only():
    from tests.tolerance import TRIAL_TOLERANCE, close_trials

    saved = [926.1364216858909, 210.7892293203586]
    assert close_trials([928.6669523461934, 210.1236219936311], saved)  # another SIMD path's replay of them
    assert not close_trials([saved[0] * (1 + 2 * TRIAL_TOLERANCE), saved[1]], saved)
    assert not close_trials(saved[:1], saved)


def test_a_saved_wide_table_shows_its_key_columns_and_links_the_whole_table():
    from quadlearn.reporting import shown

    wide = pd.DataFrame({f"column {k}": [float(k)] for k in range(12)})
    assert shown.html_of(wide) == wide.to_html(index=False, notebook=True)  # never saved: as pandas, no bare index
    assert shown.html_of(wide.set_index("column 0")) == wide.set_index("column 0")._repr_html_()
    wide.attrs["table"] = "some_table"
    page = shown.html_of(wide)
    assert "column 7" in page and "column 8" not in page and 'href="../some_table.md"' in page


def test_a_saved_table_shows_as_its_markdown_file_reads(tmp_path):
    import re

    from quadlearn.reporting import shown

    table = pd.DataFrame({"policy": ["initial", "optimized"], "values": [16, 40], "mm/s": [239.206042, 445.3638],
                          "improvement": [0.0, 0.861842]})
    Artifacts(tmp_path, "test", {}).table(table, "table5-3")
    markdown = (tmp_path / "table5-3.md").read_text()
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in markdown.splitlines()[2:]]
    page = shown.html_of(table)
    assert [cell.strip() for cell in re.findall(r"<td[^>]*>(.*?)</td>", page)] == [cell for row in rows for cell in row]
    assert "239.206042" not in page and "<th></th>" not in page and "0.862" in page
    assert shown.text_of(table) + "\n" == markdown


def test_every_key_column_is_a_column_of_its_committed_table():
    from quadlearn.provenance import ROOT
    from quadlearn.reporting import shown

    for path in sorted((ROOT / "figures").glob("*.csv")):
        columns = list(pd.read_csv(path, nrows=0).columns)
        if len(columns) > shown.MAX_COLUMNS:
            wanted = shown.KEY_COLUMNS.get(path.stem, shown.CLAIM_COLUMNS if path.stem.endswith("claims") else ())
            assert set(wanted) <= set(columns), f"{path.stem}: no column {sorted(set(wanted) - set(columns))}"
            assert len(shown.key_columns(pd.DataFrame(columns=columns), path.stem)) == shown.MAX_COLUMNS, path.stem
