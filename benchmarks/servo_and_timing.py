"""The servo model and the controller's timing of the crawl with margin (issue 44, `config.MARGIN`), each derived
by a physical rule that never looks at the score, in order, every step on the choices of the steps before it. The
start, chapter 5's optimum and a policy between them, blind on flat ground, trials run whole:

1. the servos' kp: for each kp factor of the model's 1000, the servo's time constant (the joints' damping over kp)
   and how high the feet rise in their swings against the plan's lift (median and 10th percentile over the whole
   swings), with no lead, pause or lag made up; the rule: the smallest factor at which the 10th percentile swing of
   the start and of the optimum rises its whole lift (the policy between them asks for more than any of these
   servos lifts, 0.25 m at 1.4 Hz: it is shown, not judged);
2. the sway: the derived sway leans the body LEAN_SHARE of the way to the feet's line, which in the cart-table
   model (the centre of pressure is the body's sideways position less h / g times its acceleration) leans the centre
   of pressure 1 + h w^2 / g times as far, past the feet at the start's 1 Hz; the rule (`pressure_lean`): lean the
   centre of pressure that far instead. Shown for each, per policy: the sway, and how far the torso's roll (its 95th
   percentile) lifts a foot at the hip's side distance plus the leg width, against AIR_GAP;
3. the torso's lag behind its commanded sway (no lead, no lag made up; `gait_design.sway_lag`), the median;
4. the legs' command lead: the feet's median lift-off lag with no lead (`gait_design.step_lags`);
5. the pause between swings: the shortest (5 ms steps) at which 99 in 100 feet land before the next lifts, with
   that lead;
6. the cycle rate's upper bound: the highest (0.1 Hz steps) at which 99 in 100 of the start's swings rise at least
   LIFT_KEPT of their planned lift (past it lift_height loses its meaning);
7. the start: its shoulder moved until its targets are reachable (`space.reachable_start`);
8. the searches' epsilons at that start (`epsilon_probes.table_4_1`, the thesis's rule; a parameter no step of
   whose ladder moves the score measurably takes the fore step's).

Each measured time is rounded to 5 ms. Prints each step's table and the choices.

    python benchmarks/servo_and_timing.py [--trials 4]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from quadlearn.analysis import epsilon_probes
from quadlearn.analysis.gait_design import step_lags, sway_lag
from quadlearn.analysis.space import reachable_start
from quadlearn.experiments.config import default_config, override
from quadlearn.simulation.gait import FIELDS, GaitParams, gait_cycles, in_swing
from quadlearn.simulation.kinematics import HIP_POSITIONS, TOE_RADIUS
from quadlearn.simulation.robot import make_model, torso_roll
from quadlearn.simulation.trial import AIR_GAP, Simulator
from quadlearn.studies import STUDIES

KP_FACTORS = (1.0, 1.5, 2.0, 3.0)
STEP_RATES = (0.6, 1.0, 1.4)  # [Hz] the lags' cycle rates
SWAY_RATES = (0.6, 0.8, 1.0, 1.2, 1.4, 1.8)  # [Hz]
PAUSES = np.round(np.arange(0.02, 0.1001, 0.005), 3)  # [s]
LAND_SHARE = 99  # percent of the feet that land before the next lifts, and of the swings that rise LIFT_KEPT
LIFT_KEPT = 0.7  # of the planned lift (issue 44's target for a foot's lowest swing)
BOUND_RATES = np.round(np.arange(1.0, 2.01, 0.1), 2)  # [Hz]
SETTLED = 1.0  # [s] into a trial before the roll counts
ROUNDING = 0.005  # [s]


def policies() -> dict[str, np.ndarray]:
    """Return the start, chapter 5's optimum (from the committed trials measurement) and a policy between them."""
    trials = STUDIES["chapter5"].bind().load("trials")
    return {"start": np.array(default_config().search.start, dtype=float),
            f"optimum ({trials.optimum_run})": np.array(trials.optimum),
            "between": np.array((0.70, 1.4, 0.25, 0.18, 0.16, 0.36))}


def simulator(changes: dict):
    """Return the simulator config of the defaults with `changes` (dotted) and trials run whole."""
    return override(default_config(), changes | {"simulator.crawl_limit": None}).simulator


def swing_rises(config, params: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Return the highest rise of every whole swing after the first cycle as a share of the plan's lift, per policy
    (P, swings), from one recorded trial per policy and seed."""
    with Simulator(config) as sim:
        recording = sim.run(params, seeds, record=True).recording
    rise = recording.toe_position[..., 2] - TOE_RADIUS
    cycles = gait_cycles(params, recording.time)
    swing = np.floor(cycles[..., None] - config.gait.lift_off())
    inside = in_swing(cycles, config.gait, params) & (swing >= 1)
    rows = []
    for p in range(len(params)):
        highs = []
        for leg in range(4):
            index = swing[p, :, leg][inside[p, :, leg]].astype(int)
            highest = np.full(index.max() + 1, -np.inf)
            np.maximum.at(highest, index, rise[p, :, leg][inside[p, :, leg]])
            highs.append(highest[1:-1])  # whole swings: the last may be cut by the trial's end
        rows.append(np.concatenate(highs) / params[p, FIELDS.index("lift_height")])
    return rows


def roll_lift(config, params: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Return per policy how far the torso's roll (95th percentile of its size after SETTLED) lifts a foot at the
    hip's side distance plus the leg width [m]."""
    with Simulator(config) as sim:
        recording = sim.run(np.repeat(params, len(seeds), axis=0), np.tile(seeds, len(params)), record=True).recording
    roll = np.abs(torso_roll(recording.torso_quaternion[:, recording.time > SETTLED]))
    size = np.percentile(roll, 95, axis=1).reshape(len(params), len(seeds)).mean(axis=1)
    return (abs(HIP_POSITIONS[0, 1]) + params[:, FIELDS.index("leg_width")]) * np.sin(size)


def lags(config, named: dict[str, np.ndarray], seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the pooled lift-off and touch-down lags [s] of the start and the optimum at STEP_RATES."""
    lift_offs, touch_downs = [], []
    for policy in list(named.values())[:2]:
        for rate in STEP_RATES:
            batch = np.repeat(policy[None], len(seeds), axis=0)
            batch[:, FIELDS.index("speed")] = rate
            lift, land = step_lags(config, batch, seeds)
            lift_offs.append(lift[np.isfinite(lift)])
            touch_downs.append(land[np.isfinite(land)])
    return np.concatenate(lift_offs), np.concatenate(touch_downs)


def rounded(seconds: float) -> float:
    return round(round(seconds / ROUNDING) * ROUNDING, 3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=4)
    seeds = np.arange(parser.parse_args().trials) + 100
    named = policies()
    params = np.array(list(named.values()))
    began = time.perf_counter()
    damping = float(make_model().dof_damping[6])
    bare = {"simulator.gait.command_lead": 0.0, "simulator.gait.swing_pause": 0.0, "simulator.gait.sway_lag": 0.0}

    print("1. kp factor | servo time constant [ms] | " + " | ".join(f"{name}: swing rise / lift, median, 10th pct"
                                                           for name in named))
    chosen_kp = None
    for factor in KP_FACTORS:
        config = simulator(bare | {"simulator.robot.servo_kp": 1000.0 * factor})
        rises = swing_rises(config, np.repeat(params, len(seeds), axis=0), np.tile(seeds, len(params)))
        per_policy = [np.concatenate(rises[k * len(seeds):(k + 1) * len(seeds)]) for k in range(len(params))]
        low = [np.percentile(r, 10) for r in per_policy]
        print(f"{factor:g} | {1000 * damping / (1000 * factor):.0f} | " + " | ".join(
            f"{np.median(r):.2f}, {q:.2f}" for r, q in zip(per_policy, low)))
        if chosen_kp is None and min(low[:2]) >= 1.0:
            chosen_kp = 1000.0 * factor
    chosen_kp = chosen_kp or 1000.0 * KP_FACTORS[-1]
    servo = {"simulator.robot.servo_kp": chosen_kp}
    print(f"   kp: {chosen_kp:g}\n")

    print("2. the derived sway | " + " | ".join(f"{name}: sway [mm], roll's lift of a foot [mm]" for name in named))
    for lean in (False, True):
        config = simulator(bare | servo | {"simulator.gait.pressure_lean": lean})
        lifted = roll_lift(config, params, seeds)
        print(("centre of pressure" if lean else "body") + " | " + " | ".join(
            f"{1000 * sway:.0f}, {1000 * lift:.1f}" for sway, lift in zip(config.gait.sway_at(params), lifted)))
    servo |= {"simulator.gait.pressure_lean": True}
    print(f"   against AIR_GAP {1000 * AIR_GAP:.0f} mm\n")

    torso = []
    for policy in params:
        batch = np.repeat(policy[None], len(SWAY_RATES), axis=0)
        batch[:, FIELDS.index("speed")] = SWAY_RATES
        torso.append(sway_lag(simulator(bare | servo), batch)[0] / np.array(SWAY_RATES))
    torso_lag = rounded(float(np.median(torso)))
    print(f"3. the torso's sway lag: median {1000 * np.median(torso):.0f} ms (from {1000 * np.min(torso):.0f} to "
          f"{1000 * np.max(torso):.0f}): {torso_lag:g} s\n")

    made_up = {"simulator.gait.torso_lag": torso_lag, "simulator.gait.sway_lag": torso_lag}
    lift, _ = lags(simulator(bare | servo | made_up), named, seeds)
    lead = rounded(float(np.median(lift)))
    print(f"4. lift-off lag with no lead: median {1000 * np.median(lift):.0f} ms: command lead {lead:g} s\n")

    timed = servo | {"simulator.gait.torso_lag": torso_lag, "simulator.gait.command_lead": lead,
                     "simulator.gait.sway_lag": round(torso_lag - lead, 3)}
    print(f"5. swing pause [s] | lift-off lag median [ms] | touch-down lag, {LAND_SHARE}th percentile [ms]")
    chosen_pause = None
    for pause in PAUSES:
        lift, land = lags(simulator(timed | {"simulator.gait.swing_pause": float(pause)}), named, seeds)
        late = np.percentile(land, LAND_SHARE)
        print(f"{pause:g} | {1000 * np.median(lift):.1f} | {1000 * late:.1f}")
        if late <= pause + 1e-9:
            chosen_pause = float(pause)
            break
    print(f"   pause: {chosen_pause} s\n")

    paused = simulator(timed | {"simulator.gait.swing_pause": chosen_pause})
    start = named["start"]
    batch = np.repeat(start[None], len(BOUND_RATES), axis=0)
    batch[:, FIELDS.index("speed")] = BOUND_RATES
    rises = swing_rises(paused, np.repeat(batch, 2 * len(seeds), axis=0),
                        np.tile(np.arange(2 * len(seeds)) + 100, len(BOUND_RATES)))
    print(f"6. the start's cycle rate [Hz] | its swings' rise / lift, {100 - LAND_SHARE}th percentile, 10th, median")
    kept = []
    for k, rate in enumerate(BOUND_RATES):
        rise = np.concatenate(rises[2 * len(seeds) * k:2 * len(seeds) * (k + 1)])
        low = np.percentile(rise, 100 - LAND_SHARE)
        print(f"{rate:g} | {low:.2f}, {np.percentile(rise, 10):.2f}, {np.median(rise):.2f}")
        kept.append(low >= LIFT_KEPT)
    passing = np.cumprod(kept).astype(bool)  # every rate up to it keeps the lift
    bound = BOUND_RATES[passing][-1] if passing.any() else np.nan
    print(f"   the cycle rate's upper bound: {bound:g} Hz (the highest up to which every rate keeps it)\n")

    chosen = timed | {"simulator.gait.swing_pause": chosen_pause}
    reachable = reachable_start(simulator(chosen), tuple(start))
    print(f"7. the start {start.tolist()} reachable as {[float(x) for x in reachable]}\n")
    config = override(default_config(), chosen | {"search.start": list(reachable)})
    with Simulator(config.simulator) as sim:
        probes = epsilon_probes.measure_epsilons(sim, GaitParams(*reachable), config.search.epsilon, seed=0)
    table = epsilon_probes.table_4_1(probes)
    print("8. Table 4.1 at that start, its trials kept to the crawl\n" + table.to_string(index=False))
    measured = table.set_index("parameter")["smallest measurable step"]
    fallback = measured["fore_step"]
    epsilons = [float(measured[name]) if np.isfinite(measured[name]) else float(fallback) for name in FIELDS]

    print(f"\nchosen: servo_kp {chosen_kp:g}, pressure_lean True, torso_lag {torso_lag:g}, command_lead {lead:g}, "
          f"sway_lag {round(torso_lag - lead, 3):g}, swing_pause {chosen_pause}, speed bound {bound:g} Hz, start "
          f"{[float(x) for x in reachable]}, epsilon {epsilons} ({time.perf_counter() - began:.0f} s)")


if __name__ == "__main__":
    main()
