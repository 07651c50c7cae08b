"""The colour spaces a controller may mix (beyond the paper): hand values and ranges."""

import itertools

import numpy as np
import pytest

from roadevo.camera.colour_space import COLOUR_SPACES, COMPONENT_NAMES, colour_space_map, to_components


def test_rgb_is_the_cameras_own_channels():
    rgb = np.random.default_rng(0).random((25, 3))
    np.testing.assert_array_equal(to_components(rgb, "rgb"), rgb)


def test_hand_values():
    red, white, grey = [1.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5]
    np.testing.assert_allclose(to_components(red, "ycbcr"), [0.299, 0.5 - 0.168736, 1.0], atol=1e-12)
    np.testing.assert_allclose(to_components(white, "ycbcr"), [1.0, 0.5, 0.5], atol=1e-12)
    np.testing.assert_allclose(to_components(red, "opponent"), [1.0, 0.75, 1 / 3], atol=1e-12)
    for name in COLOUR_SPACES:  # grey stays grey: chroma at its centre, luminance 0.5
        np.testing.assert_allclose(to_components(grey, name), grey, atol=1e-12)


@pytest.mark.parametrize("name", sorted(COLOUR_SPACES))
def test_every_colour_lands_in_the_unit_cube(name):
    """Affine maps reach their extremes at the cube's corners: checking the eight is enough."""
    corners = np.array(list(itertools.product([0.0, 1.0], repeat=3)))
    c = to_components(corners, name)
    assert c.min() >= -1e-12 and c.max() <= 1 + 1e-12
    assert len(COMPONENT_NAMES[name]) == 3


def test_an_unknown_space_is_named():
    with pytest.raises(ValueError, match="unknown colour space 'hsv': expected one of rgb, ycbcr, opponent"):
        colour_space_map("hsv")
