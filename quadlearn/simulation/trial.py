"""Batched ten-second trials (thesis section 4.3): gait -> joint targets -> controls + noise -> mujoco.rollout.

All policies of a call are simulated by `mujoco.rollout` on a persistent thread pool with one MjData per core;
no Python runs inside the physics loop. Each trial first holds the gait's first pose for `settle` seconds so the
robot comes to rest on its feet, then walks for `duration` seconds, and is scored on that part alone.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from dataclasses import dataclass, field
from itertools import pairwise
from typing import NamedTuple, Self

import mujoco
import numpy as np
from mujoco import rollout

from quadlearn.simulation import robot
from quadlearn.simulation.footholds import (
    Corrections,
    planned_speed,
    terrain_foot_targets,
    torso_frame_targets,
    world_plan,
)
from quadlearn.simulation.gait import (
    CYCLE_SAMPLES,
    FIELDS,
    GaitDesign,
    as_array,
    foot_targets,
    gait_cycles,
    in_swing,
    leg_phase,
)
from quadlearn.simulation.kinematics import (
    IK_TOLERANCE,
    TOE_RADIUS,
    actuator_lengths,
    feedforward_controls,
    inverse_kinematics,
    joints_of_lengths,
)
from quadlearn.simulation.load import GRAVITY, foot_loading, load_offsets
from quadlearn.simulation.reach import REACH_TOLERANCE, Demands
from quadlearn.simulation.remembered import remembered
from quadlearn.simulation.robot import RobotConfig
from quadlearn.simulation.terrain import Terrain
from quadlearn.validation import number, setting

NOISE_PERIOD_STEPS = 4  # joint noise is redrawn every 4 physics steps (20 ms) and held in between
AIR_GAP = 0.02  # a toe centre this much higher than resting on the ground [m] counts as off the ground
STEP_SHARE = 0.5  # a foot steps in a swing when it rises at least this share of the planned lift_height in it
CRAWL_SHARE = 0.05  # a crawl has two or more feet up at most this share of the time (and every foot steps)
# ... or, judged over a window of cycles (`crawl_window`), of any window: within two cycles (eight steps) the feet
# overlap for at most 1.2 steps; a trot has two up half the time (benchmarks/crawl_margin.py measures the margin)
WINDOW_SHARE = 0.15
TRACKING_EVERY = 4  # the toes' tracking error is measured every 4 physics steps (20 ms)
# A terrain-aware plan runs its IK on this many phases of each cycle of the trial (a quarter of CYCLE_SAMPLES, so
# lift-off and touch-down still fall on samples; the blind gait's one cycle takes CYCLE_SAMPLES).
AWARE_SAMPLES = CYCLE_SAMPLES // 4
DEMANDS_CACHE = 200_000  # policies whose demands a Simulator remembers (then it starts afresh)
# policies whose whole blind path a Simulator remembers: a search's demand checks, then the plan of its next batch
# (the grid's batch holds 8 cells' candidates), reuse one IK solve (then it starts afresh)
RECENT_PATHS = 1024
# A blind gait's reach is first checked on every COARSE_STRIDE-th sample of its cycle (16 phases, the cycle's eighths
# among them, where the stance's extremes lie): a target out of reach there rules a policy out without solving its
# whole cycle, as most of a search's redrawn moves near the space's edge need (benchmarks/grid_profile.py times the
# checks). A coarse error must pass the tolerance by ROUNDING, far above any rounding between two solves of one
# target, to rule a policy out, so the check decides as `demands` does.
COARSE_STRIDE = 15
ROUNDING = 1e-9  # [m]
MAX_BATCH = 64  # trials per rollout call: bounds the memory of the trajectories (~100 MB, kept and reused)
_JUMP = 0.5  # [m] a torso moving this far in one 5 ms step means the integrator diverged
SEED_BOUND = 2**63  # trial seeds are drawn from [0, 2**63)
# Set (to anything) to make every `Simulator.run` raise: how a test shows that a report reads and never simulates.
NO_SIMULATION = "QUADLEARN_NO_SIMULATION"


def fresh_seeds(rng: np.random.Generator, n: int) -> np.ndarray:
    """Return `n` trial seeds drawn from `rng`: fresh noise for each trial."""
    return rng.integers(0, SEED_BOUND, size=n)


@dataclass(frozen=True)
class SimulatorConfig:
    """What a trial is: its scored length, the joint noise, the settling before it, and the robot's physics."""

    duration: float = setting(10.0, "scored part of a trial [s] (thesis section 4.3)")
    noise: float = setting(0.03, "joint noise: Gaussian sigma as a fraction of each actuator's control range")
    settle: float = setting(0.5, "time the robot stands in the gait's first pose before the scored part starts [s]")
    control_limit: float | None = setting(
        None, "how far the noise-free feed-forward may leave the actuators' control range (share of the range) for a "
             "policy to count as reachable (None: no limit; the controls are clipped in simulation and scored)",
        before=0.0)
    crawl_limit: float | None = setting(
        CRAWL_SHARE,
        "a trial ends, keeping the distance it made, where it leaves the crawl: at the end of a swing in which "
        "a foot rose less than STEP_SHARE of its lift (a dragged foot is not a step), or once two or more feet "
        "have been up for this share of its scored duration (or of `crawl_window`); a gait is scored as far as it "
        "stayed a crawl (None: every trial runs its full duration)", before=None)
    crawl_window: float | None = setting(
        None, "the span [gait cycles] over which the crawl rule judges two or more feet up: the crawl ends once they "
              "have been up for `crawl_limit` of the last `crawl_window` cycles, after the walk's first cycle (None: of "
              "the whole scored duration, counted from the trial's start)", before=None)
    drag_limit: int = setting(
        1, "the crawl ends at the end of this many successive swings of one foot that each rose less than "
           "STEP_SHARE of its lift (1: a single dragged swing ends it)", before=1)
    robot: RobotConfig = field(default_factory=RobotConfig, metadata={"help": "changes to the robot's physics"})
    gait: GaitDesign = field(default_factory=GaitDesign, metadata={"help": "the crawl's fixed swing order and sway"})
    terrain: Terrain = field(default_factory=Terrain, metadata={"help": "the ground: flat, or bumps (a height field)"})

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", number("duration", self.duration, 0.0, above=True,
                                                    meaning="a positive number of seconds"))
        object.__setattr__(self, "noise", number("noise", self.noise, 0.0,
                                                 meaning="a non-negative fraction of the control range"))
        object.__setattr__(self, "settle", number("settle", self.settle, 0.0,
                                                  meaning="a non-negative number of seconds"))
        if self.control_limit is not None:
            object.__setattr__(self, "control_limit", number(
                "control_limit", self.control_limit, 0.0, meaning="a non-negative share of the range or None"))
        if self.crawl_limit is not None:
            object.__setattr__(self, "crawl_limit", number(
                "crawl_limit", self.crawl_limit, 0.0, 1.0, above=True, meaning="a share of the trial in (0, 1] or None"))
        if self.crawl_window is not None:
            object.__setattr__(self, "crawl_window", number(
                "crawl_window", self.crawl_window, 0.0, above=True, meaning="a positive number of gait cycles or None"))
        if isinstance(self.drag_limit, bool) or not isinstance(self.drag_limit, (int, np.integer)) \
                or self.drag_limit < 1:
            raise ValueError(f"drag_limit {self.drag_limit!r}: expected a whole number of swings, 1 or more")
        if not isinstance(self.robot, RobotConfig) or not isinstance(self.gait, GaitDesign) \
                or not isinstance(self.terrain, Terrain):
            raise TypeError(f"robot, gait and terrain must be a RobotConfig, a GaitDesign and a Terrain, got "
                            f"{self.robot!r}, {self.gait!r}, {self.terrain!r}")
        if self.crawl_limit is not None and not self.gait.single_step:
            raise ValueError(f"crawl_limit {self.crawl_limit} keeps a single-step crawl, but the swing order "
                             f"{list(self.gait.swing_order)} swings legs together: set crawl_limit None for it")

    @property
    def shows_later_falls(self) -> bool:
        """Return whether a trial the crawl rule cut short still shows a fall after it (the rule judged over a window,
        `crawl_window`), so that a count of falls counts falls only (definitions.FALL); under the rule of the whole
        trial its later fall is not the trial's, and a count of falls counts every stop."""
        return self.crawl_window is not None

    def walking(self, gait: GaitDesign) -> SimulatorConfig:
        """Return this config walking `gait`: the crawl limit kept for a single-step crawl, none for a gait that swings
        legs together (a trot is no crawl: its trials run whole, as its grids' do)."""
        return dataclasses.replace(self, gait=gait, crawl_limit=self.crawl_limit if gait.single_step else None)


@dataclass(frozen=True)
class Plan:
    """What a batch of policies asks of the robot before any noise: controls, start states, and what is out of reach."""

    params: np.ndarray  # (P, 6) the policies
    controls: np.ndarray  # (P, nstep, 12) feed-forward actuator controls, not yet clipped to their range
    starts: np.ndarray  # (P, nstate) full-physics start states
    ik_clipped: np.ndarray  # (P,) foot targets over one cycle the legs could not reach exactly
    demands: Demands  # how far each policy asks beyond the legs' reach and the controls' range


class _BlindPath(NamedTuple):
    """One policy's blind path (`Simulator._path`, one row): what its plan and its demands need."""

    first_joints: np.ndarray  # (4, 3) the joints at the cycle's first sample
    lengths: np.ndarray  # (N, 12) the actuator lengths at the cycle's samples
    ik_clipped: int
    reach_excess: float
    control_excess: float


@dataclass(frozen=True)
class Recording:
    """Time series of recorded trials, from the end of settling; every array is (P, T, ...)."""

    time: np.ndarray  # (T,) seconds since the scored trial began
    torso_position: np.ndarray  # (P, T, 3) world frame [m]
    torso_quaternion: np.ndarray  # (P, T, 4) w, x, y, z
    joint_angles: np.ndarray  # (P, T, 4, 4) per leg (kinematics.LEGS) yaw, pitch, knee, ankle [rad]
    actuator_force: np.ndarray  # (P, T, 12) per leg yaw, lift, extend [N m]
    joint_torque: np.ndarray  # (P, T, 4, 4) actuator torque at each joint, as joint_angles [N m]
    toe_position: np.ndarray  # (P, T, 4, 3) toe-centre positions, world frame [m]


@dataclass(frozen=True)
class Outcome:
    """What a batch of trials did; each field is an array with one entry per trial."""

    distance: np.ndarray  # along the torso's initial heading, up to the fall if it fell (or the crawl's end) [m]
    speed_mm_s: np.ndarray  # distance / full duration [mm/s]: the thesis's score; a fall keeps what it made
    leg_lengths_per_s: np.ndarray  # the same speed in leg lengths per second
    fell: np.ndarray  # the fall test (robot.has_fallen) held at some step, or the simulation diverged (under the
    # crawl rule of the whole trial, only before the crawl ended; judged over a window, anywhere: a trial cut short
    # may have fallen after, and one that did not is no fall)
    fall_time: np.ndarray  # seconds into the trial of the first fallen step; NaN if it did not fall
    crawl_end_time: np.ndarray  # seconds into the trial where it stopped counting as a crawl (the simulator's
    # crawl_limit: a dragged foot's swing ended, or two feet had been up too long), so its score ends there; NaN if
    # it kept the crawl, fell first or no limit was set
    airborne_fraction: np.ndarray  # fraction of time with two or more feet off the ground
    heading_drift: np.ndarray  # change of the torso's heading over the trial [deg], left positive
    diverged: np.ndarray  # the integrator blew up (reported as a fall, with a warning)
    ik_clipped: np.ndarray  # foot targets (cycle samples x legs) the legs could not reach exactly
    reach_excess: np.ndarray  # how far the farthest foot target lies beyond the leg's reach [m] (0: all reached)
    control_excess: np.ndarray  # how far the noise-free controls leave their range, as a share of it (0: inside)
    saturated: np.ndarray  # share of the scored part's control samples (noise included) clipped to their range
    tracking_rms_mm: np.ndarray  # RMS distance of the toes from their targets (torso frame) up to a fall [mm]
    tracking_max_mm: np.ndarray  # the largest such distance [mm]
    least_foot_rise: np.ndarray  # the least, over the four toes, of a toe's highest rise above resting on the ground
    # under it, up to a fall [m]: a foot whose swing never lifts it shows here (the gait's lift_height is the plan's)
    missed_steps: np.ndarray  # share of the feet's whole swings after the walk's first cycle, up to the trial's end,
    # in which the foot rose less than STEP_SHARE of the planned lift_height: a dragged foot is not a step (0: every
    # foot stepped)
    crawled: np.ndarray  # the crawl rule (thesis section 4.1.1, counted per foot: `Simulator._crawl_end`) held to
    # the trial's end or its fall, whether or not the simulator's crawl_limit ends trials that break it
    recording: Recording | None = None

    @property
    def cut_short(self) -> np.ndarray:
        """Return per trial whether the crawl limit ended it (it left the crawl before any fall), which scores it as
        a fall is scored: by the distance it made (judged over a window, it may still fall later: `fell`)."""
        return np.isfinite(self.crawl_end_time)

    @classmethod
    def concatenate(cls, parts: list[Outcome]) -> Outcome:
        """Return the Outcome of all trials of `parts`, in order (recordings too, if every part has one)."""
        joined = {name: np.concatenate([getattr(p, name) for p in parts]) for name in _PER_TRIAL}
        recordings = [p.recording for p in parts]
        if any(r is None for r in recordings):
            return cls(**joined)
        series = {name: np.concatenate([getattr(r, name) for r in recordings])
                  for name in Recording.__dataclass_fields__ if name != "time"}
        return cls(**joined, recording=Recording(time=recordings[0].time, **series))

    def split(self, sizes: list[int]) -> list[Outcome]:
        """Return the Outcome cut into consecutive parts of the given sizes (without recordings)."""
        bounds = np.cumsum([0, *sizes])
        return [Outcome(**{name: getattr(self, name)[a:b] for name in _PER_TRIAL}) for a, b in pairwise(bounds)]


_PER_TRIAL = [name for name in Outcome.__dataclass_fields__ if name != "recording"]


class Simulator:
    """Runs batches of trials of the quadruped on every core: `run(policies, seeds)` -> Outcome.

    `Simulator(config)` takes a SimulatorConfig; keyword settings change single fields of it (or of the default),
    e.g. `Simulator(duration=2.0)`. `nthread` (default: every core) never changes a result. One `run` at a time:
    the rollout writes into buffers the simulator keeps.
    """

    def __init__(self, config: SimulatorConfig | None = None, *, nthread: int | None = None, **settings):
        self.config = dataclasses.replace(config or SimulatorConfig(), **settings)
        terrain = self.config.terrain
        self._grounds = [terrain.variant(k) for k in range(terrain.variants)]  # the grounds the trial seeds pick
        self._models = [robot.make_model(self.config.robot, ground=ground) for ground in self._grounds]
        self.model = self._models[0]
        self.nthread = (os.cpu_count() or 1) if nthread is None else int(nthread)
        self.timestep = float(self.model.opt.timestep)
        self.settle_steps = round(self.config.settle / self.timestep)
        self.nstep = self.settle_steps + round(self.duration / self.timestep)
        self._ctrl_low, self._ctrl_high = self.model.actuator_ctrlrange.T
        self._tau = robot.activation_time_constant(self.model)
        self._weight = float(self.model.body_subtreemass[1]) * GRAVITY  # the whole robot's [N]
        self._gains = self.model.actuator_gainprm[:, 0].copy()  # the servos' kp
        self._leg_masses = robot.leg_segment_masses(self.model)
        self._slices = robot.state_slices(self.model)
        self._datas = [mujoco.MjData(self.model) for _ in range(self.nthread)]
        self._pool = rollout.Rollout(nthread=self.nthread)
        self._demanded: dict[bytes, tuple[float, float]] = {}  # a blind gait's demands by policy (`demands`)
        self._paths: dict[bytes, tuple] = {}  # a blind gait's recent paths by policy (`_blind_paths`)
        # The rollout writes into these every call (fresh arrays would be page-faulted in each time).
        nstate = mujoco.mj_stateSize(self.model, robot.STATE_SPEC)
        self._state = np.empty((MAX_BATCH, self.nstep, nstate))
        self._sensors = np.empty((MAX_BATCH, self.nstep, self.model.nsensordata))

    def close(self) -> None:
        """Stop the thread pool."""
        self._pool.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def duration(self) -> float:
        """Return the scored length of a trial [s]."""
        return self.config.duration

    @property
    def noise(self) -> float:
        """Return the joint noise, as a fraction of each control range."""
        return self.config.noise

    @property
    def first_scored_step(self) -> int:
        """Return the index of the first state of the scored trial in a rollout (the end of settling)."""
        return max(self.settle_steps - 1, 0)

    @property
    def times(self) -> np.ndarray:
        """Return the gait clock at every physics step [s]: negative while settling, 0 when the trial starts."""
        return (np.arange(self.nstep) - self.settle_steps) * self.timestep

    @property
    def _command_times(self) -> np.ndarray:
        """Return the plan's clock the commands read at every physics step [s]: `times`, run `command_lead` ahead."""
        return self.times + self.config.gait.command_lead

    def demands(self, params: np.ndarray) -> Demands:
        """Return how far policies (P, 6) ask beyond the legs' reach and the controls' range over one gait cycle
        (a terrain-aware gait: over the whole trial, on the worst of the simulator's grounds). A blind gait's are
        remembered per policy (a search asks again for the policies it revisits; a row's demands do not depend on
        the rest of its batch)."""
        if not self.config.gait.terrain_aware:
            params = np.atleast_2d(np.asarray(params, dtype=float))
            keys = [row.tobytes() for row in params]

            def compute(missing: list) -> list:
                return [(path.reach_excess, path.control_excess)
                        for path in self._blind_paths(np.array([np.frombuffer(key) for key in missing]))]

            rows = np.array(remembered(self._demanded, keys, compute, DEMANDS_CACHE), dtype=float).reshape(len(keys), 2)
            return Demands(rows[:, 0], rows[:, 1], self.config.control_limit)
        if not len(params):
            return Demands(np.zeros(0), np.zeros(0), self.config.control_limit)
        each = [self._path(params, np.full(len(params), k))[2] for k in range(len(self._grounds))]
        return Demands(np.max([d.reach_excess for d in each], axis=0),
                       np.max([d.control_excess for d in each], axis=0), self.config.control_limit)

    def reachable(self, params: np.ndarray) -> np.ndarray:
        """Return which policies (P, 6) are reachable, as `demands(params).reachable` says: a blind gait's first
        checked on a few phases of its cycle (COARSE_STRIDE), where a target out of reach rules a policy out; only
        the rest are solved whole."""
        params = np.atleast_2d(np.asarray(params, dtype=float))
        if self.config.gait.terrain_aware or not len(params):
            return self.demands(params).reachable
        phases = np.arange(0, CYCLE_SAMPLES, COARSE_STRIDE) / CYCLE_SAMPLES
        coarse = inverse_kinematics(self.targets(params, phases, None)).error.max(axis=(1, 2))
        reachable = coarse <= REACH_TOLERANCE + ROUNDING
        reachable[reachable] = self.demands(params[reachable]).reachable
        return reachable

    def targets(self, params: np.ndarray, cycles: np.ndarray, grounds: np.ndarray | None,
                corrections: Corrections | None = None) -> np.ndarray:
        """Return the toe targets (P, T, 4, 3) of policies (P, 6) at cycle positions (P or 1, T), each on its
        ground (variant indices (P,); a blind gait ignores them and `corrections`, footholds.terrain_foot_targets')."""
        if not self.config.gait.terrain_aware:
            return foot_targets(params, cycles, self.config.gait)
        grounds = np.zeros(len(params), dtype=int) if grounds is None else grounds
        return terrain_foot_targets(params, cycles, self.config.gait, [self._grounds[k] for k in grounds],
                                    corrections)

    @property
    def _samples_per_cycle(self) -> int:
        return AWARE_SAMPLES if self.config.gait.terrain_aware else CYCLE_SAMPLES

    def _path(self, params: np.ndarray, grounds: np.ndarray | None):
        """Return the IK solution and actuator lengths (P, N, 12) at N samples of the gait, and their Demands.

        A blind gait repeats one cycle, sampled CYCLE_SAMPLES times; a terrain-aware one is sampled AWARE_SAMPLES
        times a cycle over the whole trial (its demands count the samples up to the trial's end). Between samples
        the lengths move linearly, so the feed-forward control (length + tau * rate) reaches its extremes at a
        sample, with the rate of the segment on either side of it.
        """
        cyclic = not self.config.gait.terrain_aware
        per_cycle = self._samples_per_cycle
        count = per_cycle if cyclic else int(np.ceil(params[:, 1].max() * self.duration * per_cycle)) + 2
        samples = np.arange(count) / per_cycle
        toes = self.targets(params, samples, grounds)
        solution = inverse_kinematics(toes)
        lengths = actuator_lengths(solution.joints)  # (P, N, 12)
        if self.config.gait.load_feedforward:
            design = self.config.gait
            share = design.swing_share(params)[:, None, None]
            loading = np.broadcast_to(foot_loading(leg_phase(samples, design), share), toes.shape[:-1])
            lengths += load_offsets(solution.joints, toes, loading, self._weight, self._leg_masses, self._gains)
        following = np.roll(lengths, -1, axis=1) if cyclic else np.concatenate([lengths[:, 1:], lengths[:, -1:]], 1)
        rate = (following - lengths) * (per_cycle * params[:, 1, None, None])  # per second
        lead = self._tau * rate
        controls = np.concatenate([lengths + lead, following + lead], axis=1)  # segment k: samples k to k + 1
        error = solution.error
        highest = lowest = controls
        if not cyclic:  # past the trial's end a slow policy's samples count for nothing
            within = samples <= params[:, 1, None] * self.duration + 1
            error = np.where(within[..., None], error, 0.0)
            within = np.concatenate([within, within], axis=1)[..., None]
            highest, lowest = np.where(within, controls, -np.inf), np.where(within, controls, np.inf)
        span = self._ctrl_high - self._ctrl_low
        beyond = np.maximum((highest.max(axis=1) - self._ctrl_high) / span, (self._ctrl_low - lowest.min(axis=1)) / span)
        return solution, lengths, Demands(error.max(axis=(1, 2)), np.maximum(beyond.max(axis=1), 0.0),
                                          self.config.control_limit)

    def _blind_paths(self, params: np.ndarray) -> list[_BlindPath]:
        """Return a blind gait's path of each policy (P, 6), remembering the recent ones (RECENT_PATHS): each row of
        `_path` is the same whatever batch it is solved in."""

        def compute(missing: list) -> list:
            solution, lengths, demands = self._path(np.array([np.frombuffer(key) for key in missing]), None)
            clipped = np.count_nonzero(solution.error > IK_TOLERANCE, axis=(1, 2))
            return [_BlindPath(*row) for row in zip(solution.joints[:, 0].copy(), lengths, clipped.tolist(),
                                                   demands.reach_excess.tolist(), demands.control_excess.tolist())]

        return remembered(self._paths, [row.tobytes() for row in params], compute, RECENT_PATHS)

    def plan(self, params: np.ndarray, grounds: np.ndarray | None = None) -> Plan:
        """Return the Plan of policies (P, 6): noise-free controls, start states, and how far out of reach they ask
        (a terrain-aware gait: each on its ground, variant indices (P,), the first where None).

        IK runs once per policy on CYCLE_SAMPLES phases of one gait cycle, repeated (a terrain-aware gait: on
        AWARE_SAMPLES phases of each cycle of the trial); each physics step interpolates the actuator lengths
        linearly in phase (lift-off and touch-down fall on samples). The controls then feed forward the activation
        filter (kinematics.feedforward_controls).
        """
        if self.config.gait.terrain_aware:
            solution, lengths, demands = self._path(params, grounds)
            first_joints, clipped = solution.joints[:, 0], np.count_nonzero(solution.error > IK_TOLERANCE, axis=(1, 2))
        else:
            paths = self._blind_paths(np.asarray(params, dtype=float))
            first_joints, lengths = np.stack([p.first_joints for p in paths]), np.stack([p.lengths for p in paths])
            clipped = np.array([p.ik_clipped for p in paths])
            demands = Demands(np.array([p.reach_excess for p in paths]), np.array([p.control_excess for p in paths]),
                              self.config.control_limit)
        path = self._between_samples(lengths, gait_cycles(params, self._command_times))
        controls = feedforward_controls(path, self.timestep, self._tau)
        starts = robot.initial_states(self.model, first_joints, params[:, 0])
        return Plan(params, controls, starts, clipped, demands)

    def _between_samples(self, lengths: np.ndarray, cycles: np.ndarray) -> np.ndarray:
        """Return actuator lengths (P, T, 12) at gait-cycle positions `cycles` (P, T), moving linearly between a
        plan's samples `lengths` (P, N, 12): lift-off and touch-down fall on samples; a blind gait's repeat."""
        samples = lengths.shape[1]
        position = cycles * self._samples_per_cycle  # in samples
        below = np.floor(position)
        weight = (position - below)[..., None]
        below = below.astype(np.int64)
        below, above = ((below % samples, (below + 1) % samples) if not self.config.gait.terrain_aware
                        else (np.minimum(below, samples - 1), np.minimum(below + 1, samples - 1)))
        flat = lengths.reshape(-1, lengths.shape[-1])  # (P * N, 12): row p * N + k is policy p's sample k
        first = (np.arange(len(lengths)) * samples)[:, None]
        path = flat.take(below + first, axis=0)
        path *= 1.0 - weight
        following = flat.take(above + first, axis=0)
        following *= weight
        path += following  # = below's lengths * (1 - weight) + above's * weight, without temporaries
        return path

    def noise_draws(self, seeds: np.ndarray) -> np.ndarray:
        """Return the joint noise of each trial seed per noise period (P, periods, 12): Gaussian, sigma = noise x
        control range; each period's value holds for NOISE_PERIOD_STEPS physics steps."""
        periods = -(-self.nstep // NOISE_PERIOD_STEPS)
        sigma = self.noise * (self._ctrl_high - self._ctrl_low)
        draws = np.stack([np.random.default_rng(int(s)).standard_normal((periods, self.model.nu)) for s in seeds])
        return draws * sigma

    def noise_for(self, seeds: np.ndarray) -> np.ndarray:
        """Return the joint noise (P, nstep, 12) of each trial seed, step by step."""
        return np.repeat(self.noise_draws(seeds), NOISE_PERIOD_STEPS, axis=1)[:, : self.nstep]

    def add_noise(self, controls: np.ndarray, seeds: np.ndarray) -> None:
        """Add each trial seed's joint noise to its controls (P, nstep, 12) in place (as `controls += noise_for`)."""
        draws = self.noise_draws(seeds)
        whole = self.nstep // NOISE_PERIOD_STEPS  # periods that lie wholly inside the trial
        held = controls[:, : whole * NOISE_PERIOD_STEPS].reshape(len(controls), whole, NOISE_PERIOD_STEPS, -1)
        held += draws[:, :whole, None, :]
        controls[:, whole * NOISE_PERIOD_STEPS :] += draws[:, whole:whole + 1]  # the last, cut-short period

    def run(self, policies, seeds, record: bool = False) -> Outcome:
        """Simulate one trial per (policy, seed) pair and return their Outcome (with a Recording if asked)."""
        if os.environ.get(NO_SIMULATION):
            raise RuntimeError(f"simulation is switched off here ({NO_SIMULATION} is set): this should only read")
        params = as_array(policies)
        seeds = _check_seeds(seeds, len(params))
        parts = [self._run_batch(params[i : i + MAX_BATCH], seeds[i : i + MAX_BATCH], record)
                 for i in range(0, len(params), MAX_BATCH)]
        return Outcome.concatenate(parts)

    def _run_batch(self, params: np.ndarray, seeds: np.ndarray, record: bool) -> Outcome:
        grounds = self.config.terrain.variant_of(seeds)
        plan = self.plan(params, grounds)
        n = len(params)
        models = self.model if len(self._models) == 1 else [self._models[k] for k in grounds]
        if self.config.gait.terrain_aware and self.config.gait.replan_every is not None:
            state, sensors, saturated = self._replanned_rollout(plan, seeds, grounds, models)
            return self._score(state, sensors, plan, grounds, saturated, record)
        controls = plan.controls
        if self.noise > 0:
            self.add_noise(controls, seeds)
        saturated = self._saturated(controls)
        np.clip(controls, self._ctrl_low, self._ctrl_high, out=controls)
        # chunk_size 1: a thread that finishes early takes the next single trial, so no core idles at the end.
        state, sensors = self._pool.rollout(models, self._datas, plan.starts, controls, chunk_size=1,
                                            state=self._state[:n], sensordata=self._sensors[:n])
        return self._score(state, sensors, plan, grounds, saturated, record)

    def _saturated(self, controls: np.ndarray) -> np.ndarray:
        """Return per trial the share of the scored part's control samples (P, nstep, 12) outside their range."""
        scored = controls[:, self.settle_steps:]
        return ((scored < self._ctrl_low) | (scored > self._ctrl_high)).mean(axis=(1, 2))

    def _replanned_rollout(self, plan: Plan, seeds: np.ndarray, grounds: np.ndarray, models):
        """Return the states, sensor values and saturated shares of trials whose terrain-aware plan is remade
        every `replan_every` seconds from the torso's measured progress (mujoco.rollout runs each part).

        The settling runs the nominal plan (`plan`, which also gives the start states and the demands); then at each
        replanning time the torso's measured progress and its stance toes' sag (`_measured`) correct the steps that
        land from then on, and the part's controls are made afresh (`_window_controls`)."""
        n, params = len(plan.params), plan.params
        every = round(self.config.gait.replan_every / self.timestep)
        bounds = [0, *range(self.settle_steps, self.nstep, every), self.nstep]
        controls = plan.controls
        noise = self.noise_for(seeds) if self.noise > 0 else None
        corrections = Corrections(np.zeros(0), np.zeros((n, 0)), np.zeros((n, 0)))
        state, sensors, current = self._state[:n], self._sensors[:n], plan.starts
        for a, b in pairwise(sorted(set(bounds))):
            if a >= self.settle_steps:
                corrections = self._measured(params, grounds, corrections, state[:, a - 1], sensors[:, a - 1], a)
                controls[:, a:b] = self._window_controls(params, grounds, corrections, a, b)
            if noise is not None:
                controls[:, a:b] += noise[:, a:b]
            part = np.clip(controls[:, a:b], self._ctrl_low, self._ctrl_high)
            state[:, a:b], sensors[:, a:b] = self._pool.rollout(models, self._datas, current, part, chunk_size=1)
            current = state[:, b - 1]
        return state, sensors, self._saturated(controls)

    def _measured(self, params: np.ndarray, grounds: np.ndarray, corrections: Corrections, state: np.ndarray,
                  sensors: np.ndarray, step: int) -> Corrections:
        """Return `corrections` with what the state and sensor values (P, ...) at the end of physics step `step` - 1
        tell: how far along the torso is against the plan's torso (the nominal path and the plan's shift along it,
        footholds.torso_pose), and how far its stance toes sit above their targets in the torso frame (the mean
        over the legs in stance)."""
        qpos = state[:, self._slices["qpos"]]
        position = robot.torso_position(qpos)
        now = self.times[step]
        cycles = gait_cycles(params, np.array([now]))
        plan = world_plan(params, cycles, self.config.gait, [self._grounds[k] for k in grounds], corrections)
        targets = torso_frame_targets(plan)[:, 0]  # (P, 4, 3)
        toes = sensors[:, robot.TOE_SLICE].reshape(-1, 4, 3)
        achieved = _in_torso_frame(robot.torso_quaternion(qpos), toes - position[:, None])
        standing = ~in_swing(cycles[:, 0], self.config.gait, params)
        sag = np.where(standing, achieved[..., 2] - targets[..., 2], 0.0).sum(axis=1) / standing.sum(axis=1)
        ahead = position[:, 0] - planned_speed(params, self.config.gait) * now - plan.torso_shift[:, 0]
        return Corrections(np.append(corrections.times, now), np.column_stack([corrections.ahead, ahead]),
                           np.column_stack([corrections.sag, sag]))

    def _window_controls(self, params: np.ndarray, grounds: np.ndarray, corrections: Corrections, a: int,
                         b: int) -> np.ndarray:
        """Return the noise-free feed-forward controls (P, b - a, 12) of physics steps a to b - 1 of a terrain-aware
        plan with `corrections`, its IK run on the AWARE_SAMPLES-per-cycle samples those steps lie between."""
        position = gait_cycles(params, self._command_times[a:min(b + 1, self.nstep)]) * AWARE_SAMPLES
        below = np.floor(position)
        weight = (position - below)[..., None]
        below = below.astype(np.int64)
        base = below[:, :1]
        cycles = (base + np.arange(int((below - base).max()) + 2)) / AWARE_SAMPLES
        lengths = actuator_lengths(inverse_kinematics(self.targets(params, cycles, grounds, corrections)).joints)
        at = lambda index: np.take_along_axis(lengths, index[..., None], axis=1)
        path = at(below - base) * (1.0 - weight) + at(below - base + 1) * weight
        return feedforward_controls(path, self.timestep, self._tau)[:, : b - a]

    def _score(self, state: np.ndarray, sensors: np.ndarray, plan: Plan, grounds: np.ndarray, saturated: np.ndarray,
               record: bool) -> Outcome:
        qpos = state[:, self.first_scored_step:, self._slices["qpos"]]
        position, quaternion = robot.torso_position(qpos), robot.torso_quaternion(qpos)
        toes = sensors[:, self.first_scored_step:, robot.TOE_SLICE].reshape(*qpos.shape[:2], 4, 3)
        steps = position.shape[1]
        broken = ~np.isfinite(qpos).all(axis=-1)
        broken[:, 1:] |= np.linalg.norm(np.diff(np.nan_to_num(position), axis=1), axis=-1) > _JUMP
        diverged = broken.any(axis=1)
        if diverged.any():
            warnings.warn(f"{diverged.sum()} trial(s) diverged; they are scored as falls", RuntimeWarning,
                          stacklevel=3)
        fallen = robot.has_fallen(position[..., 2], robot.torso_up_z(quaternion)) | broken
        fell = fallen.any(axis=1)
        fall_step = fallen.argmax(axis=1)
        first = np.where(fell, fall_step, steps - 1)
        ground = np.empty(toes.shape[:-1])  # the ground's height under each toe, on each trial's own ground
        for k in np.unique(grounds):
            mine = grounds == k
            ground[mine] = self._grounds[k].ground_height(toes[mine, ..., 0], toes[mine, ..., 1])
        rise = toes[..., 2] - ground - TOE_RADIUS  # (P, T, 4)
        airborne = (rise > AIR_GAP).sum(axis=-1) >= 2
        highest, ends = self._swings(plan.params, rise, first)
        dragged = highest < STEP_SHARE * plan.params[:, FIELDS.index("lift_height"), None, None]  # whole swings only
        crawl_end = self._crawl_end(plan.params, airborne, np.where(np.isfinite(highest), dragged, False), ends)
        kept_crawl = crawl_end >= first  # the rule held to the trial's end or its fall
        left_crawl = np.zeros(len(first), dtype=bool)
        if self.config.crawl_limit is not None:
            left_crawl = ~kept_crawl
            if not self.config.shows_later_falls:
                fell &= ~left_crawl  # the rule of the whole trial: a fall after the crawl ended is not the trial's
            first = np.where(left_crawl, crawl_end, first)
        last_good = np.where(broken[np.arange(len(first)), first], np.maximum(first - 1, 0), first)
        heading0 = robot.torso_heading(quaternion[:, 0])
        forward = np.stack([np.cos(heading0), np.sin(heading0)], axis=-1)
        end = position[np.arange(len(first)), last_good, :2]
        distance = np.einsum("ij,ij->i", end - position[:, 0, :2], forward)
        within = np.arange(steps)[None, :] <= first[:, None]
        heading_end = robot.torso_heading(quaternion[np.arange(len(first)), last_good])
        drift = np.rad2deg((heading_end - heading0 + np.pi) % (2 * np.pi) - np.pi)
        speed = distance / self.duration
        rms, largest = self._tracking(plan.params, grounds, position, quaternion, toes, first)
        return Outcome(
            distance=distance, speed_mm_s=1000.0 * speed, leg_lengths_per_s=speed / robot.LEG_LENGTH, fell=fell,
            fall_time=np.where(fell, fall_step * self.timestep, np.nan),
            crawl_end_time=np.where(left_crawl, first * self.timestep, np.nan),
            airborne_fraction=(airborne & within).sum(axis=1) / within.sum(axis=1), heading_drift=drift,
            diverged=diverged, ik_clipped=plan.ik_clipped, reach_excess=plan.demands.reach_excess,
            control_excess=plan.demands.control_excess, saturated=saturated, tracking_rms_mm=rms,
            tracking_max_mm=largest,
            least_foot_rise=np.where(within[..., None], np.nan_to_num(rise, nan=-np.inf), -np.inf).max(axis=1).min(axis=1),
            missed_steps=_missed_share(highest, ends, dragged, first), crawled=kept_crawl,
            recording=self._recording(state, sensors) if record else None)

    def _crawl_end(self, params: np.ndarray, airborne: np.ndarray, dragged: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Return per trial the step of the scored part at which the crawl rule first fails (the step count if it
        never does): two or more feet `airborne` (P, T) for `crawl_limit` (where None CRAWL_SHARE, or WINDOW_SHARE
        over a window) of the trial's scored duration, or of the last `crawl_window` cycles (windows after the walk's
        first cycle, which starts from standing, as the swings counted are; shorter where the trial holds less), or
        the end of the `drag_limit`-th successive `dragged` swing (P, 4, S) of one foot, each swing ending at its
        step `ends` (P, 4, S)."""
        config = self.config
        limit = config.crawl_limit
        if limit is None:
            limit = CRAWL_SHARE if config.crawl_window is None else WINDOW_SHARE
        steps = airborne.shape[1]
        counted = np.concatenate([np.zeros((len(airborne), 1), dtype=np.int64), np.cumsum(airborne, axis=1)], axis=1)
        if config.crawl_window is None:
            over = counted[:, 1:] >= limit * steps
        else:  # the share of each step's last window, whole windows after the walk's first cycle (from standing)
            first_cycle = np.ceil(1.0 / params[:, FIELDS.index("speed")] / self.timestep)[:, None]  # [steps]
            # a window of crawl_window cycles, or whatever the trial holds after the walk's first cycle
            span = np.maximum(np.minimum(np.rint(config.crawl_window * first_cycle), steps - first_cycle), 1).astype(int)
            now = np.arange(1, steps + 1)[None, :]
            began = now - span
            over = (began >= first_cycle) & (
                counted[:, 1:] - np.take_along_axis(counted, np.clip(began, 0, steps), axis=1) >= limit * span)
        end = np.where(over.any(axis=1), over.argmax(axis=1), steps)
        runs = dragged
        for _ in range(config.drag_limit - 1):  # a swing ends the crawl where it and the ones before it all dragged
            runs = runs & np.concatenate([np.zeros_like(runs[..., :1]), runs[..., :-1]], axis=-1)
        return np.minimum(end, np.where(runs, ends, steps).min(axis=(1, 2)))

    def _swings(self, params: np.ndarray, rise: np.ndarray, first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return per trial, leg and swing (P, 4, S) the foot's highest rise in it (its rise (P, T, 4) above the
        ground under it) and the step of the scored part at which it ends (the first after it). Counted are the
        swings ended by step `first` after the walk's first cycle, which starts from standing (-inf for the rest)."""
        design = self.config.gait
        cycles = gait_cycles(params, self.times[self.first_scored_step:])  # (P, T)
        swing = np.floor(cycles[..., None] - design.lift_off())  # (P, T, 4): which swing of its leg a step is in
        count = int(np.nanmax(swing, initial=0)) + 2
        ending = np.arange(count) + (design.lift_off()[:, None] + design.swing_share(params)[:, None, None])  # cycles
        ends = np.stack([np.searchsorted(c, e) for c, e in zip(cycles, ending)])  # (P, 4, S)
        p, t, leg = np.nonzero(in_swing(cycles, design, params) & (swing >= 1))
        k = swing[p, t, leg].astype(int)
        whole = ends[p, leg, k] <= first[p]
        highest = np.full(ends.shape, -np.inf)
        np.maximum.at(highest, (p[whole], leg[whole], k[whole]), np.nan_to_num(rise[p, t, leg][whole], nan=-np.inf))
        return highest, ends

    def _tracking(self, params: np.ndarray, grounds: np.ndarray, position: np.ndarray, quaternion: np.ndarray,
                  toes: np.ndarray, first: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return per trial the RMS and the largest distance [mm] between the toes and their commanded targets in the
        torso frame, every TRACKING_EVERY steps of the scored part up to its first fallen step."""
        rows = np.arange(0, position.shape[1], TRACKING_EVERY)
        targets = self.targets(params, gait_cycles(params, rows * self.timestep), grounds)
        achieved = _in_torso_frame(quaternion[:, rows], toes[:, rows] - position[:, rows, None, :])
        error = np.linalg.norm(np.nan_to_num(achieved) - targets, axis=-1)  # (P, T, 4)
        within = (rows[None, :] <= first[:, None])[..., None]
        counted = within.sum(axis=(1, 2)) * error.shape[-1]
        rms = np.sqrt(np.where(within, error**2, 0.0).sum(axis=(1, 2)) / counted)
        return 1000.0 * rms, 1000.0 * np.where(within, error, 0.0).max(axis=(1, 2))

    def commanded_joints(self, policies, times) -> np.ndarray:
        """Return the joint angles (P, T, 4, 3: yaw, pitch, knee; the ankle is -pitch - knee) the servos are commanded
        at `times` [s, the clock of `times` and `Recording.time`] for policies (P, 6) of a blind gait: the plan's
        actuator lengths (the IK of its toe targets, with the stance load's offsets where they are fed forward)
        `command_lead` ahead, which the activation filter follows exactly (`plan`), in joint angles."""
        params = as_array(policies)
        if self.config.gait.terrain_aware:
            raise ValueError("commanded_joints follows a blind gait's plan; this simulator's gait is terrain-aware")
        lengths = np.stack([path.lengths for path in self._blind_paths(params)])
        cycles = gait_cycles(params, np.asarray(times, dtype=float) + self.config.gait.command_lead)
        return joints_of_lengths(self._between_samples(lengths, cycles))

    def achieved_toe_paths(self, policies, seeds, phases: int = 48) -> np.ndarray:
        """Return where the toes went over a cycle (P, phases, 4, 3), in the torso frame as `foot_targets` plans
        them: one recorded trial per (policy, seed) pair, its toes' mean position in each of `phases` equal parts of
        the cycle over the cycles after the walk's first (up to a fall); NaN in a part none reached."""
        params = as_array(policies)
        out = self.run(params, seeds, record=True)
        rec = out.recording
        toes = _in_torso_frame(rec.torso_quaternion, rec.toe_position - rec.torso_position[:, :, None, :])
        cycles = gait_cycles(params, rec.time)  # (P, T)
        kept = (cycles >= 1) & ~(out.fell[:, None] & (rec.time[None, :] >= np.nan_to_num(out.fall_time)[:, None]))
        part = np.minimum((cycles % 1.0 * phases).astype(int), phases - 1)
        paths = np.full((len(params), phases, 4, 3), np.nan)
        for k in range(phases):
            chosen = (kept & (part == k))[..., None, None]
            count = chosen.sum(axis=1)
            paths[:, k] = np.where(count > 0, np.where(chosen, toes, 0.0).sum(axis=1) / np.maximum(count, 1), np.nan)
        return paths

    def _recording(self, state: np.ndarray, sensors: np.ndarray) -> Recording:
        qpos = state[:, self.first_scored_step:, self._slices["qpos"]]
        sensors = sensors[:, self.first_scored_step:]
        shape = qpos.shape[:2]
        return Recording(
            time=np.arange(shape[1]) * self.timestep, torso_position=robot.torso_position(qpos).copy(),
            torso_quaternion=robot.torso_quaternion(qpos).copy(),
            joint_angles=qpos[..., robot.leg_joint_addresses(self.model)],
            actuator_force=sensors[..., robot.ACTUATOR_FORCE_SLICE].copy(),
            joint_torque=sensors[..., robot.JOINT_TORQUE_SLICE].reshape(*shape, 4, 4).copy(),
            toe_position=sensors[..., robot.TOE_SLICE].reshape(*shape, 4, 3).copy())  # the buffers are reused


def _missed_share(highest: np.ndarray, ends: np.ndarray, dragged: np.ndarray, first: np.ndarray) -> np.ndarray:
    """Return per trial the share of its feet's whole swings (P, 4, S) ended by step `first` that were `dragged`."""
    counted = np.isfinite(highest) & (ends <= first[:, None, None])
    return (counted & dragged).sum(axis=(1, 2)) / np.maximum(counted.sum(axis=(1, 2)), 1)


def _in_torso_frame(quaternion: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Return world vectors (..., n, 3) in the torso's frame, its orientation given by w-x-y-z quaternions (..., 4)."""
    w, x, y, z = np.moveaxis(quaternion, -1, 0)
    rotation = np.stack([  # torso to world, (..., 3, 3)
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)], axis=-2)
    return np.einsum("...ji,...lj->...li", rotation, vectors)


def _check_seeds(seeds, count: int) -> np.ndarray:
    array = np.asarray(seeds)
    if array.ndim != 1 or len(array) != count:
        raise ValueError(f"seeds must give one integer per policy: {count} policies, got seeds of shape "
                         f"{array.shape}")
    if len(array) and (not np.issubdtype(array.dtype, np.integer) or (array < 0).any()):
        raise ValueError(f"seeds must be non-negative integers, got {array.tolist()}")
    return array
