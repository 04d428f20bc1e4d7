"""What a notebook shows of a table it saved: its key columns, at most MAX_COLUMNS, and a link to the whole table.

`Artifacts.table` names each table it writes and the format of its floats (`frame.attrs["table"]`, `["floatfmt"]`);
`install()`, called once in a notebook, makes IPython show such a table as its Markdown file shows it (the same
rounding, no index), by KEY_COLUMNS (or its first MAX_COLUMNS) with a link to `figures/<name>.md`, relative to the
executed copies in `figures/notebooks/`. Tables of MAX_COLUMNS or fewer show whole; frames that were never saved show
as pandas shows them, less a bare RangeIndex.
"""

from __future__ import annotations

import html

import pandas as pd

from quadlearn.reporting.artifacts import FLOATFMT, markdown_text

MAX_COLUMNS = 8
EXECUTED_TO_FIGURES = ".."  # from figures/notebooks/, where the executed copies are read, to figures/
CLAIM_COLUMNS = ("claim", "verdict", "difference (A - B)", "95% interval, low", "95% interval, high",
                 "detectable at 80% power", "design", "thesis")
KEY_COLUMNS = {
    "space_tracking": ("cycle rate [Hz]", "policies", "speed, mean [mm/s]", "saturated controls, median",
                       "tracking RMS, median [mm]", "tracking RMS, 95th percentile [mm]",
                       "crawls in every trial (share of policies)", "a foot drags (share of policies)"),
    "table5-1_best_scores": ("algorithm", "model", "held score, mean [mm/s]", "re-scored, mean [mm/s]",
                             "95% interval, low", "95% interval, high", "re-scored [leg lengths/s]", "thesis [mm/s]"),
    "table5-3_transfer_to_proxy": ("policy (simulated hardware proxy)", "mm/s", "sd [mm/s]", "leg lengths/s",
                                   "thesis mm/s (Aibo)", "thesis leg lengths/s", "improvement", "thesis improvement"),
    "table4-1_bounds": ("parameter", "unit", "lower (box)", "why lower", "reachable lowest", "upper (box)",
                        "why upper", "reachable highest"),
    "gait_fixed_choices": ("variant", "reachable", "speed [mm/s]", "change from ours [mm/s]", "95% low", "95% high",
                           "two or more feet up", "tracking error RMS [mm]"),
    "gait_sway_amplitude": ("policy", "cycle rate [Hz]", "sway [m]", "sway acceleration [m/s^2]", "speed [mm/s]",
                            "two or more feet up", "falls", "least foot rise [m]"),
    "reachable_intervals": ("policy", "parameter", "unit", "own value", "lowest", "ended below by", "highest",
                            "ended above by"),
    "space_boundary": ("algorithm", "model", "perturbations", "drawn again", "redraws when drawn again, mean",
                       "left out after every redraw", "cut back", "share of a step kept, mean"),
    "memo_wall_time": ("learner", "iterations", "model", "runs", "wall time, mean [s]", "trials simulated, mean",
                       "memo hits, mean", "seconds per trial simulated"),
    "learners_final_scores": ("learner", "model", "seeds", "re-scored, mean [mm/s]", "95% interval, low",
                              "95% interval, high", "leg lengths/s", "two or more feet up, worst run"),
    "learners_optimum_regions": ("learner", "model", "speed", "fore_step", "aft_step", "leg_width",
                                 "distance to HC1's optima [eps], mean", "95% interval, high"),
    "learners_recommendations": ("model", "fewest trials to HC1's score", "median trials", "verdict on the budget",
                                 "highest final score", "its re-scored mean [mm/s]", "95% interval, low",
                                 "95% interval, high"),
    "learners_trials_to_reach": ("learner", "model", "target [mm/s]", "trials to reach, median", "95% interval, low",
                                 "95% interval, high", "runs not reaching it", "verdict"),
    "robot_budget_recommendations": ("budget [trials]", "use", "starting from", "re-scored on the proxy [mm/s]",
                                     "minus the simulation's optimum [mm/s]", "difference, low", "difference, high",
                                     "verdict against the simulation's optimum"),
    "robot_budget_scores": ("budget [trials]", "start", "learner", "re-scored on the proxy [mm/s]",
                            "minus the simulation's optimum [mm/s]", "difference, low", "difference, high",
                            "falls while learning, mean"),
    "terrain_transfer": ("group", "runs", "flat, mean [mm/s]", "flat: fell (share)", "bumps, mean [mm/s]",
                         "bumps, low", "bumps, high", "kept on bumps (share of flat)"),
    "terrain_obstacles": ("policy", "obstacle", "flat speed [mm/s]", "highest crossed [m]",
                          "highest crossed [leg lengths]", "next height [m]", "next: crossed late (share)",
                          "next: stopped, front feet up, no hind foot (share)"),
    "terrain_aware_designs": ("policy", "obstacle", "flat speed [mm/s]", "highest crossed [m]",
                              "highest crossed [leg lengths]", "next height [m]",
                              "next: stopped, front and hind feet up (share)", "next: beyond reach [mm]"),
    "terrain_aware_learned_on_the_step": ("learned on the 12 cm step", "seeds", "highest crossed, median [m]",
                                          "lowest [m]", "highest [m]", "seeds crossing 0.18 m",
                                          "next: stopped, front and hind feet up (share)", "next: beyond reach [mm]"),
    "terrain_learned_parameters": ("group", "runs", "shoulder_height", "speed", "lift_height", "fore_step",
                                   "aft_step", "leg_width"),
    "terrain_bump_sweep": ("policy", "bump height [m]", "trials", "speed, mean [mm/s]", "sd",
                           "share of its flat speed", "fell (share)", "|heading drift|, mean [deg]"),
    "terrain_roughness": ("ground", "kind", "peak height [m]", "RMS height [m]", "slope, median [deg]",
                          "slope, 95th percentile [deg]", "slope, largest [deg]", "dominant wavelength [m]"),
}


def key_columns(frame: pd.DataFrame, name: str) -> list[str]:
    """Return the columns a notebook shows of the saved table `name`: its KEY_COLUMNS (a claims table's
    CLAIM_COLUMNS), else its first MAX_COLUMNS; those the frame has, in its order."""
    wanted = KEY_COLUMNS.get(name, CLAIM_COLUMNS if name.endswith("claims") else tuple(frame.columns[:MAX_COLUMNS]))
    return [column for column in frame.columns if column in wanted][:MAX_COLUMNS]


def html_of(frame: pd.DataFrame) -> str:
    """Return a frame as a notebook shows it in HTML (see the module's docstring)."""
    name = frame.attrs.get("table")
    if name is None:
        return frame.to_html(index=False, notebook=True, **_limits()) if _bare(frame) else frame._repr_html_()
    page = _as_saved(frame, name, "html")
    if len(frame.columns) <= MAX_COLUMNS:
        return page
    link = f"{EXECUTED_TO_FIGURES}/{name}.md"
    return (page + f'<p>{MAX_COLUMNS} key columns of {len(frame.columns)}; '
            f'the whole table: <a href="{html.escape(link)}">figures/{html.escape(name)}.md</a></p>')


def text_of(frame: pd.DataFrame) -> str:
    """Return a frame as a notebook shows it in plain text: a saved table's shown columns as Markdown."""
    name = frame.attrs.get("table")
    if name is None:
        return frame.to_string(index=False, **_limits()) if _bare(frame) else repr(frame)
    text = _as_saved(frame, name, "pipe")
    if len(frame.columns) <= MAX_COLUMNS:
        return text
    return text + f"\n{MAX_COLUMNS} key columns of {len(frame.columns)}; the whole table: figures/{name}.md"


def _as_saved(frame: pd.DataFrame, name: str, tablefmt: str) -> str:
    """Return the saved table `name` as its Markdown file shows it (`tablefmt` "html" or "pipe"): all columns of a
    narrow one, else its `key_columns`."""
    columns = list(frame.columns) if len(frame.columns) <= MAX_COLUMNS else key_columns(frame, name)
    return markdown_text(frame[columns], frame.attrs.get("floatfmt", FLOATFMT), tablefmt)


def _bare(frame: pd.DataFrame) -> bool:
    """Return whether a frame's index only counts its rows (0, 1, 2, ... without a name)."""
    return frame.index.equals(pd.RangeIndex(len(frame))) and frame.index.name is None


def _limits() -> dict:
    """Return pandas' display limits, for a frame shown without its index."""
    return {"max_rows": pd.get_option("display.max_rows"), "max_cols": pd.get_option("display.max_columns"),
            "show_dimensions": pd.get_option("display.show_dimensions")}


def install() -> None:
    """Make the running IPython show frames by `html_of` and `text_of` (nothing outside IPython)."""
    from IPython import get_ipython

    shell = get_ipython()
    if shell is not None:
        formatters = shell.display_formatter.formatters
        formatters["text/html"].for_type(pd.DataFrame, html_of)
        formatters["text/plain"].for_type(pd.DataFrame, lambda frame, printer, cycle: printer.text(text_of(frame)))
