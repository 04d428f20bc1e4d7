"""The terrain-aware crawl (issue 21): the gait's foot targets planned over a known height map.

The blind crawl (`gait.foot_targets`) puts every foot on flat ground. Given the ground's height map (no perception:
the map is given, as it was to DARPA's LittleDog), this plan walks the gait's nominal path over it: the torso is
taken to go straight ahead from the start at `GaitDesign.planned_speed_share` of the gait's kinematic speed (4/3 of
stride times cycle rate for the crawl), corrected where `Corrections` say how far it really got (the simulator
replans every `GaitDesign.replan_every` seconds). Each foot lands where the blind gait puts it on that path, moved
off a step's face or brink (`edge_shift`), at the height where its toe sphere rests on the ground there
(`resting_height`: the highest contact over its footprint), and stands at that height until it lifts. A swing goes
from one foothold to the next, rising before it moves (`lift_first`), on an arc raised so that it clears the ground
under its path (`plan_steps`). The torso's height, pitch and how far it sits back of its path are those that
fit the blind crawl's stance to the ground under the four feet (`torso_pose`): on a slope or a step the body
pitches and sits back so that the legs stand to it as they stand to a level body on flat ground. Each target is
then put in that pitched torso frame. On flat ground the pose, the heights and the stance are the blind crawl's;
only a swing's timing along its path differs. This module knows nothing of MuJoCo.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from quadlearn.simulation.gait import _FORE, _FRONT, _SIDE, FIELDS, GaitDesign, _footholds, _sway_shape
from quadlearn.simulation.kinematics import HIP_POSITIONS, TOE_RADIUS
from quadlearn.simulation.terrain import Terrain

# Where a toe's footprint is sampled: rings at these shares of its radius, with this many points each.
FOOTPRINT_RINGS = ((0.0, 1), (0.5, 8), (0.85, 12), (1.0, 16))
_FOOTPRINT = np.concatenate([share * np.stack([np.cos(a), np.sin(a)], axis=-1) for share, count in FOOTPRINT_RINGS[1:]
                             for a in [2 * np.pi * np.arange(count) / count]])  # (K, 2) on a unit disc, its centre out
SWING_SAMPLES = 15  # points along each swing's path where the ground is looked up for its clearance
# A foothold is moved off an edge: a rise of the ground (a step's face) within EDGE_CLEARANCE of its toe's side,
# or a drop (a brink) within BRINK_MARGIN of its centre, either more than EDGE_RISE from the ground under the centre.
EDGE_CLEARANCE = 0.02  # [m]
BRINK_MARGIN = 0.03  # [m]
EDGE_RISE = 0.03  # [m]: a slope of 17 degrees over the 10 cm from the toe's centre to its clearance


def resting_height(ground: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return the height [m] of a toe sphere's centre resting on `ground` at world points (x, y): the highest of
    ground + sqrt(r^2 - d^2) over its footprint's samples (TOE_RADIUS above flat ground)."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    disc = np.concatenate([[[0.0, 0.0]], _FOOTPRINT]) * TOE_RADIUS  # (K, 2), the centre first
    lift = np.sqrt(np.maximum(TOE_RADIUS**2 - (disc**2).sum(axis=1), 0.0))
    return (ground.ground_height(x[..., None] + disc[:, 0], y[..., None] + disc[:, 1]) + lift).max(axis=-1)


def _per_ground(grounds: Sequence[Terrain], function, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return function(ground, x[p], y[p]) for each policy p's ground, looked up once per distinct ground."""
    result = np.empty(np.broadcast_shapes(x.shape, y.shape))
    x, y = np.broadcast_to(x, result.shape), np.broadcast_to(y, result.shape)
    for ground in set(grounds):
        mine = np.array([g == ground for g in grounds])
        result[mine] = function(ground, x[mine], y[mine])
    return result


def lift_first(s: np.ndarray) -> np.ndarray:
    """Return how far along its path (0 to 1) a terrain-aware swing's toe is at swing phase `s` (0 to 1): slow at
    either end (smoothstep), so that the toe rises before it moves toward a step and lands before it slides."""
    return s * s * (3.0 - 2.0 * s)


@dataclass(frozen=True)
class Corrections:
    """What the torso's measured pose tells a terrain-aware plan at each replanning time: a step that lands at or
    after times[k] (the last such k) is planned with the torso ahead[:, k] further along than the nominal path
    says, and its swing's arc raised by sag[:, k]."""

    times: np.ndarray  # (K,) [s] since the walk began
    ahead: np.ndarray  # (P, K) [m] the torso's measured x less the nominal path's
    sag: np.ndarray  # (P, K) [m] how far the stance toes sit above their targets in the torso frame: the body's
    # sag under its weight, which lowers a swinging toe by as much in the world (0 where they sit below)


@dataclass(frozen=True)
class Steps:
    """Each step of each leg (P, 4, M) of a terrain-aware plan: where it lands, how high, and its swing's arc."""

    first: int  # the number of the first step held (the one the earliest swing asked for lifts off from)
    nominal_x: np.ndarray  # the world x where the blind gait's foot lands on the planned path [m]
    x: np.ndarray  # the foothold's world x, moved off edges (edge_shift) [m]
    rest: np.ndarray  # the toe centre's height resting there [m]
    arc: np.ndarray  # the height of the swing's arc that lands there, above the line from the previous foothold [m]


def _previous(values: np.ndarray) -> np.ndarray:
    """Return, along the last axis of per-step values, each step's previous step's (the first held step's own)."""
    return np.concatenate([values[..., :1], values[..., :-1]], axis=-1)


def plan_steps(params: np.ndarray, design: GaitDesign, grounds: Sequence[Terrain], numbers: np.ndarray,
               corrections: Corrections | None = None) -> Steps:
    """Return the steps `numbers` (M,) (0: each leg's first lift-off; -1 the foothold it stands on at the start) of
    policies (P, 6) on their grounds, replanned by `corrections` where given."""
    _, speed, lift, fore, aft, width = params.T
    neutral = design.neutral_at(params)
    landing = numbers[None, None, :] + design.lift_off()[None, :, None] + design.swing_share(params)[:, None, None]
    # (the touch-down cycles)
    ahead = (planned_speed(params, design) / speed)[:, None, None] * np.maximum(landing, 0)  # the torso's x then
    raised = 0.0
    if corrections is not None and len(corrections.times):
        latest = np.searchsorted(corrections.times, np.maximum(landing, 0) / speed[:, None, None], side="right") - 1
        latest = np.broadcast_to(latest, ahead.shape).reshape(len(params), -1)
        known = lambda values: np.where(latest >= 0, np.take_along_axis(  # nothing before the first correction
            values, np.maximum(latest, 0), axis=1), 0.0).reshape(ahead.shape)
        ahead, raised = ahead + known(corrections.ahead), np.maximum(known(corrections.sag), 0.0)
    start_x = _footholds(params, np.zeros((len(params), 1)), design, neutral)[0][:, 0, :, None]  # (P, 4, 1)
    touchdown = np.where(_FRONT, fore[:, None], aft[:, None])[..., None]
    nominal_x = np.where(landing >= 0, ahead + (HIP_POSITIONS[:, 0] + _FORE * neutral[:, None])[..., None]
                         + touchdown, start_x)
    foot_y = (HIP_POSITIONS[:, 1] + _SIDE * width[:, None])[..., None]
    foot_x = nominal_x + np.where(landing >= 0, _per_ground(grounds, edge_shift, nominal_x, foot_y), 0.0)
    rest = _per_ground(grounds, resting_height, foot_x, foot_y)
    # A swing's arc (a parabola over the line between its two footholds) is the blind gait's lift_height, or, where
    # the ground under its path comes above that line, EDGE_RISE higher than the lowest arc that touches it if that
    # is higher; either way raised by the body's measured sag.
    along = np.arange(1, SWING_SAMPLES + 1) / (SWING_SAMPLES + 1)
    previous_x = _previous(foot_x)
    path = _per_ground(grounds, resting_height, previous_x[..., None] + lift_first(along)
                       * (foot_x - previous_x)[..., None], foot_y[..., None])  # (P, 4, M, K)
    line = _previous(rest)[..., None] + along * (rest - _previous(rest))[..., None]
    touching = (np.maximum(path - line, 0.0) / (4.0 * along * (1.0 - along))).max(axis=-1)
    clearing = np.where(touching > 0.0, touching + EDGE_RISE, 0.0)
    return Steps(int(numbers[0]), nominal_x, foot_x, rest, np.maximum(lift[:, None, None], clearing) + raised)


@dataclass(frozen=True)
class WorldPlan:
    """A terrain-aware plan at its samples (P, T, ...), in the world frame along the path."""

    x: np.ndarray  # (P, T, 4) the toes' x in the level torso frame of the path's torso [m]
    y: np.ndarray  # (P, T, 4) the toes' y in the torso frame, the sway included [m]
    foot_x: np.ndarray  # (P, T, 4) the toes' world x [m]
    toe_z: np.ndarray  # (P, T, 4) the toe centres' world height [m]
    torso_z: np.ndarray  # (P, T) the torso's world height [m]
    pitch: np.ndarray  # (P, T) the torso's pitch [rad], nose up positive
    torso_shift: np.ndarray  # (P, T) how far the torso sits ahead of its path [m] (negative: back; torso_pose)
    swinging: np.ndarray  # (P, T, 4)


def world_plan(params: np.ndarray, cycles: np.ndarray, design: GaitDesign, grounds: Sequence[Terrain],
               corrections: Corrections | None = None) -> WorldPlan:
    """Return the terrain-aware plan of policies (P, 6) at cycle positions (P or 1, T), each policy on its own
    ground (`grounds`, one per policy), replanned by `corrections` where given."""
    params = np.atleast_2d(params)
    cycles = np.broadcast_to(np.atleast_2d(cycles), (len(params), np.shape(np.atleast_2d(cycles))[1]))
    if len(grounds) != len(params):
        raise ValueError(f"one ground per policy: got {len(grounds)} grounds for {len(params)} policies")
    x, y, _ = _footholds(params, cycles, design, design.neutral_at(params))  # the blind gait's, level torso frame
    height, _, _, fore, aft, _ = params.T
    fraction, lift_off = design.swing_share(params)[:, None, None], design.lift_off()
    numbers = np.floor(cycles[..., None] - lift_off).astype(int)  # each leg's step: lift-offs so far - 1
    steps = plan_steps(params, design, grounds, np.arange(int(numbers.min()) - 1, int(numbers.max()) + 1),
                       corrections)
    index = np.moveaxis(numbers - steps.first, 1, 2)  # (P, 4, T) into the steps held
    take = lambda values: np.take_along_axis(np.broadcast_to(values, steps.x.shape), index, axis=2).transpose(0, 2, 1)
    phase = (cycles[..., None] - lift_off) % 1.0
    swinging = phase < fraction
    s = np.where(swinging, phase / fraction, 1.0)
    u = lift_first(s)
    stride = (np.where(_FRONT, fore[:, None], aft[:, None]) + np.where(_FRONT, aft[:, None], fore[:, None]))[:, None]
    shift = steps.x - steps.nominal_x
    x = x + np.where(swinging, (u - s) * stride, 0.0) + (1.0 - u) * take(_previous(shift)) + u * take(shift)
    ground_line = take(_previous(steps.rest)) + s * (take(steps.rest) - take(_previous(steps.rest)))
    torso_z, pitch, torso_shift = torso_pose(x, height, ground_line)
    sway = design.sway_at(params)[:, None, None] * _sway_shape(cycles, design.commanded_lead(params))[..., None]
    foot_x = take(_previous(steps.x)) + u * (take(steps.x) - take(_previous(steps.x)))
    toe_z = ground_line + np.where(swinging, 4.0 * take(steps.arc) * s * (1.0 - s), 0.0)
    return WorldPlan(x=x, y=y + sway, foot_x=foot_x, toe_z=toe_z, torso_z=torso_z, pitch=pitch,
                     torso_shift=torso_shift, swinging=swinging)


def torso_pose(x: np.ndarray, height: np.ndarray, ground: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the torso's world height, pitch [rad] and shift along its path [m] (each (P, T)) that best fit the
    blind crawl's stance to the ground: the least-squares rigid motion in the sagittal plane (Procrustes) that
    carries each toe's blind target on flat ground (its x in the level torso frame `x` (P, T, 4), its height
    TOE_RADIUS - `height` (P,) below the torso) onto the toe's resting point on the ground under it (the same x
    on the path, the resting height `ground` (P, T, 4)). Flat ground gives the blind pose: level, `height` up, no
    shift."""
    below = (TOE_RADIUS - height)[:, None]  # every blind stance toe's height in the torso frame
    centred = x - x.mean(axis=-1, keepdims=True)
    pitch = np.arctan2((centred * (ground - ground.mean(axis=-1, keepdims=True))).sum(axis=-1),
                       (centred**2).sum(axis=-1))
    middle = x.mean(axis=-1)
    torso_z = ground.mean(axis=-1) - np.sin(pitch) * middle - np.cos(pitch) * below
    shift = middle * (1.0 - np.cos(pitch)) + np.sin(pitch) * below
    return torso_z, pitch, shift


def terrain_foot_targets(params: np.ndarray, cycles: np.ndarray, design: GaitDesign, grounds: Sequence[Terrain],
                         corrections: Corrections | None = None) -> np.ndarray:
    """Return the terrain-aware toe-centre targets (P, T, 4, 3) in the torso frame (`world_plan`, pitched)."""
    return torso_frame_targets(world_plan(params, cycles, design, grounds, corrections))


def torso_frame_targets(plan: WorldPlan) -> np.ndarray:
    """Return a terrain-aware plan's toe-centre targets (P, T, 4, 3) in its pitched torso's frame."""
    dx = plan.x - plan.torso_shift[..., None]
    dz = plan.toe_z - plan.torso_z[..., None]
    pitch = plan.pitch[..., None]
    return np.stack([dx * np.cos(pitch) + dz * np.sin(pitch), plan.y, dz * np.cos(pitch) - dx * np.sin(pitch)],
                    axis=-1)


def _clear_of_edges(ground: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return where a toe standing at world points (x, y) (1-D) is clear of edges: no ground within TOE_RADIUS +
    EDGE_CLEARANCE rises, and none within BRINK_MARGIN falls, more than EDGE_RISE from the ground under its centre."""
    under = ground.ground_height(x, y)[:, None]
    clear = np.ones(len(x), dtype=bool)
    for radius, sign in ((TOE_RADIUS + EDGE_CLEARANCE, 1.0), (BRINK_MARGIN, -1.0)):
        near = ground.ground_height(x[:, None] + radius * _FOOTPRINT[:, 0], y[:, None] + radius * _FOOTPRINT[:, 1])
        clear &= (sign * (near - under) <= EDGE_RISE).all(axis=1)
    return clear


def edge_shift(ground: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Return how far [m] to move footholds at world points (x, y) along the path so that the toe stands clear of
    edges (`_clear_of_edges`): to the nearest such point, in steps of 1 cm either way (back first), up to
    TOE_RADIUS + EDGE_CLEARANCE + BRINK_MARGIN; 0 where it already is clear or no such point is."""
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    shift = np.zeros(x.size)
    left = np.arange(x.size)  # the footholds not yet clear
    for distance in np.arange(0.0, TOE_RADIUS + EDGE_CLEARANCE + BRINK_MARGIN + 1e-9, 0.01):
        for move in ((0.0,) if distance == 0 else (-distance, distance)):
            clear = _clear_of_edges(ground, x.flat[left] + move, y.flat[left])
            shift[left[clear]] = move
            left = left[~clear]
        if not len(left):
            break
    shift[left] = 0.0
    return shift.reshape(x.shape)


def planned_speed(params: np.ndarray, design: GaitDesign) -> np.ndarray:
    """Return the torso speed [m/s] the terrain-aware plan assumes for policies (P, 6): `planned_speed_share` of the
    kinematic speed, stride x cycle rate / (1 - swing share)."""
    stride = params[:, FIELDS.index("fore_step")] + params[:, FIELDS.index("aft_step")]
    return design.planned_speed_share * stride * params[:, FIELDS.index("speed")] / (1.0 - design.swing_share(params))
