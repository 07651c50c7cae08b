"""The fast sensor against the reference renderer (fidelity contract), and against its NumPy twin."""

import math

import numpy as np
import pytest

from roadevo.camera.render import grid_means, render
from roadevo.camera.sensor import FastSensor, build_sensor_maps, sense_numpy
from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene, texture_scene
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST

MEAN_LIMIT = 0.001
MAX_LIMIT = 0.015


def poses_near_road(road, rng, n):
    """Uniform along the centre line, within ±0.6 m of it sideways and ±45° of its direction."""
    k = rng.integers(0, road.n_tiles - 1, n)
    a, b = road.centres[k], road.centres[k + 1]
    direction = np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0])
    normal = np.stack([-np.sin(direction), np.cos(direction)], axis=1)
    xy = a + rng.uniform(0, 1, n)[:, None] * (b - a) + rng.uniform(-0.6, 0.6, n)[:, None] * normal
    return np.column_stack([xy, direction + np.radians(rng.uniform(-45, 45, n))])


def sensor_errors(scenes, poses_per_scene, seed, preset="standard"):
    """|fast - reference| (poses, 25, 3) over all scenes, two roads each."""
    rng = np.random.default_rng(seed)
    worlds = [(scene, random_road(rng, 20, 20.0, first)) for scene in scenes for first in ("left", "right")]
    sensor = FastSensor(build_sensor_maps(worlds, preset=preset), [scene.sky for scene, _ in worlds], preset=preset)
    errors = []
    for e, (scene, road) in enumerate(worlds):
        poses = poses_near_road(road, rng, poses_per_scene // 2)
        reference = grid_means(render(scene, road, poses)).reshape(len(poses), 25, 3)
        errors.append(np.abs(sensor.read(np.full(len(poses), e), poses) - reference))
    return np.concatenate(errors)


CONTRACT_CONTRAST = 0.2
"""The colour scenes' H − L when the contract was set (the lab reading's; the default is 0.6)."""


def test_fidelity_contract_in_the_colour_scenes():
    err = sensor_errors([colour_scene(k, 0, CONTRACT_CONTRAST) for k in (1, 2, 3)], 30, seed=3)
    assert err.shape == (90, 25, 3)
    assert err.mean() <= MEAN_LIMIT and err.max() <= MAX_LIMIT, f"mean {err.mean():.5f}, max {err.max():.4f}"


def test_standard_preset_at_the_default_contrast_keeps_the_contract_relative_to_it():
    # An edge's error grows with the contrast across it: at H − L = 0.6 'standard' misses the
    # absolute contract (benchmarks/fidelity.py --scene-contrast 0.6: mean 0.0014, max 0.037),
    # but its error as a fraction of the road/ground difference it has to see is smaller than
    # at the contrast the contract was set for ('precise' meets it absolutely: the test below).
    contrast = DEFAULT_SCENE_CONTRAST
    assert contrast > CONTRACT_CONTRAST
    err = sensor_errors([colour_scene(k) for k in (1, 2, 3)], 30, seed=3)
    assert err.mean() / contrast <= MEAN_LIMIT / CONTRACT_CONTRAST, f"mean {err.mean():.5f}"
    assert err.max() / contrast <= MAX_LIMIT / CONTRACT_CONTRAST, f"max {err.max():.4f}"


TEXTURE_PAIRS = [("grass", "sand"), ("asphalt1", "asphalt2"), ("asphalt3", "grass")]
"""The pairs with the largest errors in benchmarks/fidelity.py (grass carries the most grain)."""


def test_precise_preset_meets_the_contract_in_texture_scenes():
    err = sensor_errors([texture_scene(r, g) for r, g in TEXTURE_PAIRS], 30, seed=4, preset="precise")
    assert err.shape == (90, 25, 3)
    assert err.mean() <= MEAN_LIMIT and err.max() <= MAX_LIMIT, f"mean {err.mean():.5f}, max {err.max():.4f}"


def test_precise_preset_meets_the_contract_in_the_colour_scenes():
    err = sensor_errors([colour_scene(k) for k in (1, 2, 3)], 30, seed=5, preset="precise")
    assert err.mean() <= MEAN_LIMIT and err.max() <= MAX_LIMIT, f"mean {err.mean():.5f}, max {err.max():.4f}"


def test_standard_preset_stays_close_in_texture_scenes():
    # 'standard' is evolution's sensor, made for the colour scenes: with the Test II textures it
    # misses the contract (benchmarks/fidelity.py: mean up to 0.0019), which is why Test II uses
    # 'precise'. This holds its present level so that a regression cannot go unnoticed.
    err = sensor_errors([texture_scene(r, g) for r, g in TEXTURE_PAIRS], 30, seed=4)
    assert err.mean() <= 0.0025 and err.max() <= 0.03, f"mean {err.mean():.5f}, max {err.max():.4f}"


def test_fast_sensor_matches_its_numpy_twin():
    rng = np.random.default_rng(8)
    scene = colour_scene(2)
    worlds = [(scene, random_road(rng, 20, 20.0, "left")), (texture_scene("sand", "grass"), random_road(rng, 20, 30.0, "right"))]
    sensor = FastSensor(build_sensor_maps(worlds), [s.sky for s, _ in worlds])
    poses, world = [], []
    for e, (_, road) in enumerate(worlds):
        poses.append(poses_near_road(road, rng, 20))
        world += [e] * 20
    poses.append(np.array([[40.0, -25.0, 1.0], [-30.0, 30.0, -2.5], [0.0, 0.0, 7 * math.pi]]))  # far off the road map, wrapped heading
    world += [0, 1, 0]
    poses = np.concatenate(poses)
    fast = sensor.read(np.array(world), poses)
    assert fast.shape == (len(poses), 25, 3)
    for e, pose, got in zip(world, poses, fast):
        np.testing.assert_allclose(got, sense_numpy(sensor, e, pose), atol=1e-12, rtol=0)


def test_read_rejects_mismatched_inputs():
    scene = colour_scene(1)
    road = random_road(np.random.default_rng(0), 20, 20.0, "left")
    sensor = FastSensor(build_sensor_maps([(scene, road)]), [scene.sky])
    with pytest.raises(ValueError, match="world indices"):
        sensor.read(np.array([1]), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="poses must be"):
        sensor.read(np.array([0, 0]), np.zeros((1, 3)))
