"""Writing a notebook's products (figures, tables, raw data) with a manifest that says how each was made.

Each file written through `Artifacts` gets an entry in `<output_dir>/manifest.json`: the notebook, its
parameters, the seeds, the file's digest, the git commit of the code (with "-dirty" when the tree had uncommitted
changes), the time it was written and the seconds since the notebook started.

What is written does not move with the CPU. numpy's SIMD paths (AVX-512 or not) differ from CPU to CPU in the last
one or two of a float's 17 digits, so numbers are written with SIGNIFICANT digits, and the tests that compare
committed numbers with recomputed ones allow TOLERANCE. A file whose content is unchanged is left as it is, and so
is its manifest entry, and a figure whose pixels differ from the committed one by at most IMAGE_TOLERANCE is kept:
a rerun on another machine leaves the committed files as they were when no result changed.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import io
import json
import math
import os
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd

from quadlearn.experiments.store import record_from
from quadlearn.provenance import code_version

MANIFEST = "manifest.json"
SIGNIFICANT = 10  # significant digits of every number written into a table or data file
ABSOLUTE = 1e-12  # a number written smaller than this is written as 0: the rest of a cancellation, not a result
TOLERANCE = 1e-8  # relative: how far a committed number and one recomputed on another CPU may differ
IMAGE_TOLERANCE = 1.0  # RMS difference of pixels (0-255) under which a figure counts as unchanged
NOTEBOOK_DATA = "notebook_data"  # the folder, under the output folder, of the raw data notebooks save beside tables
FLOATFMT = ".3g"  # how a table's Markdown file (and a notebook) shows its floats, unless a table says otherwise


def rounded(value):
    """Return JSON-able data with every float rounded to SIGNIFICANT digits, and to 0 under ABSOLUTE (ints, strings
    and None unchanged)."""
    if isinstance(value, float | np.floating):
        if not math.isfinite(value):
            return float(value)
        return float(f"{value:.{SIGNIFICANT}g}") if abs(value) >= ABSOLUTE else 0.0
    if isinstance(value, dict):
        return {key: rounded(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [rounded(item) for item in value]
    return value


def rounded_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """Return a table with every float `rounded`."""
    return frame.apply(lambda column: column.map(rounded) if column.dtype.kind in "fO" else column)


def csv_text(frame: pd.DataFrame) -> str:
    """Return a table as its CSV file holds it: floats `rounded`."""
    return rounded_frame(frame).to_csv(index=False)


def markdown_text(frame: pd.DataFrame, floatfmt: str = FLOATFMT, tablefmt: str = "pipe") -> str:
    """Return a table as its Markdown file shows it: floats `rounded`, then at `floatfmt`, and no index (`tablefmt`
    "html": the same cells as HTML, as a notebook shows them)."""
    return rounded_frame(frame).to_markdown(index=False, floatfmt=floatfmt, tablefmt=tablefmt)


def data_text(obj) -> str:
    """Return raw data as its JSON file holds it: floats with SIGNIFICANT digits."""
    return json.dumps(rounded(obj), indent=1)


def same_image(old: bytes, new: bytes, tolerance: float = IMAGE_TOLERANCE) -> bool:
    """Return whether two images (PNG, or GIF frame by frame) have the same size and frames, each with pixels whose
    RMS difference (0-255) is at most `tolerance`."""
    from PIL import Image, ImageSequence  # the "playback" extra

    frames = [[np.asarray(frame.convert("RGBA"), dtype=float) for frame in ImageSequence.Iterator(Image.open(
        io.BytesIO(image)))] for image in (old, new)]
    return len(frames[0]) == len(frames[1]) and all(
        a.shape == b.shape and float(np.sqrt(np.mean((a - b) ** 2))) <= tolerance for a, b in zip(*frames))


def write_if_changed(path: Path, content: str | bytes) -> None:
    """Write `content` to `path` unless the file already holds it."""
    content = content.encode() if isinstance(content, str) else content
    if not (path.is_file() and path.read_bytes() == content):
        path.write_bytes(content)


def write_image_if_changed(path: Path, image: bytes) -> None:
    """Write an image (PNG or GIF) to `path` unless the file there is the `same_image`."""
    if not (path.is_file() and same_image(path.read_bytes(), image)):
        path.write_bytes(image)


class Artifacts:
    """Saves figures and tables under `output_dir` and records each in the manifest."""

    def __init__(self, output_dir: str | Path, notebook: str, parameters: dict, seeds: list[int] | None = None):
        self.output_dir = Path(output_dir)
        self.output_dir.mkdir(parents=True, exist_ok=True)
        self.notebook, self.parameters, self.seeds = notebook, parameters, seeds or []
        self.commit = code_version()
        self._started = time.perf_counter()

    def figure(self, fig, name: str) -> Path:
        """Save a matplotlib figure as `<name>.png` and return its path."""
        path, buffer = self.output_dir / f"{name}.png", io.BytesIO()
        fig.savefig(buffer, format="png", dpi=120, bbox_inches="tight")
        write_image_if_changed(path, buffer.getvalue())
        return self._record(path)

    def table(self, frame: pd.DataFrame, name: str, floatfmt: str = FLOATFMT, **recompute: str) -> Path:
        """Save a table as `<name>.csv` and `<name>.md`, and name the frame after it and its format
        (`frame.attrs["table"]` and `["floatfmt"]`, what `shown` links to and shows it by); return the CSV's path.
        `recompute` (computed_by, source) goes into the CSV's manifest entry."""
        frame.attrs["table"], frame.attrs["floatfmt"] = name, floatfmt
        csv, markdown = self.output_dir / f"{name}.csv", self.output_dir / f"{name}.md"
        write_if_changed(markdown, markdown_text(frame, floatfmt) + "\n")
        write_if_changed(csv, csv_text(frame))
        self._record(markdown)
        return self._record(csv, **recompute)

    def derived_table(self, name: str, function: Callable, data, data_name: str | None = None, floatfmt: str = FLOATFMT,
                      source: str | Path | None = None) -> pd.DataFrame:
        """Save the table `function(data)` as `<name>.csv` and `.md` and return it; the manifest names the function,
        the data's file and, for a record (a dataclass), its type, so the table can be recomputed from the saved
        data alone (`recompute`). The data is a study's saved measurement at `source`, or else is saved here as
        `notebook_data/<data_name or name>.json`."""
        record = dataclasses.is_dataclass(data)
        plain = dataclasses.asdict(data) if record else data
        saved = source is None
        if saved:
            source = self.data(plain, data_name or name)
        read = json.loads(data_text(plain) if saved else json.dumps(plain))  # what a reader of the file gets
        kind = {"record": f"{type(data).__module__}:{type(data).__qualname__}"} if record else {}
        table = function(record_from(type(data), read) if record else read)
        self.table(table, name, floatfmt, computed_by=f"{function.__module__}:{function.__qualname__}",
                   source=self._relative(source), **kind)
        return table

    def data(self, obj, name: str) -> Path:
        """Save JSON-serialisable raw data as `notebook_data/<name>.json` (NOTEBOOK_DATA) and return its path."""
        path = self.output_dir / NOTEBOOK_DATA / f"{name}.json"
        path.parent.mkdir(exist_ok=True)
        write_if_changed(path, data_text(obj))
        return self._record(path)

    def record(self, path: str | Path) -> Path:
        """Record a file written some other way (a playback page, a video) in the manifest; return its path."""
        return self._record(Path(path))

    def _relative(self, path: str | Path) -> str:
        """Return a file's name as the manifest keeps it: relative to the output folder (a store's file in another
        data folder with "../")."""
        return Path(os.path.relpath(Path(path).resolve(), self.output_dir.resolve())).as_posix()

    def _record(self, path: Path, **extra: str) -> Path:
        """Enter a file in the manifest; an entry that names the same content made the same way stays as it was."""
        manifest_path = self.output_dir / MANIFEST
        manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
        made = {"notebook": self.notebook, "parameters": self.parameters, "seeds": self.seeds,
                "sha256": hashlib.sha256(path.read_bytes()).hexdigest()[:16], **extra}
        entry = manifest.get(self._relative(path), {})
        if all(entry.get(key) == value for key, value in json.loads(json.dumps(made)).items()):
            return path
        manifest[self._relative(path)] = {
            **made, "commit": self.commit,
            "written": datetime.now(UTC).isoformat(timespec="seconds"),
            "seconds_since_start": round(time.perf_counter() - self._started, 1)}
        write_if_changed(manifest_path, json.dumps(dict(sorted(manifest.items())), indent=1) + "\n")
        return path


def recompute(entry: dict, output_dir: str | Path) -> pd.DataFrame:
    """Return the table a manifest entry of `derived_table` names, computed again from its saved data."""
    def named(name: str):
        module, attribute = name.split(":")
        return functools.reduce(getattr, attribute.split("."), importlib.import_module(module))

    data = json.loads((Path(output_dir) / entry["source"]).read_text())
    return named(entry["computed_by"])(record_from(named(entry["record"]), data) if "record" in entry else data)


def prune_manifest(output_dir: str | Path) -> list[str]:
    """Drop the manifest's entries whose files no longer exist (a product renamed or retired); return their names."""
    path = Path(output_dir) / MANIFEST
    manifest = json.loads(path.read_text())
    gone = [name for name in manifest if not (Path(output_dir) / name).is_file()]
    write_if_changed(path, json.dumps({k: v for k, v in manifest.items() if k not in gone}, indent=1) + "\n")
    return gone
