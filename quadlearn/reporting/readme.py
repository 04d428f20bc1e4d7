"""Keeping README.md's result tables equal to what the notebooks wrote into figures/.

README.md marks each copied table as `<!-- figures/NAME.md -->` ... `<!-- end -->`; `refresh` replaces the text
between the markers with the current file, so the README never holds a number typed by hand.

    python -m quadlearn.reporting.readme   # run by the main job after the notebooks
"""

from __future__ import annotations

import re
from pathlib import Path

from quadlearn.provenance import ROOT

_BLOCK = re.compile(r"(<!-- (figures/[\w./-]+\.md) -->\n)(.*?)(<!-- end -->)", re.DOTALL)


def refresh(text: str, root: Path = ROOT) -> str:
    """Return README text with every marked block replaced by the current contents of the file it names."""
    return _BLOCK.sub(lambda m: m.group(1) + (root / m.group(2)).read_text() + m.group(4), text)


def main() -> None:
    readme = ROOT / "README.md"
    readme.write_text(refresh(readme.read_text()))


if __name__ == "__main__":
    main()
