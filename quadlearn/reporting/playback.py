"""Watching gaits in 3D: the quadruped as a meshcat scene, recorded trials as meshcat animations.

`scene_geometries` turns every geom of the MuJoCo model into meshcat shapes (meshcat has no capsule: a capsule is
a cylinder with a sphere at each end; the ellipsoid is meshcat's scaled sphere; the floor plane a thin box; a
height field of rough ground a triangle mesh of its heights near the path, every other grid point),
coloured from the model. `animate` builds one animation of one or more recorded trials, played at real time,
each gait beside the last. `show` opens it in a notebook (the meshcat server listens on 127.0.0.1 only), and
`export_html` writes one self-contained page (three.js is inlined) that works offline. A page is the same bytes on
every machine: its scene elements are numbered instead of meshcat's time-based ids, and its poses are rounded to
POSE_DECIMALS, far below what a view shows and far above the last bits in which CPUs differ.
"""

from __future__ import annotations

import contextlib
import hashlib
import html
import io
import shutil
import subprocess
import tempfile
import uuid
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as g
import meshcat.transformations as tf
import mujoco
import numpy as np
import PIL.Image
import PIL.PngImagePlugin
from IPython.display import HTML
from meshcat.animation import Animation, AnimationClip, AnimationTrack

from quadlearn.provenance import ROOT
from quadlearn.simulation import robot
from quadlearn.simulation.trial import Recording

FRAME_RATE = 25  # animation frames per second of simulated time
SPACING = 2.5  # sideways distance between gaits shown together [m]
FLOOR_HALF_SIZE = 12.0  # the floor drawn [m] (the model's plane is infinite)
FLOOR_THICKNESS = 0.01
FIELD_HALF_SIZE = 6.0  # the part of a height field drawn [m]: around the start, beyond a ten-second walk
FIELD_SPACING = 0.1  # [m] between the drawn points of a height field (at most its own grid's)
PAGE_DIGEST = "quadlearn page sha256"  # a screenshot's text chunk: the digest of the page, time and size it shows
POSE_DECIMALS = 5  # an animation's positions [m] and quaternions, rounded (0.01 mm)
_Y_TO_Z = tf.rotation_matrix(np.pi / 2, [1, 0, 0])  # meshcat cylinders run along y, MuJoCo's along z


@dataclass(frozen=True)
class Gait:
    """One recorded trial to show: a label (the page prints it) and the recording of that trial."""

    label: str
    recording: Recording
    index: int = 0  # which trial of the recording


def _colour(model: mujoco.MjModel, geom: int) -> tuple[int, float]:
    material = model.geom_matid[geom]
    rgba = model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom]
    red, green, blue = (np.clip(rgba[:3], 0, 1) * 255).astype(int)
    return (int(red) << 16) | (int(green) << 8) | int(blue), float(rgba[3])


def height_field_mesh(model: mujoco.MjModel, geom: int) -> g.TriangularMeshGeometry:
    """Return a height-field geom's ground within FIELD_HALF_SIZE of its centre as a triangle mesh."""
    field = model.geom_dataid[geom]
    rows, columns = int(model.hfield_nrow[field]), int(model.hfield_ncol[field])
    start = int(model.hfield_adr[field])
    size = model.hfield_size[field]  # x and y half-sizes, the top's elevation, the base's depth
    heights = model.hfield_data[start:start + rows * columns].reshape(rows, columns) * size[2]
    x, y = np.linspace(-size[0], size[0], columns), np.linspace(-size[1], size[1], rows)
    stride = max(1, round(FIELD_SPACING / (x[1] - x[0])))
    keep_x = np.flatnonzero(np.abs(x) <= FIELD_HALF_SIZE)[::stride]
    keep_y = np.flatnonzero(np.abs(y) <= FIELD_HALF_SIZE)[::stride]
    grid_x, grid_y = np.meshgrid(x[keep_x], y[keep_y])
    vertices = np.stack([grid_x, grid_y, heights[np.ix_(keep_y, keep_x)]], axis=-1).reshape(-1, 3)
    n = len(keep_x)
    corner = (np.arange(len(keep_y) - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
    faces = np.concatenate([np.stack([corner, corner + 1, corner + n + 1], axis=1),
                            np.stack([corner, corner + n + 1, corner + n], axis=1)])
    return g.TriangularMeshGeometry(vertices, faces)


def scene_geometries(model: mujoco.MjModel) -> list[tuple[str, list[tuple[g.Geometry, np.ndarray]]]]:
    """Return, for every geom of the model, its node name and its meshcat shapes with their local transforms."""
    nodes = []
    for geom in range(model.ngeom):
        size, kind = model.geom_size[geom], model.geom_type[geom]
        if kind == mujoco.mjtGeom.mjGEOM_PLANE:  # under a height field, drawn lower so the field's flat parts show
            top = -FLOOR_THICKNESS if model.nhfield else 0.0
            shapes = [(g.Box([2 * FLOOR_HALF_SIZE, 2 * FLOOR_HALF_SIZE, FLOOR_THICKNESS]),
                       tf.translation_matrix([0, 0, top - FLOOR_THICKNESS / 2]))]
        elif kind == mujoco.mjtGeom.mjGEOM_HFIELD:
            shapes = [(height_field_mesh(model, geom), np.eye(4))]
        elif kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            shapes = [(g.Sphere(size[0]), np.eye(4))]
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            shapes = [(g.Ellipsoid(size[:3]), np.eye(4))]
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            shapes = [(g.Box(2 * size[:3]), np.eye(4))]
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            shapes = [(g.Cylinder(2 * size[1], size[0]), _Y_TO_Z)]
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            shapes = [(g.Cylinder(2 * size[1], size[0]), _Y_TO_Z),
                      (g.Sphere(size[0]), tf.translation_matrix([0, 0, size[1]])),
                      (g.Sphere(size[0]), tf.translation_matrix([0, 0, -size[1]]))]
        else:
            raise ValueError(f"geom {geom} has type {kind}, which the playback does not draw")
        name = model.geom(geom).name or f"geom{geom}"
        nodes.append((f"{geom:02d}_{name}", shapes))
    return nodes


def geom_poses(model: mujoco.MjModel, recording: Recording, index: int = 0,
               frame_rate: float = FRAME_RATE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return frame times (F,), geom positions (F, ngeom, 3) and quaternions (F, ngeom, 4; x, y, z, w)."""
    step = max(1, round(1.0 / (frame_rate * (recording.time[1] - recording.time[0]))))
    frames = np.arange(0, len(recording.time), step)
    data = mujoco.MjData(model)
    positions = np.zeros((len(frames), model.ngeom, 3))
    quaternions = np.zeros((len(frames), model.ngeom, 4))
    wxyz = np.zeros(4)
    for f, k in enumerate(frames):
        robot.set_pose(model, data, recording.torso_position[index, k], recording.torso_quaternion[index, k],
                       recording.joint_angles[index, k])
        positions[f] = data.geom_xpos
        for geom in range(model.ngeom):
            mujoco.mju_mat2Quat(wxyz, data.geom_xmat[geom])
            quaternions[f, geom] = wxyz[[1, 2, 3, 0]]
    return recording.time[frames], positions.round(POSE_DECIMALS), quaternions.round(POSE_DECIMALS)


def animate(vis: meshcat.Visualizer, model: mujoco.MjModel, gaits: list[Gait], frame_rate: float = FRAME_RATE) -> None:
    """Put every gait's robot into the scene, each SPACING beside the last, and play their trials at real time."""
    nodes = scene_geometries(model)
    numbered = (str(uuid.UUID(int=k)) for k in range(1, 2**32))  # the scene's ids, the same on every run
    animation = Animation(default_framerate=frame_rate)
    for k, gait in enumerate(gaits):
        root = vis[f"gait{k}"]
        root.set_transform(tf.translation_matrix([0.0, -k * SPACING, 0.0]))
        times, positions, quaternions = geom_poses(model, gait.recording, gait.index, frame_rate)
        frames = np.round(times * frame_rate).tolist()
        for geom, (name, shapes) in enumerate(nodes):
            colour, opacity = _colour(model, geom)
            material = g.MeshLambertMaterial(color=colour, opacity=opacity, transparent=opacity < 1)
            node = root[name]
            material.uuid = next(numbered)
            for s, (shape, local) in enumerate(shapes):
                mesh = g.Mesh(shape, material)
                shape.uuid, mesh.uuid = next(numbered), next(numbered)
                node[f"shape{s}"].set_object(mesh)
                node[f"shape{s}"].set_transform(local)
            if model.geom_bodyid[geom] == 0:  # world geoms (the floor) do not move
                continue
            clip = AnimationClip(fps=frame_rate, tracks={
                "position": AnimationTrack("position", "vector3", frames, positions[:, geom].tolist()),
                "quaternion": AnimationTrack("quaternion", "quaternion", frames, quaternions[:, geom].tolist())})
            animation.clips[node.path] = clip
    vis["/Axes"].set_property("visible", False)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [1.5, 1.5, 2.0 + SPACING * (len(gaits) - 1)])
    vis.set_animation(animation, play=True, repetitions=1000)


def show(model: mujoco.MjModel, gaits: list[Gait]) -> meshcat.Visualizer:
    """Start a meshcat server on 127.0.0.1, play the gaits there and return the visualizer (its `jupyter_cell()`
    embeds it in a notebook)."""
    vis = meshcat.Visualizer()
    animate(vis, model, gaits)
    return vis


def export_html(model: mujoco.MjModel, gaits: list[Gait], path: str | Path, title: str = "quadlearn") -> Path:
    """Write one self-contained, offline HTML page that plays the gaits, labelled, and return its path."""
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its server's address: none is needed here
        vis = meshcat.Visualizer()
    try:
        animate(vis, model, gaits)
        page = vis.static_html()
    finally:
        vis.window.server_proc.kill()
        vis.window.server_proc.wait()
    labels = "".join(f"<div>{k + 1}. {html.escape(gait.label)}</div>" for k, gait in enumerate(gaits))
    overlay = (f'<div id="quadlearn-labels" style="position:absolute;top:8px;left:8px;z-index:10;font:14px sans-serif;'
               f'background:rgba(255,255,255,0.85);padding:6px 10px;border-radius:4px">'
               f'<b>{html.escape(title)}</b><div>front to back in the view:</div>{labels}</div>')
    page = page.replace("<title>MeshCat</title>", f"<title>{html.escape(title)}</title>", 1)
    page = page.replace('<div id="meshcat-pane">', overlay + '<div id="meshcat-pane">', 1)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page)
    return path


class Inline(HTML):
    """A playback page embedded in a notebook; as text, the page's name in the repository (what a copy without the
    page shows)."""

    def __init__(self, page: str | Path, height: int):
        self.page = Path(page)
        source = self.page.read_text().replace("&", "&amp;").replace('"', "&quot;")
        super().__init__(f'<div><iframe srcdoc="{source}" style="width:100%;height:{height}px;border:none"></iframe></div>')

    def __repr__(self) -> str:
        page = self.page.resolve()
        name = page.relative_to(ROOT).as_posix() if page.is_relative_to(ROOT) else page.name
        return f"playback page {name} (open it in a browser)"


def inline(page: str | Path, height: int = 420) -> Inline:
    """Return an IPython HTML object that embeds an exported playback page in a notebook (no server needed)."""
    return Inline(page, height)


def screenshot(page: str | Path, png: str | Path, milliseconds: int = 2000, size: tuple[int, int] = (900, 600)) -> Path:
    """Save a PNG of a playback page after `milliseconds` of its animation, taken by headless Chromium with every
    network lookup refused (Debian's chromium; software WebGL through SwiftShader). Return the PNG's path. The PNG
    keeps the digest of the page and the view, and one taken of the same is kept: the frame caught depends on the host's clock."""
    page, png = Path(page), Path(png)
    digest = hashlib.sha256(page.read_bytes() + f"{milliseconds} {size}".encode()).hexdigest()
    if png.is_file() and PIL.Image.open(png).text.get(PAGE_DIGEST) == digest:
        return png
    chromium = shutil.which("chromium")
    if chromium is None:
        raise RuntimeError("Debian's chromium is missing: run .ci/system-packages")
    png.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        shot = Path(profile) / "shot.png"
        subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                        "--enable-unsafe-swiftshader", "--disable-background-networking", "--disable-component-update",
                        "--disable-sync", "--no-first-run", "--host-resolver-rules=MAP * ~NOTFOUND",
                        f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                        f"--virtual-time-budget={milliseconds}", f"--screenshot={shot}",
                        page.resolve().as_uri()], check=True, capture_output=True, timeout=120)
        info = PIL.PngImagePlugin.PngInfo()
        info.add_text(PAGE_DIGEST, digest)
        PIL.Image.open(shot).save(png, pnginfo=info)
    return png
