"""Rough ground: a height field of smooth random bumps, flat where the robot starts."""

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.simulation import terrain
from quadlearn.simulation.kinematics import TOE_RADIUS

BUMPS = ql.Terrain("bumps", height=0.2, scale=0.3, seed=4)


def test_bumps_reach_their_height_and_stay_flat_on_the_start_patch():
    heights = BUMPS.heights()
    axis = np.linspace(-terrain.HALF_SIZE, terrain.HALF_SIZE, heights.shape[0])
    radius = np.hypot(*np.meshgrid(axis, axis))
    assert heights.max() == pytest.approx(0.2) and heights.min() >= 0
    assert (heights[radius <= BUMPS.start_patch] == 0).all() and heights[radius > 3].std() > 0.01
    assert not np.array_equal(heights, ql.Terrain("bumps", height=0.2, seed=5).heights())


def test_the_toes_stand_on_the_height_field_where_the_robot_walks():
    ground_near = ql.Terrain("bumps", height=0.2, scale=0.3, seed=4, start_patch=1.0)
    with ql.Simulator(duration=8.0, noise=0.0, terrain=ground_near) as sim:
        out = sim.run([ql.GaitParams.initial()], [0], record=True)
    toes = out.recording.toe_position[0]  # (T, 4, 3)
    heights = ground_near.heights()
    column = np.clip(np.round((toes[..., 0] + terrain.HALF_SIZE) / terrain.RESOLUTION).astype(int), 0, len(heights) - 1)
    row = np.clip(np.round((toes[..., 1] + terrain.HALF_SIZE) / terrain.RESOLUTION).astype(int), 0, len(heights) - 1)
    ground = heights[row, column]
    on_bumps = ground > 0.05  # toe over ground at least 5 cm above the floor
    assert on_bumps.sum() > 100  # the walk left the flat patch
    above = np.where(on_bumps, toes[..., 2] - ground, np.inf).min(axis=0)  # per leg: the toe resting on a bump
    stepped = np.isfinite(above)
    assert stepped.sum() >= 2 and np.abs(above[stepped] - TOE_RADIUS).max() < 0.03


def test_a_deterministic_model_on_rough_ground_repeats_bit_for_bit():
    with ql.Simulator(duration=2.0, terrain=BUMPS) as sim:
        first = ql.DeterministicModel(sim, seed=3).evaluate([ql.GaitParams.initial()])
        again = ql.DeterministicModel(sim, seed=3).evaluate([ql.GaitParams.initial()])
    with ql.Simulator(duration=2.0) as flat:
        level = ql.DeterministicModel(flat, seed=3).evaluate([ql.GaitParams.initial()])
    assert first.tolist() == again.tolist() and first[0] != level[0]


@pytest.mark.parametrize("settings, message", [
    ({"kind": "hills"}, "unknown terrain 'hills'"),
    ({"kind": "bumps", "height": -0.1}, "terrain.height must be a positive height"),
    ({"kind": "bumps", "start_patch": 0.5}, "terrain.start_patch must be .* at least the robot's 1.0 m"),
    ({"kind": "bumps", "seed": -1}, "terrain.seed must be a non-negative integer"),
])
def test_bad_terrain_settings_name_the_value(settings, message):
    with pytest.raises(ValueError, match=message):
        ql.Terrain(**settings)


def test_the_terrain_is_a_setting_of_the_config():
    config = ql.override(ql.default_config(), {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.1})
    assert config.simulator.terrain == ql.Terrain("bumps", height=0.1)
