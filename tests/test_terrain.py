"""Rough ground: a height field of smooth random bumps, flat where the robot starts."""

import numpy as np
import pytest

import quadlearn as ql
from quadlearn.experiments.config import UNCOMPENSATED, default_config, override
from quadlearn.simulation import terrain, trial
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
    column = np.clip(np.round((toes[..., 0] + terrain.HALF_SIZE) / ground_near.resolution).astype(int), 0, len(heights) - 1)
    row = np.clip(np.round((toes[..., 1] + terrain.HALF_SIZE) / ground_near.resolution).astype(int), 0, len(heights) - 1)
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
    ({"kind": "step", "distance": 0.5}, "terrain.distance must be a distance .* from the robot's 1.0 m"),
    ({"kind": "bar", "depth": 0.0}, "terrain.depth must be a bar's depth"),
    ({"kind": "bumps", "variants": 0}, "terrain.variants must be a positive integer"),
    ({"kind": "step", "variants": 2}, r"only height fields \(bumps, blocks\) come in variants, not 'step'"),
    ({"kind": "bumps", "resolution": 0.07}, r"terrain.resolution must be a multiple of .* 0.05 m .* got 0.07"),
    ({"kind": "bumps", "resolution": 0.35}, r"terrain.resolution must be a multiple .* divides the field's 30 m"),
    ({"kind": "bumps", "resolution": True}, "terrain.resolution must be a multiple"),
])
def test_bad_terrain_settings_name_the_value(settings, message):
    with pytest.raises(ValueError, match=message):
        ql.Terrain(**settings)


def test_the_terrain_is_a_setting_of_the_config():
    config = ql.override(ql.default_config(), {"simulator.terrain.kind": "bumps", "simulator.terrain.height": 0.1})
    assert config.simulator.terrain == ql.Terrain("bumps", height=0.1)


def test_an_obstacle_is_a_box_across_the_path_and_the_ground_height_says_where():
    step, bar = ql.Terrain("step", height=0.1, distance=1.2), ql.Terrain("bar", height=0.08, distance=1.5, depth=0.1)
    x = np.array([0.0, 1.19, 1.21, 1.55, 1.61, 10.0])
    np.testing.assert_allclose(step.ground_height(x, np.zeros(6)), [0, 0, 0.1, 0.1, 0.1, 0.1])
    np.testing.assert_allclose(bar.ground_height(x, np.zeros(6)), [0, 0, 0, 0.08, 0, 0])
    model = ql.Simulator(terrain=bar).model
    box = model.geom("obstacle")
    np.testing.assert_allclose(box.size, [0.05, terrain.HALF_SIZE, 0.04])
    np.testing.assert_allclose(box.pos, [1.55, 0, 0.04])


def test_the_bumps_ground_height_interpolates_the_field_at_its_grid_points():
    heights = BUMPS.heights()
    i, j = 400, 450
    x, y = -terrain.HALF_SIZE + j * BUMPS.resolution, -terrain.HALF_SIZE + i * BUMPS.resolution
    assert BUMPS.ground_height(x, y) == pytest.approx(heights[i, j])
    assert BUMPS.ground_height(x + BUMPS.resolution / 2, y) == pytest.approx((heights[i, j] + heights[i, j + 1]) / 2)


def test_a_coarser_field_samples_the_same_bumps_every_few_points_and_the_model_holds_that_grid():
    coarse = ql.Terrain("bumps", height=0.2, scale=0.3, seed=4, resolution=0.2)
    sampled = BUMPS.heights()[::4, ::4]
    np.testing.assert_allclose(coarse.heights(), sampled * (0.2 / sampled.max()))
    assert coarse.heights().shape == (151, 151) and coarse.heights().max() == pytest.approx(0.2)
    x, y = -terrain.HALF_SIZE + 80 * 0.2, -terrain.HALF_SIZE + 70 * 0.2
    assert coarse.ground_height(x, y) == pytest.approx(coarse.heights()[70, 80])
    field = ql.Simulator(terrain=coarse).model.hfield("rough_ground")
    assert (field.nrow[0], field.ncol[0]) == (151, 151)


@pytest.mark.parametrize("kind", ["bar", "step"])
def test_a_gait_that_lifts_far_less_than_an_obstacle_is_high_does_not_pass_it_and_one_that_clears_it_does(kind):
    low, high = (ql.Terrain(kind, height=h, distance=1.0, depth=0.05) for h in (0.02, 0.2))
    fast = ql.GaitParams(0.63, 1.6, 0.15, 0.15, 0.12, 0.30)  # walks about 2.5 m in 8 s on flat ground
    walked = {}
    for name, ground in (("low", low), ("high", high)):
        with ql.Simulator(duration=8.0, noise=0.0, terrain=ground, crawl_limit=None) as sim:  # run whole
            walked[name] = sim.run([fast], [0]).distance[0]
    far_side = 1.0 + (0.05 if kind == "bar" else 0.0) + 0.7  # the torso's centre this far: the hind toes are past
    assert walked["low"] > far_side and walked["high"] < 1.0


def test_two_feet_up_is_measured_from_the_ground_under_each_toe():
    ground = ql.Terrain("step", height=0.05, distance=1.0)
    # the uncompensated controller (config.UNCOMPENSATED) leaning an eighth of a cycle ahead, so that the hind feet lift
    # and climb (its derived lead drags them), its trial whole
    before = override(default_config(), UNCOMPENSATED | {"simulator.gait.sway_lead": 0.125}).simulator.gait
    with ql.Simulator(duration=8.0, noise=0.0, terrain=ground, gait=before, crawl_limit=None) as sim:
        out = sim.run([ql.GaitParams(0.63, 1.6, 0.15, 0.15, 0.12, 0.30)], [0], record=True)
    toes = out.recording.toe_position[0]
    above_floor = ((toes[..., 2] > TOE_RADIUS + trial.AIR_GAP).sum(axis=-1) >= 2).mean()
    assert out.distance[0] > 2.0  # it walked up onto the step and on along it
    assert above_floor > 0.5 and out.airborne_fraction[0] < 0.15  # on the step its feet stand, not fly


def test_each_trial_walks_on_the_variant_its_seed_picks():
    ground = ql.Terrain("bumps", height=0.2, scale=0.3, seed=4, start_patch=1.0, variants=3)
    policy = ql.GaitParams(0.63, 1.6, 0.15, 0.15, 0.12, 0.30)
    with ql.Simulator(duration=6.0, noise=0.0, terrain=ground, crawl_limit=None) as sim:
        out = sim.run([policy] * 4, [0, 1, 2, 3], record=True)  # seeds 0 and 3 pick variant 0
    assert out.distance[0] == out.distance[3] and len(set(out.distance[:3].tolist())) == 3
    with ql.Simulator(duration=6.0, noise=0.0, terrain=ground.variant(1), crawl_limit=None) as alone:
        assert alone.run([policy], [0]).distance[0] == out.distance[1]  # seed 1 walked on variant 1


def test_roughness_is_zero_on_flat_ground_and_scales_with_the_bumps_height():
    from quadlearn.simulation.terrain import roughness

    flat = roughness(ql.Terrain())
    assert flat["RMS height [m]"] == 0 and flat["slope, largest [deg]"] == 0 and np.isnan(flat["dominant wavelength [m]"])
    low, high = roughness(ql.Terrain("bumps", height=0.15)), roughness(ql.Terrain("bumps", height=0.30))
    assert high["RMS height [m]"] == pytest.approx(2 * low["RMS height [m]"])
    assert high["slope, 95th percentile [deg]"] > 1.8 * low["slope, 95th percentile [deg]"]
    assert high["dominant wavelength [m]"] == low["dominant wavelength [m]"] > 0.3  # the same field, scaled


def test_blocks_are_squares_of_uniform_random_heights_with_the_rms_and_steps_their_settings_give():
    blocks = ql.Terrain("blocks", height=0.12, scale=0.2)
    rough = terrain.roughness(blocks, half_width=2.0)
    assert rough["RMS height [m]"] == pytest.approx(0.12 / np.sqrt(12), rel=0.15)  # a uniform height's sd
    x = np.arange(3.0, 8.0, 0.01)
    along = blocks.ground_height(x, np.full_like(x, 0.52))
    _, samples = np.unique(np.round(along, 9), return_counts=True)
    assert 22 <= (samples >= 10).sum() <= 26  # a plateau per 20 cm block crossed (25), 5 cm ramps between them
    inside = blocks.ground_height(np.array([3.05, 3.1, 3.15]), np.full(3, 0.52))
    assert np.ptp(inside) == 0  # flat across a block
    assert rough["slope, largest [deg]"] > 45  # a block's edge is a step, not a slope
    assert terrain.roughness(ql.Terrain("bumps", height=0.12, scale=0.2))["slope, largest [deg]"] < 45
