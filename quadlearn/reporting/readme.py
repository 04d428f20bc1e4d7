"""Keeping README.md's generated blocks equal to what the notebooks wrote into figures/.

README.md marks each copied table as `<!-- figures/NAME.md -->` ... `<!-- end -->` and each table made here as
`<!-- made: NAME -->` ... `<!-- end -->` (NAME in GENERATED); `refresh` replaces the text between the markers, so
the README never holds a number typed by hand.

    python -m quadlearn.reporting.readme   # run by the main job after the notebooks
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from quadlearn.provenance import ROOT

_BLOCK = re.compile(r"(<!-- (figures/[\w./-]+\.md) -->\n)(.*?)(<!-- end -->)", re.DOTALL)
_MADE = re.compile(r"(<!-- made: (\w+) -->\n)(.*?)(<!-- end -->)", re.DOTALL)
# a claim's model, as chapter 5's rules name it: "(deterministic)", "(nondeterministic; margin 25%)", ", deterministic)"
_MODEL = re.compile(r" \((non)?deterministic\)|(?<=\()(non)?deterministic; |; (non)?deterministic(?=[;)])")
THESIS_WIDTH = 36  # characters of the thesis's statement shown (the full text is in figures/claims.md)
LINE_WIDTH = 160  # a row longer than this shows less of the thesis's statement (README.md fits on a page)
CLAIM_WIDTH = 64  # characters of a claim shown, with the pair compared where a claim has several
MODELS = {"deterministic": "det.", "nondeterministic": "nondet."}


def short(value: float) -> str:
    """Return a number with two significant digits, without an exponent (478 -> 480, 0.0147 -> 0.015)."""
    return f"{float(f'{value:.2g}'):g}"


def _model(claim: dict) -> str:
    """Return the model a claim is about: the one its text names as its qualifier, else the one both sides share."""
    named = _MODEL.search(claim["claim"])
    if named:
        return "nondeterministic" if "nondeterministic" in named.group(0) else "deterministic"
    sides = [side.split()[0].split("/")[-1] for side in (claim["A"], claim["B"])]
    return sides[0] if sides[0] == sides[1] and sides[0] in MODELS else ""


def _statement(text: str) -> str:
    """Return a claim's statement without its model and without how it is measured (what follows a colon outside
    parentheses)."""
    text, depth = _MODEL.sub("", text), 0
    for k, character in enumerate(text):
        depth += {"(": 1, ")": -1}.get(character, 0)
        if character == ":" and depth == 0:
            return text[:k]
    return text


def _initials(learner: str) -> str:
    """Return a learner's short name: "Hill Climbing 1" -> "HC1"."""
    *words, number = learner.split()
    return "".join(word[0] for word in words) + number


def _clipped(text: str, width: int) -> str:
    return text if len(text) <= width else text[:width - 2].rsplit(" ", 1)[0] + " …"


def _percent(improvement: float) -> str:
    """Return an improvement over the start (score / start - 1) as a signed percentage: +297% is 67 -> 266 mm/s."""
    return f"{100 * improvement:+.0f}%"


def reproduction_table(root: Path = ROOT) -> str:
    """Return the reproduction at a glance as Markdown: Table 5.1's best scores beside the thesis's, then each of the
    thesis's claims (figures/claims.csv, both models in one row) with the thesis's statement, our difference A - B
    with its 95% interval, and the verdict."""
    rows = []
    best = pd.read_csv(root / "figures" / "table5-1_best_scores.csv")
    for algorithm, runs in best.groupby("algorithm", sort=False):
        runs = runs.set_index("model").loc[list(MODELS)]
        rows.append({
            "thesis's result or claim": f"Table 5.1: {_initials(algorithm)}'s best score, det. / nondet.",
            "thesis": " / ".join(f"{s:g}" for s in runs["thesis [mm/s]"]) + " mm/s ("
                      + " / ".join(_percent(x) for x in runs["thesis improvement"]) + ")",
            "ours, 95% interval": " / ".join(f"{short(m)} [{short(lo)}, {short(hi)}]" for m, lo, hi in zip(
                runs["re-scored, mean [mm/s]"], runs["95% interval, low"], runs["95% interval, high"])) + " mm/s ("
                + " / ".join(_percent(x) for x in runs["improvement over start (re-scored)"]) + ")",
            "verdict": "a magnitude"})
    claims = pd.read_csv(root / "figures" / "claims.csv")
    families: dict[tuple[str, str], dict] = {}
    for claim in claims.to_dict("records"):
        head = _statement(claim["claim"])
        measured = head != _MODEL.sub("", claim["claim"])
        pair = " vs ".join(side.split("/")[0].split()[0] for side in (claim["A"], claim["B"]))
        family = families.setdefault((head, pair if measured else ""), {"thesis": claim["thesis"], "ours": [],
                                                                         "verdicts": []})
        difference = claim["difference (A - B)"]
        family["ours"].append(f"{MODELS.get(_model(claim), '')} {'+' if difference >= 0 else ''}{short(difference)} "
                              f"[{short(claim['95% interval, low'])}, {short(claim['95% interval, high'])}]".strip())
        family["verdicts"].append(claim["verdict"])
    repeated = pd.Series([head for head, _ in families]).value_counts()
    for (head, pair), family in families.items():
        verdicts = family["verdicts"]
        pair = f" ({pair})" if pair and repeated[head] > 1 else ""
        row = {"thesis's result or claim": _clipped(head, CLAIM_WIDTH - len(pair)) + pair, "thesis": "",
               "ours, 95% interval": "; ".join(family["ours"]),
               "verdict": verdicts[0] if len(set(verdicts)) == 1 else " / ".join(verdicts)}
        room = LINE_WIDTH - len(markdown(pd.DataFrame([row])).splitlines()[-1])
        rows.append(row | {"thesis": _clipped(str(family["thesis"]), min(THESIS_WIDTH, room))})
    return markdown(pd.DataFrame(rows))


def markdown(frame: pd.DataFrame) -> str:
    """Return a table as unpadded Markdown, one line a row (text cells as they are)."""
    lines = ["| " + " | ".join(frame.columns) + " |", "|" + "---|" * len(frame.columns)]
    lines += ["| " + " | ".join(str(value) for value in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines) + "\n"


GENERATED = {"reproduction": reproduction_table}


def refresh(text: str, root: Path = ROOT) -> str:
    """Return README text with every marked block replaced by the current contents of the file it names, or by the
    table GENERATED makes."""
    text = _BLOCK.sub(lambda m: m.group(1) + (root / m.group(2)).read_text() + m.group(4), text)
    return _MADE.sub(lambda m: m.group(1) + GENERATED[m.group(2)](root) + m.group(4), text)


def main() -> None:
    readme = ROOT / "README.md"
    readme.write_text(refresh(readme.read_text()))


if __name__ == "__main__":
    main()
