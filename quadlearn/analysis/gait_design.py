"""Experiments behind the crawl's fixed choices (issue 10, notebook 04): which swing orders walk at which cycle
rates, what the body's sway amplitude does at the start and at an optimum, how an optimum's speed depends on each
fixed choice changed alone, how far the torso lags its commanded sway (`sway_lag`) and how late the feet lift and
land against their planned swings (`step_lags`). Each study returns its raw
trials; the matching table function turns them into the table a test can recompute."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import permutations

import numpy as np
import pandas as pd

from quadlearn.simulation.gait import FIELDS, LEAN_SHARE, NEUTRAL_REACH, GaitDesign, gait_cycles
from quadlearn.simulation.kinematics import LEGS, TOE_RADIUS
from quadlearn.simulation.trial import AIR_GAP, Simulator, SimulatorConfig, fresh_seeds


def alternating_orders() -> list[tuple[str, ...]]:
    """Return every swing order of the four legs in which front and back steps alternate (8 of the 24)."""
    return [order for order in permutations(LEGS)
            if all(order[i].startswith("front") != order[i + 1].startswith("front") for i in range(3))]


@dataclass(frozen=True)
class DesignTrials:
    """Trials of a gait design, one value per trial."""

    speed_mm_s: list[float]
    fell: list[bool]
    heading_drift: list[float]  # [deg]
    least_foot_rise: list[float]  # the least any foot rose in its own swing [m]
    two_feet_up: list[float]  # share of the trial with two or more feet off the ground


def _trials(config: SimulatorConfig, design: GaitDesign, policies: np.ndarray, seeds: np.ndarray) -> dict:
    """Return a DesignTrials record's fields of `policies` walked on `seeds` under `design`."""
    with Simulator(dataclasses.replace(config, gait=design)) as sim:
        out = sim.run(policies, seeds)
    return {"speed_mm_s": out.speed_mm_s.tolist(), "fell": out.fell.tolist(), "heading_drift": out.heading_drift.tolist(),
            "least_foot_rise": out.least_foot_rise.tolist(),
            "two_feet_up": out.airborne_fraction.tolist()}


@dataclass(frozen=True)
class OrderTrials(DesignTrials):
    """One swing order's trials, at the cycle rates `rates` [Hz] (one per trial)."""

    order: list[str]
    rates: list[float]


@dataclass(frozen=True)
class SwingOrders:
    """Every alternating swing order walked (`order_study`), and the design's own."""

    rows: list[OrderTrials]
    chosen: list[str]


@dataclass(frozen=True)
class SwayTrials(DesignTrials):
    """A named policy's trials at one fixed sway amplitude."""

    policy: str
    sway: float  # [m]
    speed_hz: float  # its cycle rate


@dataclass(frozen=True)
class Sway:
    """Named policies at fixed sway amplitudes (`sway_study`), and the amplitude the design gives each."""

    rows: list[SwayTrials]
    ours: dict[str, float]  # [m], by policy
    cap: float | None  # the design's cap on the sway's acceleration [m/s^2]


@dataclass(frozen=True)
class ChoiceTrials:
    """An optimum's trials under one variant of the fixed choices, on the shared trial seeds."""

    variant: str
    reachable: bool
    sway_m: float
    speed_mm_s: list[float]
    two_feet_up: list[float]
    fell: list[bool]
    saturated: list[float]  # share of control samples clipped
    tracking_rms_mm: list[float]
    least_foot_rise: list[float]  # [m]


@dataclass(frozen=True)
class FixedChoices:
    """A policy under each fixed choice of the design changed alone (`fixed_choices_study`)."""

    policy: list[float]
    rows: list[ChoiceTrials]  # "ours" first
    walked: str  # which policy: chapter 5's optimum or the start


SETTLED = 2.0  # [s] into a trial before `sway_lag` fits the torso's sway


def sway_lag(config: SimulatorConfig, policies: np.ndarray, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Return per policy (P, 6) how far the torso lags the sway its gait aims for (`GaitDesign.lead`) [cycles], and
    its sway's amplitude as a share of the commanded one: a sinusoid at the cycle rate fitted to the torso's
    sideways position after SETTLED seconds of one recorded trial each."""
    with Simulator(config) as sim:
        recording = sim.run(policies, np.arange(len(policies)) + seed, record=True).recording
    keep = recording.time > SETTLED
    lag, gain = np.empty(len(policies)), np.empty(len(policies))
    for k, cycles in enumerate(gait_cycles(policies, recording.time[keep])):
        fit = np.stack([np.sin(2 * np.pi * cycles), np.cos(2 * np.pi * cycles), np.ones_like(cycles),
                        recording.time[keep]], axis=1)  # a sinusoid over a drift
        a, b = np.linalg.lstsq(fit, recording.torso_position[k, keep, 1], rcond=None)[0][:2]
        aimed = 2 * np.pi * config.gait.lead + np.pi  # the torso moves against the feet's sway
        lag[k] = ((aimed - np.arctan2(b, a)) / (2 * np.pi) + 0.5) % 1.0 - 0.5
        gain[k] = np.hypot(a, b) / config.gait.sway_at(policies[k : k + 1])[0]
    return lag, gain


def step_lags(config: SimulatorConfig, policies: np.ndarray, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return how late each foot lifts off and lands against its planned swing [s], over every whole swing of one
    recorded trial per policy (P, 6) and seed: lift-off where its toe first rises AIR_GAP above the flat ground
    after the planned lift-off, touch-down where it first comes back under that after rising; NaN where the foot
    did not rise in the swing's step (or did not land before the trial's end)."""
    with Simulator(config) as sim:
        recording = sim.run(policies, seeds, record=True).recording
    design, time = config.gait, recording.time
    up = recording.toe_position[..., 2] - TOE_RADIUS > AIR_GAP  # (P, T, 4)
    lift_offs, touch_downs = [], []
    for k, params in enumerate(policies):
        speed, share = params[FIELDS.index("speed")], design.swing_share(params)[0]
        for j in range(len(LEGS)):
            first = int(np.ceil(time[0] * speed - design.lift_off()[j]))
            for swing in range(first, int(np.floor(time[-1] * speed - design.lift_off()[j] - 1))):
                planned = (swing + design.lift_off()[j]) / speed  # [s]
                rising = up[k, :, j] & (time >= planned) & (time < planned + design.swing_fraction / speed)
                if not rising.any():
                    lift_offs.append(np.nan), touch_downs.append(np.nan)
                    continue
                lifted = int(rising.argmax())
                down = np.flatnonzero(~up[k, lifted:, j])
                lift_offs.append(time[lifted] - planned)
                touch_downs.append(time[lifted + down[0]] - planned - share / speed if len(down) else np.nan)
    return np.array(lift_offs), np.array(touch_downs)


def order_study(config: SimulatorConfig, start: np.ndarray, rates: list[float], seeds: int,
                seed: int = 0) -> SwingOrders:
    """Return raw trials of `start` walked in every alternating swing order at each cycle rate [Hz]."""
    rng = np.random.default_rng(seed)
    rows = []
    for order in alternating_orders():
        policies = np.repeat(start[None], len(rates) * seeds, axis=0)
        policies[:, FIELDS.index("speed")] = np.repeat(rates, seeds)
        trials = _trials(config, dataclasses.replace(config.gait, swing_order=order), policies,
                         fresh_seeds(rng, len(policies)))
        rows.append(OrderTrials(**trials, order=list(order), rates=np.repeat(rates, seeds).tolist()))
    return SwingOrders(rows, list(config.gait.swing_order))


def order_table(data: SwingOrders) -> pd.DataFrame:
    """Return, per swing order and cycle rate, the mean speed, the falls and whether every foot left the ground."""
    rows = []
    for row in data.rows:
        frame = pd.DataFrame({k: getattr(row, k) for k in ("rates", "speed_mm_s", "fell", "least_foot_rise")})
        for rate, group in frame.groupby("rates"):
            rows.append({"swing order": " > ".join(leg.replace("_", " ") for leg in row.order),
                         "ours": row.order == data.chosen, "cycle rate [Hz]": rate, "trials": len(group),
                         "speed [mm/s]": group.speed_mm_s.mean(), "falls": int(group.fell.sum()),
                         "least foot rise [m]": group.least_foot_rise.min(),
                         "every foot steps": bool((group.least_foot_rise > AIR_GAP).all())})
    return pd.DataFrame(rows)


def sway_study(config: SimulatorConfig, policies: dict[str, np.ndarray], sways: list[float], seeds: int,
               seed: int = 0) -> Sway:
    """Return raw trials of each named policy at each fixed sway amplitude [m] (no acceleration cap), and the
    amplitude our design gives each policy."""
    rng = np.random.default_rng(seed)
    rows = []
    for name, policy in policies.items():
        for sway in sways:
            fixed = dataclasses.replace(config.gait, sway=sway, sway_acceleration=None)
            trials = _trials(config, fixed, np.repeat(policy[None], seeds, axis=0),
                             fresh_seeds(rng, seeds))
            rows.append(SwayTrials(**trials, policy=name, sway=sway, speed_hz=float(policy[FIELDS.index("speed")])))
    ours = {name: float(config.gait.sway_at(policy[None])[0]) for name, policy in policies.items()}
    return Sway(rows, ours, config.gait.sway_acceleration)


def sway_table(data: Sway) -> pd.DataFrame:
    """Return, per policy and sway amplitude, speed, falls, the time with two or more feet up, heading drift, foot
    rise, the commanded sideways acceleration of the sway (amplitude x (2 pi f)^2) and our design's amplitude."""
    return pd.DataFrame([{
        "policy": row.policy, "cycle rate [Hz]": row.speed_hz, "sway [m]": row.sway,
        "our sway here [m]": data.ours[row.policy],
        "sway acceleration [m/s^2]": row.sway * (2 * np.pi * row.speed_hz) ** 2, "trials": len(row.fell),
        "speed [mm/s]": np.mean(row.speed_mm_s), "sd [mm/s]": np.std(row.speed_mm_s, ddof=1),
        "two or more feet up": np.mean(row.two_feet_up), "falls": int(np.sum(row.fell)),
        "|heading drift| [deg]": np.mean(np.abs(row.heading_drift)),
        "least foot rise [m]": min(row.least_foot_rise)} for row in data.rows])


def design_variants(design: GaitDesign, policy: np.ndarray) -> dict[str, GaitDesign]:
    """Return the design and, by name, each fixed choice changed alone at `policy`: the lean (a quarter and three
    quarters of the way to the feet, of what the design leans: the body, or with `pressure_lean` the centre of
    pressure; and no sway), the sway's lead (each foot lifting at the same lean, or the lean centred on each side's
    swings), the neutral point (hand-set or the middle of the reach) and the cap on the sway's acceleration (3 and
    8 m/s^2)."""
    half_way = float(dataclasses.replace(design, sway=None, sway_acceleration=None).sway_at(policy)[0])
    other_lead = 0.125 if design.sway_lead is None else None
    other_neutral = NEUTRAL_REACH if design.neutral_reach is None else None
    return {"ours": design,
            **{f"lean {share:g} of the way": dataclasses.replace(design, sway=share / LEAN_SHARE * half_way)
               for share in (0.25, 0.75)},
            "no sway": dataclasses.replace(design, sway=0.0),
            f"sway lead {'0.125' if other_lead else 'derived'}": dataclasses.replace(design, sway_lead=other_lead),
            f"neutral point {'0.3 m' if other_neutral else 'derived'}":
                dataclasses.replace(design, neutral_reach=other_neutral),
            **{f"acceleration cap {cap:g} m/s^2": dataclasses.replace(design, sway_acceleration=cap) for cap in (3.0, 8.0)}}


def fixed_choices_study(config: SimulatorConfig, policy: np.ndarray, trials: int, seed: int = 0,
                        walked: str = "") -> FixedChoices:
    """Return `trials` trials of `policy` (named `walked`) under each of `design_variants`, all on the same trial
    seeds (paired)."""
    seeds = fresh_seeds(np.random.default_rng(seed), trials)
    rows = []
    for name, design in design_variants(config.gait, policy).items():
        with Simulator(dataclasses.replace(config, gait=design)) as sim:
            reachable = bool(sim.demands(policy[None]).reachable[0])
            out = sim.run(np.repeat(policy[None], trials, axis=0), seeds)
        rows.append(ChoiceTrials(name, reachable, float(design.sway_at(policy[None])[0]), out.speed_mm_s.tolist(),
                                 out.airborne_fraction.tolist(), out.fell.tolist(), out.saturated.tolist(),
                                 out.tracking_rms_mm.tolist(), out.least_foot_rise.tolist()))
    return FixedChoices(policy.tolist(), rows, walked)


def fixed_choices_table(data: FixedChoices) -> pd.DataFrame:
    """Return, per variant of the fixed choices, the optimum's speed, the paired change from ours (mean and 95%
    normal interval over the shared trial seeds), the time with two feet up, falls, saturation and tracking."""
    ours = np.array(data.rows[0].speed_mm_s)
    rows = []
    for row in data.rows:
        change = np.array(row.speed_mm_s) - ours
        half = 1.96 * change.std(ddof=1) / np.sqrt(len(change)) if len(change) > 1 else np.nan
        rows.append({"variant": row.variant, "reachable": row.reachable, "sway [m]": row.sway_m,
                     "speed [mm/s]": np.mean(row.speed_mm_s), "change from ours [mm/s]": change.mean(),
                     "95% low": change.mean() - half, "95% high": change.mean() + half,
                     "two or more feet up": np.mean(row.two_feet_up), "falls": int(np.sum(row.fell)),
                     "saturated controls": np.mean(row.saturated),
                     "tracking error RMS [mm]": np.mean(row.tracking_rms_mm)})
    return pd.DataFrame(rows)
