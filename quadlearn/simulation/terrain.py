"""The ground the robot walks on: flat (the thesis's), or smooth random bumps (its chapter 6's rough terrain).

Bumps are a MuJoCo height field, as dm_control's escape task uses: white noise from the terrain's seed, smoothed
by a Gaussian of the given spatial scale, scaled so its highest point is `height` above the floor, and blended
to flat inside `start_patch` of the origin, where every trial starts. The floor plane stays under it (the field's
lowest point lies on it). The terrain is part of the simulator's config, so a deterministic model walks every
policy on the same ground as on the same noise (PEGASUS).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from lxml import etree
from scipy.ndimage import gaussian_filter

from quadlearn.validation import number

TERRAIN_KINDS = ("flat", "bumps")
HALF_SIZE = 15.0  # [m] the field spans +-15 m around the start: more than ten seconds of walking
RESOLUTION = 0.05  # [m] between the field's grid points
ROBOT_RADIUS = 1.0  # [m] the feet stand up to about this far from the torso's centre
_NAME = "rough_ground"


@dataclass(frozen=True)
class Terrain:
    """Flat ground, or bumps of a peak `height` [m] and spatial `scale` [m] drawn from `seed`, flat near the start."""

    kind: str = "flat"  # flat, or bumps (a smooth random height field)
    height: float = 0.15  # bumps: the highest point above the floor [m]
    scale: float = 0.3  # bumps: the Gaussian smoothing length of the noise, the bumps' size [m]
    seed: int = 0  # bumps: the seed of the noise
    start_patch: float = 1.5  # bumps: radius of the flat ground around the start [m]

    def __post_init__(self) -> None:
        if self.kind not in TERRAIN_KINDS:
            raise ValueError(f"unknown terrain {self.kind!r}; the terrains are {list(TERRAIN_KINDS)}")
        object.__setattr__(self, "height", number("terrain.height", self.height, 0.0, above=True,
                                                  meaning="a positive height [m]"))
        object.__setattr__(self, "scale", number("terrain.scale", self.scale, RESOLUTION,
                                                 meaning=f"a length of at least the grid's {RESOLUTION} m"))
        object.__setattr__(self, "start_patch", number(
            "terrain.start_patch", self.start_patch, ROBOT_RADIUS,
            meaning=f"a radius [m] of at least the robot's {ROBOT_RADIUS} m, so that it starts on flat ground"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"terrain.seed must be a non-negative integer, got {self.seed!r}")

    def heights(self) -> np.ndarray:
        """Return the ground's height [m] on the field's grid (rows along y, columns along x), 0 where flat."""
        points = round(2 * HALF_SIZE / RESOLUTION) + 1
        noise = np.random.default_rng(self.seed).standard_normal((points, points))
        smooth = gaussian_filter(noise, self.scale / RESOLUTION, mode="wrap")
        smooth -= smooth.min()
        axis = np.linspace(-HALF_SIZE, HALF_SIZE, points)
        radius = np.hypot(*np.meshgrid(axis, axis))
        blend = np.clip((radius - self.start_patch) / max(self.scale, RESOLUTION), 0.0, 1.0)  # 0 flat .. 1 rough
        ground = smooth * blend
        return ground * (self.height / ground.max())


FLAT = Terrain()  # the thesis's ground


def add_to(root: etree._Element, terrain: Terrain) -> None:
    """Add the terrain's height field to a model's MJCF (nothing for flat ground)."""
    if terrain.kind == "flat":
        return
    points = round(2 * HALF_SIZE / RESOLUTION) + 1
    asset = root.find("asset")
    etree.SubElement(asset, "hfield", {"name": _NAME, "nrow": str(points), "ncol": str(points),
                                       "size": f"{HALF_SIZE} {HALF_SIZE} {terrain.height} 0.1"})
    floor = root.find("worldbody/geom[@name='floor']")
    etree.SubElement(root.find("worldbody"), "geom", {
        "name": _NAME, "type": "hfield", "hfield": _NAME, "material": floor.get("material", "")})


def ground_geoms(terrain: Terrain) -> list[str]:
    """Return the names of the geoms the feet walk on."""
    return ["floor"] if terrain.kind == "flat" else ["floor", _NAME]


def fill(model: mujoco.MjModel, terrain: Terrain) -> None:
    """Write the terrain's heights into a compiled model's height field (nothing for flat ground)."""
    if terrain.kind == "flat":
        return
    field = model.hfield(_NAME)
    start, size = int(model.hfield_adr[field.id]), int(field.nrow[0] * field.ncol[0])
    model.hfield_data[start:start + size] = (terrain.heights() / terrain.height).ravel()
