"""Figure functions shared by the notebooks. Each draws on axes it is given and returns nothing."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Ellipse

from quadlearn.reporting.curves import on_common_trials
from quadlearn.reporting.decisions import mean_interval
from quadlearn.simulation import gait
from quadlearn.simulation.gait import GaitParams
from quadlearn.simulation.kinematics import HIP_POSITIONS, LEGS, TOE_RADIUS

_CYCLE = np.arange(gait.CYCLE_SAMPLES) / gait.CYCLE_SAMPLES
_COLOURS = {"front_left": "tab:blue", "front_right": "tab:orange", "back_right": "tab:green",
            "back_left": "tab:red"}


def step_order(ax, design: gait.GaitDesign, policy, cycles: float = 2.0) -> None:
    """Draw when each leg of `policy` swings (bars: its `swing_share` of the cycle, the rest of its step standing)
    over `cycles` gait cycles, numbered in swing order (our Fig. 4-2, left)."""
    c = np.arange(0, cycles, 1 / gait.CYCLE_SAMPLES)
    params = gait.as_array(policy)
    swinging = gait.in_swing(c[None], design, params)[0]
    share = float(design.swing_share(params)[0])
    legs = sorted(LEGS, key=design.step_of)
    for row, leg in enumerate(legs):
        j = LEGS.index(leg)
        starts = c[np.flatnonzero(np.diff(swinging[:, j].astype(int), prepend=0) == 1)]
        ax.broken_barh([(s, share) for s in starts], (row - 0.4, 0.8), color=_COLOURS[leg])
        for s in starts:
            ax.text(s + share / 2, row, str(design.step_of(leg) + 1), ha="center", va="center", color="white")
    ax.set_yticks(range(4), [leg.replace("_", " ") for leg in legs])
    ax.invert_yaxis()
    ax.set_xlabel("gait cycles")
    ax.set_title("swing phases (numbers: step order)")


def foot_paths(ax_top, ax_side, params: GaitParams, achieved: np.ndarray | None = None,
               design: gait.GaitDesign = gait.DESIGN) -> None:
    """Draw the four toe paths over one cycle in the torso frame that `design` plans, top view and side view (our
    Fig. 4-2, right), and dashed beside them where the toes went (`achieved`, (phases, 4, 3), from
    `Simulator.achieved_toe_paths`) if given."""
    targets = gait.foot_targets(params.to_array()[None], _CYCLE, design)[0]
    ax_top.add_patch(Ellipse((0, 0), 0.6, 0.54, color="0.85"))
    for j, leg in enumerate(LEGS):
        colour = _COLOURS[leg]
        ax_top.plot(targets[:, j, 0], targets[:, j, 1], color=colour, label=leg.replace("_", " "))
        ax_top.plot(*HIP_POSITIONS[j, :2], "o", color=colour)
        order = gait.DESIGN.step_of(leg) + 1
        ax_top.annotate(str(order), targets[:, j, :2].mean(axis=0), ha="center", va="center", fontsize=12)
        ax_side.plot(targets[:, j, 0], targets[:, j, 2] + params.shoulder_height - TOE_RADIUS, color=colour)
        if achieved is not None:
            went = np.vstack([achieved[:, j], achieved[:1, j]])  # the cycle closed
            ax_top.plot(went[:, 0], went[:, 1], "--", color=colour, linewidth=1)
            ax_side.plot(went[:, 0], went[:, 2] + params.shoulder_height - TOE_RADIUS, "--", color=colour, linewidth=1)
    ax_top.set_aspect("equal")
    ax_top.set(xlabel="x forward [m]", ylabel="y left [m]", title="toe paths, top view (torso frame)")
    ax_top.legend(fontsize=7, loc="center")
    ax_side.set(xlabel="x forward [m]", ylabel="toe height above ground [m]",
                title="toe paths, side view" + (" (dashed: where they went)" if achieved is not None else ""))


def leg_parameters(ax_side, ax_front, params: GaitParams) -> None:
    """Draw the six parameters on the front-left leg: A-D in a side view, E in a front view (our Fig. 4-3)."""
    j = LEGS.index("front_left")
    targets = gait.foot_targets(params.to_array()[None], _CYCLE)[0, :, j]
    hip = HIP_POSITIONS[j]
    neutral_x = hip[0] + gait.DESIGN.neutral_at(params.to_array()[None])[0]
    ground = 0.0
    height = params.shoulder_height
    ax_side.plot(targets[:, 0], targets[:, 2] + height - TOE_RADIUS, color="tab:blue")
    ax_side.plot([hip[0]], [height], "ko")
    ax_side.axhline(ground, color="0.5")
    ax_side.annotate("", (hip[0], ground), (hip[0], height), arrowprops={"arrowstyle": "<->"})
    ax_side.text(hip[0] + 0.01, height / 2, "A shoulder height")
    ax_side.annotate("", (neutral_x, ground), (neutral_x, params.lift_height), arrowprops={"arrowstyle": "<->"})
    ax_side.text(neutral_x + 0.01, params.lift_height / 2, "B lift")
    ax_side.annotate("", (neutral_x, -0.03), (neutral_x + params.fore_step, -0.03), arrowprops={"arrowstyle": "<->"})
    ax_side.text(neutral_x + params.fore_step / 2, -0.06, "C fore", ha="center")
    ax_side.annotate("", (neutral_x - params.aft_step, -0.03), (neutral_x, -0.03), arrowprops={"arrowstyle": "<->"})
    ax_side.text(neutral_x - params.aft_step / 2, -0.06, "D aft", ha="center")
    ax_side.set(xlabel="x forward [m]", ylabel="height [m]", ylim=(-0.1, height + 0.05),
                title=f"side view (speed {params.speed:g} Hz)")
    ax_front.plot(targets[:, 1], targets[:, 2] + height - TOE_RADIUS, color="tab:blue")
    ax_front.plot([hip[1]], [height], "ko")
    ax_front.axhline(ground, color="0.5")
    ax_front.annotate("", (hip[1], -0.03), (hip[1] + params.leg_width, -0.03), arrowprops={"arrowstyle": "<->"})
    ax_front.text(hip[1] + params.leg_width / 2, -0.07, "E leg width", ha="center")
    ax_front.set(xlabel="y left [m]", ylim=(-0.1, height + 0.05), title="front view (sway included)")


def learning_curves(ax, curves, algorithm: str, model: str, colour: str, label: str) -> None:
    """Draw one learner's re-scored current policy against its own trials simulated (quadlearn.reporting.curves):
    every seed thin, their mean bold with its 95% bootstrap band over seeds."""
    runs = curves[(curves.algorithm == algorithm) & (curves.model == model)]
    for _, run in runs.groupby("seed"):
        ax.step(run["trials simulated"], run["re-scored [mm/s]"], where="post", color=colour, lw=0.6, alpha=0.35)
    axis, held = on_common_trials(runs)
    bands = np.array([mean_interval(column, seed=k) for k, column in enumerate(held.T)])
    ax.fill_between(axis, bands[:, 0], bands[:, 1], color=colour, alpha=0.2, step="post")
    ax.step(axis, held.mean(axis=0), where="post", color=colour, lw=2.2,
            label=f"{label} (mean of {len(held)}, 95% band)")
    ax.set(xlabel="trials simulated by the search", ylabel="current policy, re-scored [mm/s]")


def held_scores(ax, grid, algorithm: str, model: str, colour: str, label: str) -> None:
    """Draw one learner's held score against iterations, as the thesis draws Figs. 5-1 to 5-4 (the score the search
    itself holds, on its own model, so hill climbing's noisy maxima show): every seed thin, their mean bold with
    its 95% bootstrap band over seeds."""
    runs = grid[(grid.algorithm == algorithm) & (grid.model == model)]
    held = runs.pivot_table(index="seed", columns="iteration", values="score").to_numpy()
    for row in held:
        ax.plot(row, color=colour, lw=0.6, alpha=0.35)
    bands = np.array([mean_interval(column, seed=k) for k, column in enumerate(held.T)])
    ax.fill_between(np.arange(held.shape[1]), bands[:, 0], bands[:, 1], color=colour, alpha=0.2)
    ax.plot(held.mean(axis=0), color=colour, lw=2.2, label=f"{label} (mean of {len(held)}, 95% band)")
    ax.set(xlabel="iteration", ylabel="held score [mm/s]")


def budget_scores(ax, table, start: str, reference: float, colours: dict[str, str]) -> None:
    """Draw each learner's picks re-scored on the proxy against the trials it was given, from one start
    (quadlearn.analysis.robot_budget.budget_table): the mean over seeds with its 95% interval, and the simulation's
    optimum on the proxy, without learning, as a line."""
    part = table[table.start == start]
    for learner, runs in part.groupby("learner", sort=False):
        runs = runs.sort_values("budget [trials]")
        mean = runs["re-scored on the proxy [mm/s]"].to_numpy()
        error = [mean - runs["95% interval, low"].to_numpy(), runs["95% interval, high"].to_numpy() - mean]
        ax.errorbar(runs["budget [trials]"], mean, yerr=error, color=colours.get(learner), marker="o", capsize=3,
                    label=learner)
    ax.axhline(reference, color="black", ls="--", lw=1, label="simulation's optimum, no learning")
    ax.set(xlabel="trials on the proxy", ylabel="pick re-scored on the proxy [mm/s]", xscale="log")
