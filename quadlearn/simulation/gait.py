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
feet off the ground (notebook 04). The order and the sway are the gait's fixed design (`GaitDesign`, part of the
simulator's config), not searched parameters.
The ideal ground speed is (fore_step + aft_step) * speed / (1 - swing fraction): 4/3 of stride times cycle rate
for the crawl, twice it for the trot. This module knows nothing of MuJoCo.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, fields
from typing import ClassVar

import numpy as np

from quadlearn.simulation.kinematics import HIP_POSITIONS, LEGS, TOE_RADIUS
from quadlearn.validation import number, setting

CYCLE_SAMPLES = 240  # samples per gait cycle (IK, plots); a multiple of 8 so every phase event lies on a sample
# The neutral foot point sits this far ahead of a front hip (behind a rear hip) [m] and `leg_width` to its side:
# about where the splayed legs reach the ground at rest.
NEUTRAL_REACH = 0.3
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
    sway: float = setting(
        0.15, "sideways sway of the body, sinusoidal at the cycle rate, away from the swinging side [m]")
    sway_lead: float = setting(
        0.125, "the sway leads the steps by this part of a cycle (each foot lifts at the same lean)")
    # Above this commanded sideways acceleration the sway rocks stance feet off the ground (a crawl keeps three
    # down), so the amplitude at cycle rate f is min(sway, sway_acceleration / (2 pi f)^2).
    sway_acceleration: float | None = setting(
        5.0, "cap on the sway's commanded sideways acceleration [m/s^2] (None: no cap)")

    def __post_init__(self) -> None:
        order = tuple(self.swing_order)
        if not all(isinstance(step, str) for step in order) \
                or sorted(leg for step in order for leg in step.split("+")) != sorted(LEGS):
            raise ValueError(f"swing_order must name each of {list(LEGS)} once (legs that swing together joined "
                             f"by '+'), got {list(order)}")
        object.__setattr__(self, "swing_order", order)
        object.__setattr__(self, "sway", number("sway", self.sway, 0.0, meaning="a non-negative distance [m]"))
        object.__setattr__(self, "sway_lead", number("sway_lead", self.sway_lead, meaning="a finite number"))
        if self.sway_acceleration is not None:
            object.__setattr__(self, "sway_acceleration", number(
                "sway_acceleration", self.sway_acceleration, 0.0, above=True,
                meaning="a positive number [m/s^2] or None (no cap)"))

    def sway_at(self, speed: np.ndarray) -> np.ndarray:
        """Return the sway amplitude [m] at cycle rates `speed` [Hz]: `sway`, capped by `sway_acceleration`."""
        speed = np.asarray(speed, dtype=float)
        if self.sway_acceleration is None:
            return np.full(speed.shape, self.sway)
        return np.minimum(self.sway, self.sway_acceleration / (2 * np.pi * np.maximum(speed, 1e-12)) ** 2)

    @property
    def swing_fraction(self) -> float:
        """Return the part of a cycle each leg spends in the air: one step of the swing order."""
        return 1.0 / len(self.swing_order)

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
TROT = GaitDesign(swing_order=("front_left+back_right", "front_right+back_left"), sway=0.0)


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
ENCLOSES = "encloses the reachable space: the legs' reach or the control range ends it first"
BOUND_REASONS = {
    ("speed", "lower"): "a ten-second trial holds at least one whole cycle",
    ("speed", "upper"): "a swing then lasts 83 ms, less than the servos' 0.1 s time constant: faster stepping "
                        "would rely on the feed-forward outrunning the servos' lag exactly, as no real servo does",
    ("lift_height", "lower"): "a swing foot lifted less does not clear the ground (trial.AIR_GAP)",
    ("leg_width", "lower"): "a foot inside the line of its hip would swing its leg under the torso"}
_INITIAL = (0.63, 1.0, 0.15, 0.11, 0.09, 0.30)
# Table 4.1, ours: the smallest change per parameter that still moves the score measurably at the start, measured
# by quadlearn.studies.epsilon_probes.measure_epsilons in notebook 04 (speed 0.025 Hz, fore and aft step 0.01 m, leg width
# 0.02 m). Shoulder height moves the score by no measurable amount up to 8 cm and lift height only at 8 cm, so
# those two take the 1 cm of the other lengths rather than a step as large as half their range.
_EPSILON = (0.01, 0.025, 0.01, 0.01, 0.01, 0.02)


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


def _leg_phase(cycles: np.ndarray, design: GaitDesign) -> np.ndarray:
    """Return each leg's phase (..., 4) in [0, 1): 0 at lift-off, the swing fraction at touch-down."""
    return (np.asarray(cycles)[..., None] - design.lift_off()) % 1.0


def in_swing(cycles: np.ndarray, design: GaitDesign = DESIGN) -> np.ndarray:
    """Return where each leg is in the air (..., 4) at gait-cycle positions `cycles` (...)."""
    return _leg_phase(cycles, design) < design.swing_fraction


def foot_targets(params: np.ndarray, cycles: np.ndarray, design: GaitDesign = DESIGN) -> np.ndarray:
    """Return toe-centre targets (P, T, 4, 3) in the torso frame for policies (P, 6) at cycle positions (P or 1, T).

    `cycles` counts gait cycles since the walk began (see `gait_cycles`). The torso is taken to be level with the
    hips `shoulder_height` above the ground.
    """
    height, _, lift, fore, aft, width = (params[:, i, None, None] for i in range(len(FIELDS)))
    cycles = np.atleast_2d(cycles)
    phase = _leg_phase(cycles, design)
    touchdown = np.where(_FRONT, fore, aft)
    liftoff = -np.where(_FRONT, aft, fore)
    fraction = design.swing_fraction
    swinging = phase < fraction
    swing = phase / fraction
    stance = (phase - fraction) / (1.0 - fraction)
    along = np.where(swinging, liftoff + swing * (touchdown - liftoff), touchdown + stance * (liftoff - touchdown))
    rise = np.where(swinging, 4.0 * lift * swing * (1.0 - swing), 0.0)
    x = HIP_POSITIONS[:, 0] + _FORE * NEUTRAL_REACH + along
    sway = design.sway_at(params[:, FIELDS.index("speed")])[:, None, None]
    y = HIP_POSITIONS[:, 1] + _SIDE * width + sway * np.sin(2 * np.pi * (cycles[..., None] + design.sway_lead))
    z = TOE_RADIUS - height + rise
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)
