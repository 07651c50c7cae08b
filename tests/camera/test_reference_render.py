"""The reference renderer against the slow NumPy oracle, and what the camera sees where."""

import math

import numpy as np
import pytest

from roadevo.camera.camera import Camera, horizon_row, pixel_geometry
from roadevo.camera.render import grid_means, render, render_pixels_numpy
from roadevo.scene.road import random_road, straight_road
from roadevo.scene.scenes import Scene, colour_scene, texture_scene
from roadevo.scene.sky import Sky
from roadevo.scene.texture import Texture

ROAD = random_road(np.random.default_rng(7), 20, 20.0, "right")
POSES = np.array([
    [0.0, 0.0, 0.0],  # the start of the road
    [3.1, -0.4, math.radians(-25.0)],  # on the road, turned
    [7.0, 0.9, math.radians(140.0)],  # looking back across the road
    [-2.0, 3.0, math.radians(-60.0)],  # off the road, looking at it from the side
])


@pytest.mark.parametrize("scene", [colour_scene(1), colour_scene(2), colour_scene(3), texture_scene("grass", "asphalt3")], ids=lambda s: s.name)
def test_renderer_matches_numpy_oracle(scene):
    rng = np.random.default_rng(1)
    images = render(scene, ROAD, POSES)
    assert images.shape == (len(POSES), 200, 250, 3) and images.dtype == np.float32
    for image, pose in zip(images, POSES):
        rows = rng.integers(0, 200, 300)
        cols = rng.integers(0, 250, 300)
        expected = render_pixels_numpy(scene, ROAD, pose, rows, cols)
        np.testing.assert_allclose(image[rows, cols], expected, atol=1e-5, rtol=0)


def _flat(rgb, size, alpha=None):
    n = 8
    rgba = np.ones((n, n, 4))
    rgba[..., :3] = rgb
    if alpha is not None:
        rgba[..., 3] = alpha
    return Texture(rgba, size)


def test_top_rows_see_sky_bottom_rows_see_ground():
    red_sky = Sky(np.tile([1.0, 0.0, 0.0], (100, 720, 1)))
    ground = (0.1, 0.6, 0.2)
    scene = Scene("flat", _flat((0.2, 0.2, 0.9), 1.4), _flat(ground, 2.56), red_sky)
    road = straight_road(4)
    image = render(scene, road, [[-3.0, 2.0, 0.0]])[0]  # looking along +x, parallel to the road, 2 m to its left
    horizon = horizon_row(Camera())
    assert 15 < horizon < 30
    np.testing.assert_allclose(image[: int(horizon)], np.broadcast_to([1.0, 0.0, 0.0], image[: int(horizon)].shape), atol=1e-6)
    np.testing.assert_allclose(image[-60:], np.broadcast_to(ground, image[-60:].shape), atol=1e-6)
    # the road shows up on the right-hand side of the image, nowhere on the left
    on_road = np.all(np.isclose(image, (0.2, 0.2, 0.9), atol=1e-6), axis=-1)
    assert on_road[:, 125:].any() and not on_road[:, :125].any()


def test_sky_turns_with_the_heading():
    scene = colour_scene(1)
    a, b, c = render(scene, ROAD, [[0.0, 0.0, 0.0], [0.0, 0.0, math.radians(30.0)], [0.0, 0.0, 2 * math.pi]])
    sky_rows = slice(0, 15)
    assert np.abs(a[sky_rows] - b[sky_rows]).max() > 0.02
    np.testing.assert_allclose(a[sky_rows], c[sky_rows], atol=1e-5)
    # The sky is fixed to the world: a pixel left of centre, at relative azimuth +a, sees at
    # heading h what its mirror image right of centre (at -a) sees at heading h + 2a.
    g = pixel_geometry(Camera())
    for col in (3, 40, 100):
        a_rel = g.sky_azimuth[0, col]
        assert a_rel > 0.05
        turned = render(scene, ROAD, [[0.0, 0.0, math.radians(30.0) + 2 * a_rel]])[0]
        np.testing.assert_allclose(turned[0, 249 - col], b[0, col], atol=1e-5)


def test_pixel_geometry_and_grid_means():
    g = pixel_geometry(Camera())
    assert g.is_sky[0].all() and not g.is_sky[-1].any()
    # the bottom row meets the ground in front of the robot; x grows towards the horizon
    x_mid = g.ground_x[~g.is_sky[:, 125], 125]
    assert x_mid.min() > 0.3 and np.all(np.diff(x_mid) < 0)
    images = np.random.default_rng(0).random((2, 200, 250, 3)).astype(np.float32)
    means = grid_means(images)
    assert means.shape == (2, 5, 5, 3)
    np.testing.assert_allclose(means[1, 4, 0], images[1, 160:200, 0:50].mean(axis=(0, 1)), rtol=1e-6)
