"""The exported playback page, checked in a real browser (Debian's headless Chromium) and offline."""

import os
import re
import subprocess
import sys
import tempfile

import meshcat
import numpy as np
import pytest
from PIL import Image

import quadlearn as ql
from quadlearn.reporting import playback


@pytest.fixture(scope="module")
def recorded():
    with ql.Simulator(duration=4.0) as sim:
        out = sim.run([ql.GaitParams.initial()], seeds=[0], record=True)
    return sim.model, [playback.Gait(f"initial gait: {out.speed_mm_s[0]:.0f} mm/s", out.recording)]


@pytest.fixture(scope="module")
def page(recorded, tmp_path_factory):
    model, gaits = recorded
    return playback.export_html(model, gaits, tmp_path_factory.mktemp("playback") / "initial.html")


def screenshot(page, milliseconds, tmp_path):
    """Return the page as an RGB array after `milliseconds` of (virtual) time, with every network lookup refused."""
    png = playback.screenshot(page, tmp_path / f"shot{milliseconds}.png", milliseconds, size=(800, 600))
    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def robot_pixels(image):
    """Return where the image shows the robot's orange-brown body (red well above blue; sky and floor are not)."""
    red, green, blue = image[..., 0], image[..., 1], image[..., 2]
    return (red > 90) & (red - blue > 50) & (green > blue)


@pytest.mark.slow
def test_the_page_shows_the_robot_and_it_moves(page, tmp_path):
    early, late = screenshot(page, 1000, tmp_path), screenshot(page, 3500, tmp_path)
    assert robot_pixels(early).sum() > 300, "no robot-coloured pixels: blank or error page"
    assert robot_pixels(late).sum() > 300
    moved = (robot_pixels(early) != robot_pixels(late)).sum()
    assert moved > 50, "two moments of the animation look the same"


@pytest.mark.slow
def test_the_page_loads_nothing_from_the_network(page):
    text = page.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert "<link" not in text and "@import" not in text
    assert "MeshCat.Viewer" in text and "initial gait:" in text


class RecordingWindow:
    """Stands in for meshcat's server connection and keeps the commands sent."""

    def __init__(self):
        self.commands = []

    def send(self, command):
        self.commands.append(command)


def test_the_scene_has_one_node_per_geom(recorded):
    model, gaits = recorded
    window = RecordingWindow()
    playback.animate(meshcat.Visualizer(window=window), model, gaits)
    objects = [c.path.lower() for c in window.commands if type(c).__name__ == "SetObject"]
    geom_nodes = {path.split("/")[3] for path in objects if path.startswith("/meshcat/gait0/")}
    assert len(geom_nodes) == model.ngeom
    animations = [c for c in window.commands if type(c).__name__ == "SetAnimation"]
    assert len(animations) == 1
    moving = sum(model.geom_bodyid[i] != 0 for i in range(model.ngeom))
    assert len(animations[0].animation.clips) == moving


def test_capsules_are_a_cylinder_and_two_spheres(recorded):
    model, _ = recorded
    shapes = dict(playback.scene_geometries(model))
    thigh = next(v for k, v in shapes.items() if k.endswith("thigh_front_left"))
    assert [type(s).__name__ for s, _ in thigh] == ["Cylinder", "Sphere", "Sphere"]
    torso = next(v for k, v in shapes.items() if k.endswith("_torso"))
    assert type(torso[0][0]).__name__ == "Ellipsoid"


@pytest.mark.slow
def test_rendered_frames_show_the_robot():
    code = ("import quadlearn as ql, numpy as np\n"
            "from quadlearn.reporting import playback, render\n"
            "with ql.Simulator(duration=1.0) as sim:\n"
            "    out = sim.run([ql.GaitParams.initial()], seeds=[0], record=True)\n"
            "frames = render.render_frames(sim.model, playback.Gait('x', out.recording), 0.5, 4, 60, 80)\n"
            "print(len(frames), float(np.std(frames[0])))")
    # MUJOCO_GL must be set before MuJoCo is imported, hence a fresh interpreter (OSMesa: Debian's libosmesa6).
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False,
                            env={**os.environ, "MUJOCO_GL": "osmesa"})
    assert result.returncode == 0, result.stderr[-1000:]
    count, spread = result.stdout.split()
    assert int(count) == 2 and float(spread) > 5


@pytest.mark.slow
def test_importing_quadlearn_leaves_mujoco_gl_as_it_was():
    code = "import os, quadlearn.simulation.trial; print(os.environ.get('MUJOCO_GL', 'unset'))"
    for value in (None, "osmesa"):
        env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"} | ({"MUJOCO_GL": value} if value else {})
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
        assert out.stdout.strip() == (value or "unset")


@pytest.fixture(scope="module")
def on_bumps():
    ground = ql.Terrain("bumps", height=0.15, seed=2, start_patch=1.0)
    with ql.Simulator(duration=3.0, terrain=ground) as sim:
        out = sim.run([ql.GaitParams.initial()], seeds=[0], record=True)
    return ground, sim.model, [playback.Gait("initial gait on bumps", out.recording)]


def test_a_height_field_is_drawn_as_a_mesh_of_the_ground_the_robot_walks_on(on_bumps):
    ground, model, _ = on_bumps
    shapes = dict(playback.scene_geometries(model))
    mesh = next(v for k, v in shapes.items() if k.endswith("rough_ground"))[0][0]
    assert type(mesh).__name__ == "TriangularMeshGeometry"
    vertices = mesh.vertices
    assert np.abs(vertices[:, :2]).max() <= playback.FIELD_HALF_SIZE
    np.testing.assert_allclose(vertices[:, 2], ground.ground_height(vertices[:, 0], vertices[:, 1]), atol=1e-6)
    assert vertices[:, 2].max() > 0.1 and len(mesh.faces) == 2 * (np.sqrt(len(vertices)) - 1) ** 2


@pytest.mark.slow
def test_the_page_on_rough_ground_shows_the_robot_and_the_ground(on_bumps, tmp_path):
    _, model, gaits = on_bumps
    page = playback.export_html(model, gaits, tmp_path / "bumps.html")
    image = screenshot(page, 1500, tmp_path)
    assert robot_pixels(image).sum() > 300
    lower = image[image.shape[0] // 2:].mean(axis=-1)  # the ground in the lower half: lit and shaded by bumps
    assert lower.std() > 8


@pytest.mark.slow
def test_rendered_frames_show_the_ground_as_it_is():
    code = ("import quadlearn as ql, numpy as np\n"
            "from quadlearn.reporting import playback, render\n"
            "for ground in (ql.Terrain(), ql.Terrain('bar', height=0.3, distance=1.2)):\n"
            "    with ql.Simulator(duration=0.5, terrain=ground) as sim:\n"
            "        out = sim.run([ql.GaitParams.initial()], seeds=[0], record=True)\n"
            "    frame = render.render_frames(sim.model, playback.Gait('x', out.recording), 0.1, 10, 120, 160)[0]\n"
            "    np.save(f'{ground.kind}.npy', frame)\n")
    # MUJOCO_GL must be set before MuJoCo is imported, hence a fresh interpreter (OSMesa: Debian's libosmesa6).
    with tempfile.TemporaryDirectory() as folder:
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=folder,
                                env={**os.environ, "MUJOCO_GL": "osmesa"})
        assert result.returncode == 0, result.stderr[-1000:]
        flat, bar = (np.load(f"{folder}/{kind}.npy").astype(int) for kind in ("flat", "bar"))
    changed = np.abs(flat - bar).sum(axis=-1) > 30
    assert changed.mean() > 0.01  # the bar across the path shows (seen from the side, ahead of the robot)
