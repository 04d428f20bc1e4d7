"""Short videos of recorded gaits with MuJoCo's offscreen renderer (for the README and the docs).

Rendering needs an OpenGL backend chosen before MuJoCo is imported: set MUJOCO_GL=osmesa (CPU; Debian's
libosmesa6) or MUJOCO_GL=egl (GPU) in the environment first.
"""

from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image, ImageDraw

from quadlearn.reporting.artifacts import write_image_if_changed
from quadlearn.reporting.playback import Gait
from quadlearn.simulation import robot


def render_frames(model: mujoco.MjModel, gait: Gait, seconds: float, fps: float, height: int, width: int,
                  distance: float = 3.0) -> list[np.ndarray]:
    """Return RGB frames (height, width, 3) of a recorded trial seen from the side, the camera following the torso."""
    recording = gait.recording
    dt = recording.time[1] - recording.time[0]
    steps = np.arange(0, min(len(recording.time), round(seconds / dt)), max(1, round(1 / (fps * dt))))
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.distance, camera.azimuth, camera.elevation = distance, 90.0, -15.0
    renderer = mujoco.Renderer(model, height, width)
    frames = []
    try:
        for k in steps:
            robot.set_pose(model, data, recording.torso_position[gait.index, k],
                           recording.torso_quaternion[gait.index, k], recording.joint_angles[gait.index, k])
            camera.lookat[:] = data.qpos[:3]
            renderer.update_scene(data, camera=camera)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    return frames


def render_gif(model: mujoco.MjModel, gaits: list[Gait], path: str | Path, seconds: float = 6.0, fps: float = 10.0,
               height: int = 240, width: int = 320) -> Path:
    """Write an animated GIF with the gaits side by side, each labelled, and return its path (a GIF there whose
    frames match it is kept, `artifacts.write_image_if_changed`)."""
    columns = [render_frames(model, gait, seconds, fps, height, width) for gait in gaits]
    images = []
    for row in zip(*columns):
        image = Image.fromarray(np.concatenate(row, axis=1))
        draw = ImageDraw.Draw(image)
        for k, gait in enumerate(gaits):
            draw.rectangle([k * width, 0, k * width + width, 18], fill=(255, 255, 255))
            draw.text((k * width + 4, 3), gait.label, fill=(0, 0, 0))
        images.append(image.convert("P", palette=Image.Palette.ADAPTIVE))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    write_image_if_changed(path, buffer.getvalue())
    return path
