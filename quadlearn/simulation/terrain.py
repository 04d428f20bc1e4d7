"""The ground the robot walks on: flat (the thesis's), smooth random bumps, random blocks (steps of random height
on a square grid) or an obstacle across the path (its chapter 6's rough terrain and obstacles).

Bumps are a MuJoCo height field, as dm_control's escape task uses: white noise from the terrain's seed, smoothed
by a Gaussian of the given spatial scale, scaled so its highest point is `height` above the floor, and blended
to flat inside `start_patch` of the origin, where every trial starts. It is drawn on a 5 cm grid; a coarser
`resolution` samples the same bumps every so many points, which MuJoCo collides faster (fewer triangles under a
toe; benchmarks/rough_ground_throughput.py measures the speed and what it does to a gait's score). The floor plane stays under
it (the field's lowest point lies on it). Blocks are the same kind of field drawn otherwise: squares `scale` on a
side, each a uniform random height up to `height` (random steps, each edge rising over one grid interval). An
obstacle is a box across the whole path, its near face `distance` ahead of the start: a step (a platform `height` high that goes on to the field's end) or a bar (`height` high, `depth` deep).
The terrain is part of the simulator's config, and a trial's ground is fixed by its trial seed as its noise
is: with `variants` > 1 a simulator holds that many bump fields (seeds `seed`, `seed` + 1, ...) and each trial
walks on the one its seed picks. So the deterministic model walks every policy on the same grounds as on the same
noise (PEGASUS), and the nondeterministic model draws a new ground with every trial's fresh seed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import mujoco
import numpy as np
from lxml import etree
from scipy.ndimage import gaussian_filter

from quadlearn.validation import non_negative_int, number, positive_int, setting

HALF_SIZE = 15.0  # [m] the field spans +-15 m around the start: more than ten seconds of walking
DRAWN_RESOLUTION = 0.05  # [m] between the grid points every field is drawn on
_DRAWN_POINTS = round(2 * HALF_SIZE / DRAWN_RESOLUTION) + 1
ROBOT_RADIUS = 1.0  # [m] the feet stand up to about this far from the torso's centre
_NAME = "rough_ground"
_OBSTACLE = "obstacle"


@dataclass(frozen=True)
class Terrain:
    """Flat ground; bumps of a peak `height` [m] and spatial `scale` [m] drawn from `seed`, flat near the start;
    blocks `scale` on a side of random heights up to `height`, likewise; or a step or a bar `height` high across
    the path, `distance` ahead of the start."""

    kind: str = setting("flat", "flat, bumps (a smooth random height field), blocks (random steps: square blocks of "
                                "random heights), step or bar (an obstacle across the path)")
    height: float = setting(0.15, "bumps, blocks: the highest point above the floor; step, bar: the obstacle's height "
                                  "[m]")
    scale: float = setting(0.3, "bumps: the Gaussian smoothing length of the noise, the bumps' size; blocks: a "
                                "block's side [m]")
    seed: int = setting(0, "bumps, blocks: the seed of the noise")
    start_patch: float = setting(1.5, "bumps, blocks: radius of the flat ground around the start [m]")
    distance: float = setting(1.0, "step, bar: from the start (the torso's centre) to the obstacle's near face [m]")
    depth: float = setting(0.05, "bar: its extent along the path [m]")
    variants: int = setting(1, "bumps, blocks: how many fields (seeds seed, seed + 1, ...) the trials' seeds pick "
                               "from")
    resolution: float = setting(DRAWN_RESOLUTION, "bumps, blocks: between the field's grid points [m], a multiple of "
                                                  "5 cm")

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown terrain {self.kind!r}; the terrains are {list(KINDS)}")
        object.__setattr__(self, "height", number("terrain.height", self.height, 0.0, above=True,
                                                  meaning="a positive height [m]"))
        object.__setattr__(self, "scale", number("terrain.scale", self.scale, DRAWN_RESOLUTION,
                                                 meaning=f"a length of at least the grid's {DRAWN_RESOLUTION} m"))
        meaning = (f"a multiple of the drawn grid's {DRAWN_RESOLUTION} m that divides the field's "
                   f"{2 * HALF_SIZE:g} m (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, ...)")
        stride = number("terrain.resolution", self.resolution, DRAWN_RESOLUTION, meaning=meaning) / DRAWN_RESOLUTION
        if abs(stride - round(stride)) > 1e-9 or (_DRAWN_POINTS - 1) % round(stride):
            raise ValueError(f"terrain.resolution must be {meaning}, got {self.resolution!r}")
        object.__setattr__(self, "resolution", round(stride) * DRAWN_RESOLUTION)
        object.__setattr__(self, "start_patch", number(
            "terrain.start_patch", self.start_patch, ROBOT_RADIUS,
            meaning=f"a radius [m] of at least the robot's {ROBOT_RADIUS} m, so that it starts on flat ground"))
        object.__setattr__(self, "seed", non_negative_int("terrain.seed", self.seed))
        object.__setattr__(self, "distance", number(
            "terrain.distance", self.distance, ROBOT_RADIUS, HALF_SIZE - 1.0,
            meaning=f"a distance [m] from the robot's {ROBOT_RADIUS} m clear of the start to 1 m short of the "
                    "field's end"))
        object.__setattr__(self, "depth", number("terrain.depth", self.depth, 0.0, 1.0, above=True,
                                                 meaning="a bar's depth along the path, above 0 and at most 1 m"))
        object.__setattr__(self, "variants", positive_int("terrain.variants", self.variants))
        if self.variants > 1 and not KINDS[self.kind].varies:
            raise ValueError(f"terrain.variants = {self.variants}: only height fields (bumps, blocks) come in variants, "
                             f"not {self.kind!r}")

    def variant(self, k: int) -> Terrain:
        """Return the `k`-th ground of this terrain's variants (one field, seed `seed` + k)."""
        return replace(self, seed=self.seed + k, variants=1)

    def variant_of(self, trial_seeds: np.ndarray) -> np.ndarray:
        """Return the index of the variant each trial seed walks on."""
        return np.asarray(trial_seeds, dtype=np.uint64) % np.uint64(self.variants)

    def ground_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Return the ground's height [m] above the floor at world points (x, y) (any matching shapes):
        the height field interpolated bilinearly, or the obstacle's top over its footprint."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return KINDS[self.kind].ground_height(self, x, y)

    @property
    def far_edge(self) -> float:
        """Return where an obstacle ends along the path [m]: a bar's far face, a step's edge (it goes on)."""
        return KINDS[self.kind].far_edge(self)

    def heights(self) -> np.ndarray:
        """Return the ground's height [m] on the field's grid (rows along y, columns along x), 0 where flat."""
        return _heights(self)

    def _draw_heights(self) -> np.ndarray:
        rough = KINDS[self.kind].draw(self)  # (points, points), its lowest point 0
        axis = np.linspace(-HALF_SIZE, HALF_SIZE, _DRAWN_POINTS)
        radius = np.hypot(*np.meshgrid(axis, axis))
        blend = np.clip((radius - self.start_patch) / self.scale, 0.0, 1.0)  # 0 flat .. 1 rough
        stride = round(self.resolution / DRAWN_RESOLUTION)
        ground = (rough * blend)[::stride, ::stride]
        return ground * (self.height / ground.max())


@lru_cache(maxsize=8)
def _heights(terrain: Terrain) -> np.ndarray:
    """Return a terrain's height field, drawn once per terrain (read-only: it is shared)."""
    heights = terrain._draw_heights()
    heights.flags.writeable = False
    return heights


class _Flat:
    """The floor alone."""

    varies = False
    geoms = ("floor",)

    def ground_height(self, terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.zeros(x.shape)

    def far_edge(self, terrain: Terrain) -> float:
        raise ValueError(f"a {terrain.kind!r} terrain has no obstacle, so no far edge")

    def add_to(self, root: etree._Element, terrain: Terrain) -> None:
        pass

    def fill(self, model: mujoco.MjModel, terrain: Terrain) -> None:
        pass


class _Bumps(_Flat):
    """A height field of smooth random bumps, in variants a trial's seed picks."""

    varies = True
    geoms = ("floor", _NAME)

    def draw(self, terrain: Terrain) -> np.ndarray:
        noise = np.random.default_rng(terrain.seed).standard_normal((_DRAWN_POINTS, _DRAWN_POINTS))
        smooth = gaussian_filter(noise, terrain.scale / DRAWN_RESOLUTION, mode="wrap")
        return smooth - smooth.min()

    def ground_height(self, terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        heights = terrain.heights()
        u = np.clip((x + HALF_SIZE) / terrain.resolution, 0, len(heights) - 1.000001)
        v = np.clip((y + HALF_SIZE) / terrain.resolution, 0, len(heights) - 1.000001)
        i, j = v.astype(int), u.astype(int)
        a, b = v - i, u - j
        return ((1 - a) * (1 - b) * heights[i, j] + (1 - a) * b * heights[i, j + 1]
                + a * (1 - b) * heights[i + 1, j] + a * b * heights[i + 1, j + 1])

    def add_to(self, root: etree._Element, terrain: Terrain) -> None:
        points = round(2 * HALF_SIZE / terrain.resolution) + 1
        floor = root.find("worldbody/geom[@name='floor']")
        etree.SubElement(root.find("asset"), "hfield", {"name": _NAME, "nrow": str(points), "ncol": str(points),
                                                        "size": f"{HALF_SIZE} {HALF_SIZE} {terrain.height} 0.1"})
        etree.SubElement(root.find("worldbody"), "geom", {
            "name": _NAME, "type": "hfield", "hfield": _NAME, "material": floor.get("material", "")})

    def fill(self, model: mujoco.MjModel, terrain: Terrain) -> None:
        field = model.hfield(_NAME)
        start, size = int(model.hfield_adr[field.id]), int(field.nrow[0] * field.ncol[0])
        model.hfield_data[start:start + size] = (terrain.heights() / terrain.height).ravel()


class _Blocks(_Bumps):
    """A height field of square blocks `scale` on a side, each of a height drawn uniformly up to the peak: random
    steps (a block's edge rises over one grid interval)."""

    def draw(self, terrain: Terrain) -> np.ndarray:
        tile = np.floor(np.linspace(0, 2 * HALF_SIZE, _DRAWN_POINTS) / terrain.scale + 1e-9).astype(int)
        heights = np.random.default_rng(terrain.seed).random((tile[-1] + 1, tile[-1] + 1))
        return heights[np.ix_(tile, tile)]


class _Obstacle(_Flat):
    """A box across the path, `distance` ahead: a step goes on to the field's end, a bar is `depth` deep."""

    geoms = ("floor", _OBSTACLE)

    def __init__(self, goes_on: bool):
        self.goes_on = goes_on

    def length(self, terrain: Terrain) -> float:
        return HALF_SIZE - terrain.distance if self.goes_on else terrain.depth

    def ground_height(self, terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        far = terrain.distance + self.length(terrain)
        return np.where((x >= terrain.distance) & (x <= far) & (np.abs(y) <= HALF_SIZE), terrain.height, 0.0)

    def far_edge(self, terrain: Terrain) -> float:
        return terrain.distance + (0.0 if self.goes_on else terrain.depth)

    def add_to(self, root: etree._Element, terrain: Terrain) -> None:
        length = self.length(terrain)
        floor = root.find("worldbody/geom[@name='floor']")
        etree.SubElement(root.find("worldbody"), "geom", {
            "name": _OBSTACLE, "type": "box", "material": floor.get("material", ""),
            "size": f"{length / 2} {HALF_SIZE} {terrain.height / 2}",
            "pos": f"{terrain.distance + length / 2} 0 {terrain.height / 2}"})


# Each kind of terrain, by name: how high its ground is, what it adds to the model, and what the feet walk on.
KINDS = {"flat": _Flat(), "bumps": _Bumps(), "blocks": _Blocks(), "step": _Obstacle(goes_on=True),
         "bar": _Obstacle(goes_on=False)}
FLAT = Terrain()  # the thesis's ground


def add_to(root: etree._Element, terrain: Terrain) -> None:
    """Add the terrain's height field or obstacle to a model's MJCF (nothing for flat ground)."""
    KINDS[terrain.kind].add_to(root, terrain)


def ground_geoms(terrain: Terrain) -> list[str]:
    """Return the names of the geoms the feet walk on."""
    return list(KINDS[terrain.kind].geoms)


def fill(model: mujoco.MjModel, terrain: Terrain) -> None:
    """Write the terrain's heights into a compiled model's height field (nothing without one)."""
    KINDS[terrain.kind].fill(model, terrain)


def roughness(terrain: Terrain, half_width: float = 0.5, length: float = 10.0) -> dict[str, float]:
    """Return how rough a terrain's ground is along the path, over the corridor `half_width` either side of it from
    the start patch's edge `length` metres on: the RMS height about its mean [m], the slope along the path at its
    median, 95th percentile and largest [deg], and the dominant wavelength along the path [m] (where k P(k), the
    share of the height variance per log wavenumber, peaks; NaN on flat ground and obstacles)."""
    step = terrain.resolution
    x = np.arange(terrain.start_patch + terrain.scale, terrain.start_patch + terrain.scale + length, step)
    y = np.arange(-half_width, half_width + step / 2, step)
    heights = terrain.ground_height(*np.meshgrid(x, y))  # (rows along y, columns along x)
    slope = np.degrees(np.arctan(np.abs(np.diff(heights, axis=1)) / step))
    result = {"RMS height [m]": float(np.sqrt(np.mean((heights - heights.mean()) ** 2))),
              "slope, median [deg]": float(np.median(slope)), "slope, 95th percentile [deg]":
              float(np.percentile(slope, 95)), "slope, largest [deg]": float(slope.max())}
    power = (np.abs(np.fft.rfft(heights - heights.mean(axis=1, keepdims=True), axis=1)) ** 2).mean(axis=0)
    wavenumber = np.fft.rfftfreq(len(x), step)
    if not KINDS[terrain.kind].varies or power[1:].max() == 0:
        return result | {"dominant wavelength [m]": float("nan")}
    peak = 1 + int(np.argmax(wavenumber[1:] * power[1:]))
    return result | {"dominant wavelength [m]": float(1 / wavenumber[peak])}
