"""The thesis's model-based controller (chapter 4.1): a single-step crawl gait with quadratic swing arcs.

One leg swings at a time, front and back legs alternating in the swing order (our Fig. 4-2); each leg swings
for a quarter of the gait cycle and stands for three quarters. A design may instead swing legs in groups: the
diagonal trot (`TROT`) swings two diagonal legs together for half a cycle each, as the thesis's fast
alternative to the crawl. In stance the foot slides straight back along
the ground; in swing it follows a parabola from lift-off to touch-down whose apex is `lift_height` above the
ground. Front feet land `fore_step` ahead of their neutral point and lift off `aft_step` behind it; rear feet
use the two mirrored (land `aft_step` ahead, lift `fore_step` behind), so the walk is front-to-back symmetric.
The body sways sideways away from the stepping side, which keeps the crawl statically balanced; at fast cycle
rates its amplitude shrinks so that the commanded sideways acceleration stays below the one that rocks the stance
feet off the ground (notebook 04). The order, the sway and the neutral foot point are the gait's fixed design
(`GaitDesign`, part of the simulator's config), not searched parameters. The sway and the neutral point are either
set by hand or derived per policy by a physical rule that never looks at the score: the neutral point at the
middle of the leg's reachable stride at the stance height and width (`neutral_reach`); the sway's amplitude half
the way from the hips' centre line to the feet's (`leaning_sway`), capped by the sideways acceleration that rocks
stance feet up; its phase either leads the steps by EQUAL_LEAN, where every foot lifts off at the same lean (the
default), or is derived so that the body leans furthest from a side midway through that side's swings (which
maximises the static stability margin, `stability_margins`, but leaves the hind feet to drag).
The controller that walks its plan (issue 34, the default) times its legs by measured lags: the legs' commands lead
the plan by COMMAND_LEAD, the sway makes up the rest of the torso's lag (SWAY_LAG), each swing ends `swing_pause`
seconds before the next step lifts its foot, so that a foot that lands late is down first (the swing share is then a
step less that pause), and the stance load is fed forward (`load_feedforward`, quadlearn.simulation.load).
The ideal ground speed is (fore_step + aft_step) * speed / (1 - swing share): 4/3 of stride times cycle rate
for the crawl, twice it for the trot.
This module knows nothing of MuJoCo.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields
from typing import ClassVar

import numpy as np

from quadlearn.simulation.kinematics import HIP_POSITIONS, LEGS, TOE_RADIUS, inverse_kinematics
from quadlearn.simulation.load import GRAVITY
from quadlearn.simulation.reach import REACH_TOLERANCE
from quadlearn.simulation.remembered import remembered
from quadlearn.validation import number, setting

CYCLE_SAMPLES = 240  # samples per gait cycle (IK, plots); a multiple of 8 so every phase event lies on a sample
# The hand-set neutral foot point: this far ahead of a front hip (behind a rear hip) [m] and `leg_width` to its
# side, about where the splayed legs reach the ground at rest (the chapter-5 grid of ec8b70a used it).
NEUTRAL_REACH = 0.3
BALANCE_PHASES = 48  # phases per cycle at which `stability_margins` checks the support triangle
# The controller that walks its plan (issue 34) times its legs by three measured lags (benchmarks/step_timing.py,
# the start and chapter 5's optimum at 0.6 to 1.4 Hz, blind on flat ground, the stance load fed forward):
EQUAL_LEAN = 0.125  # a sway lead [cycles] at which every foot lifts off at the same lean away from it
# The legs' commands lead the plan by this much [s]: with it the feet lift off on time (their median lift-off lag
# is within 5 ms of 0; 55 ms without it).
COMMAND_LEAD = 0.07
# Each swing ends this long before the next lift-off [s]: about the 90th percentile of the feet's touch-down lag
# measured with this pause (a shorter swing lands later: 9 in 10 feet are down before the next lifts).
SWING_PAUSE = 0.12
# The torso lags its commanded sway by about this much at every cycle rate (benchmarks/sway_lag.py: the median over
# three policies at 0.6 to 1.8 Hz); the sway makes up what the legs' command lead leaves of it (`sway_lag`), so that
# the body leans over the stance feet as planned (and the terrain-aware crawl's when a hind foot lifts onto a step).
SWAY_LAG = 0.11  # [s]
LEAN_SHARE = 0.5  # a derived sway leans the body this share of the way from the hips' centre line to the feet's
UNITS = {"shoulder_height": "m", "speed": "Hz", "lift_height": "m", "fore_step": "m", "aft_step": "m",
         "leg_width": "m"}

_FRONT = np.array([leg.startswith("front") for leg in LEGS])
_SIDE = np.sign(HIP_POSITIONS[:, 1])
_FORE = np.sign(HIP_POSITIONS[:, 0])


@dataclass(frozen=True)
class GaitDesign:
    """The gait's fixed choices, which the searches do not change: the swing order and the body's sway.

    `swing_order` is the cycle's steps in order, each a leg or legs joined by "+" that swing together; each step
    takes an equal part of the cycle (its swing fraction, 1 / the number of steps), and every leg swings once."""

    # The lateral-sequence crawl: front and back steps alternate, each side steps twice in a row while the body
    # leans over the other side.
    swing_order: tuple[str, ...] = setting(
        ("back_left", "front_left", "back_right", "front_right"), "one per quarter cycle")
    sway: float | None = setting(
        None, "sideways sway of the body, sinusoidal at the cycle rate, away from the swinging side [m] (None: "
              "LEAN_SHARE of the way from the hips' centre line to the feet's, per policy; 0 for a gait that swings "
              "legs together)")
    sway_lead: float | None = setting(
        EQUAL_LEAN, "the sway leads the steps by this part of a cycle (0.125: each foot lifts at the same lean; "
                    "None: the body leans furthest from a side midway through that side's swings)")
    sway_lag: float = setting(
        round(SWAY_LAG - COMMAND_LEAD, 9),
        "the torso's lag behind its commanded sway that the command makes up [s]: the sway leads by `sway_lead` plus "
        "this lag times the cycle rate (`torso_lag` less the legs' command lead; benchmarks/sway_lag.py measures it)",
        before=0.0)
    torso_lag: float = setting(
        SWAY_LAG, "the torso's measured lag behind its commanded sway [s] with these servos (benchmarks/sway_lag.py): "
                  "the sway lag that makes it up is it less the command lead", before=SWAY_LAG)
    # Above this commanded sideways acceleration the sway rocks stance feet off the ground (a crawl keeps three
    # down), so the amplitude at cycle rate f is min(sway, sway_acceleration / (2 pi f)^2).
    sway_acceleration: float | None = setting(
        5.0, "cap on the sway's commanded sideways acceleration [m/s^2] (None: no cap)")
    pressure_lean: bool = setting(
        False, "a derived sway leans the centre of pressure, not the body, LEAN_SHARE of the way (the cart-table "
               "model: the body sways that lean / (1 + h (2 pi f)^2 / g), h the shoulder height, f the cycle rate)",
        before=False)
    neutral_reach: float | None = setting(
        None, "the neutral foot point's distance ahead of a front hip (behind a rear hip) [m] (None: the "
                       "middle of the leg's reachable stride at the stance height and width, per policy)",
        before=NEUTRAL_REACH)
    terrain_aware: bool = setting(
        False, "plan the feet over the ground's height map (quadlearn.simulation.footholds) instead of flat ground",
        before=False)
    planned_speed_share: float = setting(
        1.0, "terrain-aware: the share of its kinematic speed the plan takes the torso to walk at", before=1.0)
    load_feedforward: bool = setting(
        True, "add to each stance leg's command the force that carries its share of the weight, over the servo's "
              "gain (quadlearn.simulation.load), so the torso does not sag on its servos", before=False)
    replan_every: float | None = setting(
        0.5, "terrain-aware: remake the plan this often [s] from the torso's measured progress (None: open loop)",
        before=0.5)
    command_lead: float = setting(
        COMMAND_LEAD,
        "the legs' commands run this far [s] ahead of the plan's clock, which making up the servos' lag keeps the "
        "feet on time (COMMAND_LEAD: the feet's measured lift-off lag, benchmarks/step_timing.py)", before=0.0)
    swing_pause: float = setting(
        SWING_PAUSE,
        "each leg's swing ends this long [s] before the next step's lift-off, all four feet standing in between, so "
        "that a foot that lands late is down before the next lifts (SWING_PAUSE: the feet's measured touch-down lag, "
        "benchmarks/step_timing.py); at most half of a step (`swing_share`)", before=0.0)

    def __post_init__(self) -> None:
        order = tuple(self.swing_order)
        if not all(isinstance(step, str) for step in order) \
                or sorted(leg for step in order for leg in step.split("+")) != sorted(LEGS):
            raise ValueError(f"swing_order must name each of {list(LEGS)} once (legs that swing together joined "
                             f"by '+'), got {list(order)}")
        object.__setattr__(self, "swing_order", order)
        if self.sway_lead is None and self.sway and len(order) != len(LEGS):
            raise ValueError(f"a derived sway lead (sway_lead None) with a set sway ({self.sway} m) needs a "
                             f"single-step crawl, which leans away from each side's swings; swing_order "
                             f"{list(order)} swings legs together (a derived sway, None, is 0 there)")
        if self.sway is not None:
            object.__setattr__(self, "sway", number("sway", self.sway, 0.0,
                                                    meaning="a non-negative distance [m] or None (derived)"))
        if self.sway_lead is not None:
            object.__setattr__(self, "sway_lead", number("sway_lead", self.sway_lead,
                                                         meaning="a finite number or None (derived)"))
        object.__setattr__(self, "sway_lag", number("sway_lag", self.sway_lag, 0.0,
                                                    meaning="a non-negative time [s]"))
        object.__setattr__(self, "command_lead", number("command_lead", self.command_lead, 0.0,
                                                        meaning="a non-negative time [s]"))
        object.__setattr__(self, "swing_pause", number("swing_pause", self.swing_pause, 0.0,
                                                       meaning="a non-negative time [s]"))
        object.__setattr__(self, "torso_lag", number("torso_lag", self.torso_lag, 0.0,
                                                     meaning="a non-negative number of seconds"))
        if self.sway_acceleration is not None:
            object.__setattr__(self, "sway_acceleration", number(
                "sway_acceleration", self.sway_acceleration, 0.0, above=True,
                meaning="a positive number [m/s^2] or None (no cap)"))
        if not isinstance(self.terrain_aware, bool):
            raise ValueError(f"terrain_aware must be True or False, got {self.terrain_aware!r}")  # noqa: TRY004
        object.__setattr__(self, "planned_speed_share", number(
            "planned_speed_share", self.planned_speed_share, 0.0, above=True, meaning="a positive share"))
        if self.replan_every is not None:
            object.__setattr__(self, "replan_every", number(
                "replan_every", self.replan_every, 0.0, above=True, meaning="a positive number of seconds or None"))
        if self.neutral_reach is not None:
            object.__setattr__(self, "neutral_reach", number(
                "neutral_reach", self.neutral_reach, meaning="a distance [m] or None (the middle of the reach)"))

    def sway_at(self, params: np.ndarray) -> np.ndarray:
        """Return the sway amplitude [m] of policies (P, 6): `sway` (or where None `leaning_sway` for a single-step
        crawl, of the body or with `pressure_lean` of the centre of pressure, and 0 for a gait that swings legs
        together: a diagonal pair's support line runs under the body), capped by `sway_acceleration` at each
        policy's cycle rate."""
        params = np.atleast_2d(params)
        if self.sway is None:
            amplitude = leaning_sway(params) if self.single_step else np.zeros(len(params))
            if self.pressure_lean:
                rate = 2 * np.pi * params[:, FIELDS.index("speed")]
                amplitude = amplitude / (1.0 + params[:, FIELDS.index("shoulder_height")] * rate**2 / GRAVITY)
        else:
            amplitude = np.full(len(params), self.sway)
        if self.sway_acceleration is None:
            return amplitude
        speed = params[:, FIELDS.index("speed")]
        return np.minimum(amplitude, self.sway_acceleration / (2 * np.pi * np.maximum(speed, 1e-12)) ** 2)

    def neutral_at(self, params: np.ndarray) -> np.ndarray:
        """Return the neutral foot point's distance ahead of a front hip [m] for policies (P, 6)."""
        params = np.atleast_2d(params)
        return neutral_reach(params) if self.neutral_reach is None else np.full(len(params), self.neutral_reach)

    @property
    def lead(self) -> float:
        """Return the sway's lead [cycles]: `sway_lead`, or where None the one that puts the body's furthest lean
        from the left side midway through the left legs' swings (and from the right midway through the right's)."""
        if self.sway_lead is not None:
            return self.sway_lead
        left = [k for k, leg in enumerate(LEGS) if _SIDE[k] > 0]
        middles = 2 * np.pi * (self.lift_off()[left] + self.swing_fraction / 2)
        centre = np.arctan2(np.sin(middles).sum(), np.cos(middles).sum()) / (2 * np.pi)
        return float((0.25 - centre) % 1.0)

    def commanded_lead(self, params: np.ndarray) -> np.ndarray:
        """Return the commanded sway's lead [cycles] of policies (P, 6): `lead`, plus `sway_lag` times each one's
        cycle rate, so that the lagging torso sways at `lead`."""
        return self.lead + self.sway_lag * np.atleast_2d(params)[:, FIELDS.index("speed")]

    @property
    def swing_fraction(self) -> float:
        """Return the part of a cycle one step of the swing order takes (its leg's swing and then the pause)."""
        return 1.0 / len(self.swing_order)

    def swing_share(self, params: np.ndarray) -> np.ndarray:
        """Return the part of a cycle each leg of policies (P, 6) spends in the air (P,): a step less the pause at
        each one's cycle rate, the pause taking at most half of the step (past that the swing could not keep
        its arc: at 3 Hz a step lasts 83 ms)."""
        speed = np.atleast_2d(params)[:, FIELDS.index("speed")]
        return self.swing_fraction - np.minimum(self.swing_pause * speed, self.swing_fraction / 2)

    @property
    def single_step(self) -> bool:
        """Return whether one leg swings at a time (the thesis's crawl: three feet always down)."""
        return len(self.swing_order) == len(LEGS)

    def step_of(self, leg: str) -> int:
        """Return the index of the step of the swing order in which `leg` swings."""
        return next(k for k, step in enumerate(self.swing_order) if leg in step.split("+"))

    def lift_off(self) -> np.ndarray:
        """Return the phase (4,) at which each leg (LEGS order) lifts off, in cycles."""
        return np.array([self.step_of(leg) for leg in LEGS]) * self.swing_fraction


DESIGN = GaitDesign()  # the crawl this project uses
# The diagonal trot: front-left with back-right, then front-right with back-left, each pair for half a cycle;
# two feet always stand, on a diagonal, so the body needs no sway to stay over its support line.
TROT = GaitDesign(swing_order=("front_left+back_right", "front_right+back_left"))


@dataclass(frozen=True)
class GaitParams:
    """The six gait parameters in thesis order (Table 4.1), SI units; out-of-range values raise ValueError."""

    shoulder_height: float  # hip height above the ground the feet stand on [m]
    speed: float  # gait cycles per second [Hz]
    lift_height: float  # apex of the swing arc above the ground [m]
    fore_step: float  # front feet land this far ahead of their neutral point (rear feet lift off this far behind) [m]
    aft_step: float  # front feet lift off this far behind their neutral point (rear feet land this far ahead) [m]
    leg_width: float  # sideways distance of the feet from the hips [m]

    LOWER: ClassVar[GaitParams]
    UPPER: ClassVar[GaitParams]
    EPSILON: ClassVar[GaitParams]

    def __post_init__(self) -> None:
        for field, low, high in zip(fields(self), _LOWER, _UPPER):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise ValueError(  # noqa: TRY004 - one error type for every bad parameter, as the API promises
                    f"{field.name} must be a number, got {value!r} of type {type(value).__name__}")
            if not (low <= value <= high):  # also rejects NaN
                raise ValueError(f"{field.name} = {value!r} is outside the allowed range [{low}, {high}] "
                                 f"{UNITS[field.name]}")
            object.__setattr__(self, field.name, float(value))

    def __repr__(self) -> str:
        """Show each value at the shortest decimal of its 12 significant digits, so that a policy on a search's
        lattice (the start plus whole epsilons, summed in floating point) shows its decimal values."""
        shown = (f"{field.name}={float(format(getattr(self, field.name), '.12g'))!r}" for field in fields(self))
        return f"{type(self).__name__}({', '.join(shown)})"

    def to_array(self) -> np.ndarray:
        """Return the parameters as a float array of shape (6,), thesis order."""
        return np.array(astuple(self), dtype=float)

    @classmethod
    def from_array(cls, values) -> GaitParams:
        """Return the GaitParams for an array of six values in thesis order."""
        values = np.asarray(values, dtype=float)
        if values.shape != (len(FIELDS),):
            raise ValueError(f"expected {len(FIELDS)} values {FIELDS}, got an array of shape {values.shape}")
        return cls(*values.tolist())

    @classmethod
    def initial(cls) -> GaitParams:
        """Return the hand-tuned starting gait: it steps, walks 10 s under noise without falling, and is slow."""
        return cls(*_INITIAL)


FIELDS = tuple(field.name for field in fields(GaitParams))
# The box encloses the reachable space (quadlearn.simulation.reach; its sampled extent is in our Table 4.1's
# bounds), so inside it the legs' reach and the controls' range are the limits a search meets [m, Hz]. Four bounds
# are limits of their own, with their reasons in BOUND_REASONS.
_LOWER = (0.20, 0.1, 0.02, -0.40, -0.40, 0.0)
_UPPER = (0.95, 3.0, 0.40, 0.40, 0.40, 0.70)
ENCLOSES = "encloses the reachable space: the legs' reach ends it first (or the control range, where it is a limit)"
BOUND_REASONS = {
    ("speed", "lower"): "a ten-second trial holds at least one whole cycle",
    ("speed", "upper"): "a swing then lasts 83 ms, less than the servos' 0.1 s time constant: faster stepping "
                        "would rely on the feed-forward outrunning the servos' lag exactly, as no real servo does",
    ("lift_height", "lower"): "a swing foot lifted less does not clear the ground (trial.AIR_GAP)",
    ("leg_width", "lower"): "a foot inside the line of its hip would swing its leg under the torso"}
_INITIAL = (0.63, 1.0, 0.15, 0.11, 0.09, 0.30)
# Table 4.1, ours: the searches' perturbation sizes (`search.epsilon`), by the thesis's rule, the smallest change per
# parameter that still moves the score measurably, measured at the start by quadlearn.analysis.epsilon_probes
# (notebook 04) with its trials run whole (runs/epsilons/whole; runs/README.md gives the command): shoulder
# height 0.04 m, speed 0.05 Hz, fore step 0.01 m, aft step 0.02 m, leg width 0.08 m; lift height moves the score by
# no measurable amount up to 8 cm, so it takes the 1 cm of the fore step. With the crawl kept
# (runs/epsilons/crawl_kept) the start's trials end where two feet have been up too long, and the spread of
# where that falls hides the steps of every parameter but two.
_EPSILON = (0.04, 0.05, 0.01, 0.01, 0.02, 0.08)
# The same rule's sizes in the uncompensated controller (quadlearn.experiments.config.UNCOMPENSATED: no servo lag
# made up, no pause between swings, no load fed forward), where the searches stepped by them: speed 0.025 Hz, fore
# and aft step 0.01 m, leg width 0.02 m; shoulder and lift height take the 1 cm of the other lengths.
UNCOMPENSATED_EPSILON = (0.01, 0.025, 0.01, 0.01, 0.01, 0.02)


def _unchecked(values) -> GaitParams:
    params = object.__new__(GaitParams)
    for name, value in zip(FIELDS, values):
        object.__setattr__(params, name, float(value))
    return params


GaitParams.LOWER, GaitParams.UPPER, GaitParams.EPSILON = map(_unchecked, (_LOWER, _UPPER, _EPSILON))


def as_array(policies) -> np.ndarray:
    """Return policies (GaitParams, a sequence of them, or an array (..., 6)) as a float array (P, 6)."""
    if isinstance(policies, GaitParams):
        policies = [policies]
    rows = [p.to_array() if isinstance(p, GaitParams) else np.asarray(p, dtype=float) for p in policies]
    array = np.asarray(rows, dtype=float)
    if array.size == 0:
        return array.reshape(0, len(FIELDS))
    if array.ndim == 1:  # one policy given as a flat array
        array = array[None]
    if array.ndim != 2 or array.shape[1] != len(FIELDS):
        raise ValueError(f"a policy has {len(FIELDS)} values {FIELDS}; got an array of shape {array.shape}")
    for row in array:
        GaitParams.from_array(row)  # validates
    return array


def gait_cycles(params: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Return the gait cycles completed (P, T) by policies (P, 6) at times (T,) [s]; times before 0 count as 0."""
    return params[:, FIELDS.index("speed"), None] * np.maximum(times, 0.0)[None, :]


def leg_phase(cycles: np.ndarray, design: GaitDesign) -> np.ndarray:
    """Return each leg's phase (..., 4) in [0, 1): 0 at lift-off, the swing fraction at touch-down."""
    return (np.asarray(cycles)[..., None] - design.lift_off()) % 1.0


def in_swing(cycles: np.ndarray, design: GaitDesign = DESIGN, params: np.ndarray | None = None) -> np.ndarray:
    """Return where each leg is in the air (P, ..., 4) at the gait-cycle positions (P, ...) of policies (P, 6), each
    swinging for its `swing_share` (one policy's positions may also be given as (T,)). A design without a swing
    pause may leave out `params`: its legs swing for the whole of their step."""
    cycles = np.asarray(cycles)
    if params is None:
        if design.swing_pause:
            raise ValueError(f"a design with a swing pause ({design.swing_pause} s) swings each policy for its own "
                             f"share of the cycle: give in_swing the policies (params)")
        return leg_phase(cycles, design) < design.swing_fraction
    return leg_phase(cycles, design) < design.swing_share(params).reshape(-1, *[1] * cycles.ndim)


def _footholds(params: np.ndarray, cycles: np.ndarray, design: GaitDesign, neutral: np.ndarray) -> tuple:
    """Return the toe targets' x, y (without the sway) and z (P, T, 4) in the torso frame."""
    height, _, lift, fore, aft, width = (params[:, i, None, None] for i in range(len(FIELDS)))
    phase = leg_phase(cycles, design)
    touchdown = np.where(_FRONT, fore, aft)
    liftoff = -np.where(_FRONT, aft, fore)
    fraction = design.swing_share(params)[:, None, None]
    swinging = phase < fraction
    swing = phase / fraction
    stance = (phase - fraction) / (1.0 - fraction)
    along = np.where(swinging, liftoff + swing * (touchdown - liftoff), touchdown + stance * (liftoff - touchdown))
    rise = np.where(swinging, 4.0 * lift * swing * (1.0 - swing), 0.0)
    x = HIP_POSITIONS[:, 0] + _FORE * neutral[:, None, None] + along
    y = HIP_POSITIONS[:, 1] + _SIDE * width
    z = TOE_RADIUS - height + rise
    return np.broadcast_arrays(x, y, z)


def _sway_shape(cycles: np.ndarray, lead: np.ndarray | float) -> np.ndarray:
    """Return the sway's offset of the feet per unit amplitude at cycle positions `cycles` (P or 1, T), leading by
    `lead` [cycles] (P,) or one for all."""
    return np.sin(2 * np.pi * (cycles + np.reshape(lead, (-1, 1))))


def foot_targets(params: np.ndarray, cycles: np.ndarray, design: GaitDesign = DESIGN) -> np.ndarray:
    """Return toe-centre targets (P, T, 4, 3) in the torso frame for policies (P, 6) at cycle positions (P or 1, T).

    `cycles` counts gait cycles since the walk began (see `gait_cycles`). The torso is taken to be level with the
    hips `shoulder_height` above the ground.
    """
    cycles = np.atleast_2d(cycles)
    x, y, z = _footholds(params, cycles, design, design.neutral_at(params))
    y = y + design.sway_at(params)[:, None, None] * _sway_shape(cycles, design.commanded_lead(params))[..., None]
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def stability_margins(params: np.ndarray, design: GaitDesign, amplitude: np.ndarray) -> np.ndarray:
    """Return the crawl's static stability margin [m] of policies (P, 6) swaying by `amplitude` (P,): the least
    distance, over BALANCE_PHASES phases of the cycle, from the centre of mass (the torso frame's origin) to an edge
    of the triangle of the three stance feet, negative where it lies outside."""
    d0, slope = _support_edges(params, design)  # (P, K, 3) each
    return (d0 - np.asarray(amplitude, dtype=float)[:, None, None] * slope).min(axis=(1, 2))


def _support_edges(params: np.ndarray, design: GaitDesign) -> tuple[np.ndarray, np.ndarray]:
    """Return per policy, phase and edge of the support triangle the centre of mass's inward distance to the edge
    without sway (P, K, 3), and how much one metre of sway amplitude takes from it there (P, K, 3)."""
    cycles = (np.arange(BALANCE_PHASES) + 0.5) / BALANCE_PHASES
    # The three feet that stand through each step (in a swing pause the fourth stands too: their triangle is the
    # least of the support then).
    stepping = leg_phase(cycles, design) < design.swing_fraction
    x, y, _ = _footholds(params, cycles[None], design, design.neutral_at(params))
    stance = np.array([np.flatnonzero(~row) for row in stepping])  # (K, 3)
    phases = np.arange(BALANCE_PHASES)[:, None]
    corners = np.stack([x[:, phases, stance], y[:, phases, stance]], axis=-1)  # (P, K, 3, 2)
    edge = np.roll(corners, -1, axis=2) - corners
    turning = np.sign(edge[..., 0, 0] * edge[..., 1, 1] - edge[..., 0, 1] * edge[..., 1, 0])[..., None]
    normal = turning[..., None] * np.stack([-edge[..., 1], edge[..., 0]], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)  # inward, whichever way the corners turn
    d0 = -(normal * corners).sum(axis=-1)
    return d0, _sway_shape(cycles[None], design.lead)[..., None] * normal[..., 1]  # the torso's sway, lag made up


def leaning_sway(params: np.ndarray) -> np.ndarray:
    """Return the derived sway amplitude [m] of policies (P, 6): LEAN_SHARE of the way from the hips' centre line
    to the line of the feet, |hip y| + leg_width out."""
    return LEAN_SHARE * (abs(HIP_POSITIONS[0, 1]) + params[:, FIELDS.index("leg_width")])


def neutral_reach(params: np.ndarray, grid: int = 61, halvings: int = 10) -> np.ndarray:
    """Return, per policy (P, 6), the middle of the leg's reachable stride at the stance height and width
    (`_neutral_reach`), remembered per stance (height, width) pair: a search's policies lie on a lattice of few
    stances, and a row's value does not depend on the rest of its batch."""
    params = np.atleast_2d(np.asarray(params, dtype=float))
    stances = np.ascontiguousarray(params[:, [FIELDS.index("shoulder_height"), FIELDS.index("leg_width")]])
    keys = [(row.tobytes(), grid, halvings) for row in stances]

    def compute(missing: list) -> list:
        batch = np.zeros((len(missing), len(FIELDS)))
        batch[:, [FIELDS.index("shoulder_height"), FIELDS.index("leg_width")]] = [np.frombuffer(k[0]) for k in missing]
        return _neutral_reach(batch, grid, halvings).tolist()

    return np.array(remembered(_NEUTRAL, keys, compute, NEUTRAL_CACHE), dtype=float)


NEUTRAL_CACHE = 200_000  # stances `neutral_reach` remembers (then it starts afresh)
_NEUTRAL: dict[tuple[bytes, int, int], float] = {}


def _neutral_reach(params: np.ndarray, grid: int = 61, halvings: int = 10) -> np.ndarray:
    """Return, per policy (P, 6), the middle of the leg's reachable stride at the stance height and width: the
    midpoint of the longest run of foot positions along x (ahead of a front hip, behind a rear one) at the
    policy's shoulder height and leg width that every leg reaches (IK within REACH_TOLERANCE), each end found by
    bisection; NEUTRAL_REACH where no position on the grid is reached."""
    if not len(params):
        return np.zeros(0)
    height, width = params[:, FIELDS.index("shoulder_height")], params[:, FIELDS.index("leg_width")]

    def reached(reach: np.ndarray) -> np.ndarray:  # reach (P, n) -> (P, n) every leg reaches there
        x = HIP_POSITIONS[:, 0] + _FORE * reach[..., None]
        y = np.broadcast_to(HIP_POSITIONS[:, 1] + _SIDE * width[:, None, None], x.shape)
        z = np.broadcast_to((TOE_RADIUS - height)[:, None, None], x.shape)
        return (inverse_kinematics(np.stack([x, y, z], axis=-1)).error <= REACH_TOLERANCE).all(axis=-1)

    line = np.linspace(-0.3, 0.9, grid)
    fine = reached(np.broadcast_to(line, (len(params), grid)))
    runs = np.cumsum(~fine, axis=1)  # points of one run share a count of unreached points before them
    length = np.array([np.bincount(r[f], minlength=grid + 1) if f.any() else np.zeros(grid + 1, int)
                       for r, f in zip(runs, fine)])
    found = fine.any(axis=1)
    run = length.argmax(axis=1)
    first = np.array([np.flatnonzero(f & (r == k))[0] if ok else 0 for r, f, k, ok in zip(runs, fine, run, found)])
    last = first + length[np.arange(len(params)), run] - 1
    ends = []
    for inside_index, step in ((first, -1), (last, 1)):
        inside = line[inside_index]
        outside = line[np.clip(inside_index + step, 0, grid - 1)]
        edge = (inside_index + step < 0) | (inside_index + step >= grid)
        for _ in range(halvings):
            middle = (inside + outside) / 2
            ok = reached(middle[:, None])[:, 0]
            inside, outside = np.where(ok, middle, inside), np.where(ok, outside, middle)
        ends.append(np.where(edge, line[inside_index], inside))
    return np.where(found, (ends[0] + ends[1]) / 2, NEUTRAL_REACH)
