"""Writing a notebook's products (figures, tables, raw data) with a manifest that says how each was made.

Each file written through `Artifacts` gets an entry in `<output_dir>/manifest.json`: the notebook, its
parameters, the seeds, the git commit of the code (with "-dirty" when the tree had uncommitted changes), the
time it was written and the seconds since the notebook started.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd

from quadlearn.provenance import code_version

MANIFEST = "manifest.json"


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
        path = self.output_dir / f"{name}.png"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        return self._record(path)

    def table(self, frame: pd.DataFrame, name: str, floatfmt: str = ".3g", **recompute: str) -> Path:
        """Save a table as `<name>.csv` and `<name>.md`; return the CSV's path. `recompute` (computed_by, source)
        goes into the CSV's manifest entry."""
        csv, markdown = self.output_dir / f"{name}.csv", self.output_dir / f"{name}.md"
        frame.to_csv(csv, index=False)
        markdown.write_text(frame.to_markdown(index=False, floatfmt=floatfmt) + "\n")
        self._record(markdown)
        return self._record(csv, **recompute)

    def derived_table(self, name: str, function: Callable[[dict], pd.DataFrame], data: dict,
                      data_name: str | None = None, floatfmt: str = ".3g", source: str | Path | None = None
                      ) -> pd.DataFrame:
        """Save the table `function(data)` as `<name>.csv` and `.md` and return it; the manifest names the function
        and the data's file, so the table can be recomputed from the saved data alone. The data is a study's saved
        measurement at `source`, or else is saved here as `data/<data_name or name>.json`."""
        if source is None:
            source = self.data(data, data_name or name)
        table = function(json.loads(json.dumps(data)))  # exactly what a later reader of the file gets
        self.table(table, name, floatfmt, computed_by=f"{function.__module__}:{function.__qualname__}",
                   source=self._relative(source))
        return table

    def data(self, obj, name: str) -> Path:
        """Save JSON-serialisable raw data as `data/<name>.json` and return its path."""
        path = self.output_dir / "data" / f"{name}.json"
        path.parent.mkdir(exist_ok=True)
        path.write_text(json.dumps(obj, indent=1))
        return self._record(path)

    def record(self, path: str | Path) -> Path:
        """Record a file written some other way (a playback page, a video) in the manifest; return its path."""
        return self._record(Path(path))

    def _relative(self, path: str | Path) -> str:
        """Return a file's name as the manifest keeps it: relative to the output folder (a store's file in another
        data folder with "../")."""
        return Path(os.path.relpath(Path(path).resolve(), self.output_dir.resolve())).as_posix()

    def _record(self, path: Path, **extra: str) -> Path:
        manifest_path = self.output_dir / MANIFEST
        manifest = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
        manifest[self._relative(path)] = {
            "notebook": self.notebook, "parameters": self.parameters, "seeds": self.seeds, "commit": self.commit,
            "written": datetime.now(UTC).isoformat(timespec="seconds"),
            "seconds_since_start": round(time.perf_counter() - self._started, 1), **extra}
        manifest_path.write_text(json.dumps(dict(sorted(manifest.items())), indent=1) + "\n")
        return path


def prune_manifest(output_dir: str | Path) -> list[str]:
    """Drop the manifest's entries whose files no longer exist (a product renamed or retired); return their names."""
    path = Path(output_dir) / MANIFEST
    manifest = json.loads(path.read_text())
    gone = [name for name in manifest if not (Path(output_dir) / name).is_file()]
    path.write_text(json.dumps({k: v for k, v in manifest.items() if k not in gone}, indent=1) + "\n")
    return gone
