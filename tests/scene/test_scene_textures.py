"""Textures and colour scenes: Table 1 contrast properties, the six named textures, image files."""

import itertools

import numpy as np
import pytest
from PIL import Image

from roadevo.errors import TextureError
from roadevo.scene.road import random_road
from roadevo.scene.scenes import Scene, colour_scene
from roadevo.scene.texture import (
    DEFAULT_SCENE_CONTRAST,
    FADE_END_M,
    FADE_START_M,
    TABLE1,
    TEXTURE_NAMES,
    Texture,
    image_texture,
    named_texture,
    resolve_texture,
    scene_channel_values,
    scene_texture,
)
from roadevo.scene.world_map import build_world_maps

GREY = np.full(3, 1 / 3)


def texture_contrast(scene: int) -> np.ndarray:
    """Mean RGB of the road's opaque interior minus the ground's mean RGB, from the textures."""
    road = scene_texture(scene, "road")
    ground = scene_texture(scene, "ground")
    interior = road.rgba[..., 3] == 1.0
    return road.rgba[..., :3][interior].mean(axis=0) - ground.rgba[..., :3].reshape(-1, 3).mean(axis=0)


def world_contrast(scene: int) -> np.ndarray:
    """The same from the composited world map, where the road is seen as the robot sees it
    (tiles overlapping, faded edges): texels the road covers fully vs texels it does not touch."""
    look = colour_scene(scene)
    road = random_road(np.random.default_rng(scene), 20, 20.0, "left")
    # A twin world with a white road over a black ground maps how much road covers each texel.
    white, black = look.road.rgba.copy(), look.ground.rgba.copy()
    white[..., :3], black[..., :3] = 1.0, 0.0
    coverage = Scene("coverage", Texture(white, look.road.size_m), Texture(black, look.ground.size_m), look.sky)
    maps = build_world_maps([(look, road), (coverage, road)])

    def level0(e):
        off, rows, cols = maps.road_table[e, 0, :3]
        return maps.texels[off : off + rows * cols * 3].reshape(rows, cols, 3).astype(np.float64)

    colour, covered = level0(0), level0(1)[..., 0]
    on_road, off_road = covered > 0.9999, covered < 1e-6
    assert on_road.sum() > 20000 and off_road.sum() > 20000
    return colour[on_road].mean(axis=0) - colour[off_road].mean(axis=0)


@pytest.mark.parametrize("contrast", [texture_contrast, world_contrast], ids=["textures", "world-map"])
def test_table1_contrast_properties(contrast):
    by_scene = {s: contrast(s) for s in (1, 2, 3)}
    for s, c in by_scene.items():
        assert abs(GREY @ c) < 0.01, f"scene {s}: equal-weight grey shows contrast {GREY @ c:.4f}"
        noise = TABLE1[s].index("N")
        assert abs(c[noise]) < 0.01, f"scene {s}: its noise channel {noise} carries contrast {c[noise]:.4f}"
    for channel in range(3):
        values = [by_scene[s][channel] for s in (1, 2, 3)]
        assert max(values) > 0.1 and min(values) < -0.1, f"channel {channel}: contrasts {values}"
        # ... and the sign follows Table 1: H on the road means the road is brighter
        for s in (1, 2, 3):
            code = TABLE1[s][channel]
            if code != "N":
                assert np.sign(by_scene[s][channel]) == (1 if code == "H" else -1)


def test_any_fixed_pair_of_channels_fails_in_some_scene():
    # the paper's argument: a static mix of two channels shows no contrast in one scene
    by_scene = {s: texture_contrast(s) for s in (1, 2, 3)}
    for a, b in itertools.combinations(range(3), 2):
        mixes = [abs(by_scene[s][a] + by_scene[s][b]) / 2 for s in (1, 2, 3)]
        assert min(mixes) < 0.01


def test_the_scene_contrast_sets_h_and_l_about_the_noise_mean_and_leaves_the_grain():
    """environments.scene_contrast = H − L: the lab reading's 0.2 gives H = 0.6 and L = 0.4,
    the default 0.6 gives H = 0.8 and L = 0.2; the grain, the fade and the noise channel's 0.5
    are the same at every contrast."""
    assert scene_channel_values(1, "road", 0.2) == pytest.approx((0.5, 0.4, 0.6))  # Table 1: N, L, H
    assert scene_channel_values(1, "ground", 0.2) == pytest.approx((0.5, 0.6, 0.4))
    assert scene_channel_values(2, "road") == pytest.approx((0.8, 0.5, 0.2))  # H, N, L
    assert scene_channel_values(3, "ground", 0.0) == pytest.approx((0.5, 0.5, 0.5))
    for surface in ("road", "ground"):
        low, high = scene_texture(2, surface, 0, 0.2), scene_texture(2, surface, 0, 0.6)
        assert np.array_equal(low.rgba[..., 3], high.rgba[..., 3])
        shift = high.rgba[..., :3] - low.rgba[..., :3]
        sign = np.array([1.0, 0.0, -1.0]) * (1 if surface == "road" else -1)  # scene 2 road: H, N, L
        assert np.allclose(shift, 0.2 * sign, atol=1e-6)  # no texel clips at 0.6: the grain is < 0.2
        # H rises as L falls: an equal-weight grey mix sees the same surfaces at every contrast,
        # so the grey control is one experiment whatever environments.scene_contrast says
        assert np.allclose(high.rgba[..., :3].mean(axis=-1), low.rgba[..., :3].mean(axis=-1), atol=1e-7)
    assert DEFAULT_SCENE_CONTRAST == 0.6 and colour_scene(1) is colour_scene(1, 0, DEFAULT_SCENE_CONTRAST)
    assert not np.array_equal(colour_scene(1, 0, 0.2).road.rgba, colour_scene(1).road.rgba)
    with pytest.raises(TextureError, match="scene contrast 1.2: expected H - L in \\[0, 1\\]"):
        scene_texture(1, "road", 0, 1.2)


def test_road_alpha_fades_over_the_tile_sides():
    alpha = scene_texture(1, "road").rgba[..., 3]
    v = (np.arange(alpha.shape[0]) + 0.5) / alpha.shape[0] * 1.40 - 0.70  # across the road
    assert np.all(alpha[np.abs(v) < FADE_START_M - 0.1] == 1.0)
    assert np.all(alpha[np.abs(v) > FADE_END_M + 0.05] == 0.0)
    fading = alpha[(np.abs(v) > FADE_START_M) & (np.abs(v) < FADE_END_M)]
    assert 0.2 < fading.mean() < 0.8 and fading.std() > 0.1  # a noisy ramp, not a hard edge


@pytest.mark.parametrize("name", TEXTURE_NAMES)
@pytest.mark.parametrize("surface", ["road", "ground"])
def test_named_textures_are_deterministic(name, surface):
    a = named_texture(name, surface, seed=3)
    b = named_texture(name, surface, seed=3)
    c = named_texture(name, surface, seed=4)
    assert np.array_equal(a.rgba, b.rgba)
    assert not np.array_equal(a.rgba, c.rgba)
    assert a.rgba.min() >= 0.0 and a.rgba.max() <= 1.0
    assert a.rgba[..., :3].std() > 0.01  # textured, not flat


def test_sand_and_asphalt2_are_the_closest_pair():
    means = {n: named_texture(n, "ground").rgb_mean for n in TEXTURE_NAMES}
    pairs = sorted(itertools.combinations(TEXTURE_NAMES, 2), key=lambda p: np.linalg.norm(means[p[0]] - means[p[1]]))
    assert set(pairs[0]) == {"sand", "asphalt2"}
    assert np.linalg.norm(means["sand"] - means["asphalt2"]) < 0.1


def test_image_texture_from_png(tmp_path):
    rgb = np.zeros((3, 4, 3), np.uint8)
    rgb[0] = (255, 0, 0)  # top row of the image
    rgb[2] = (0, 0, 255)  # bottom row
    path = tmp_path / "tex.png"
    Image.fromarray(rgb).save(path)
    ground = image_texture(path, "ground")
    assert ground.rgba.shape == (3, 4, 4) and ground.size_m == 2.56
    # texture rows grow with world y, so the image's bottom row comes first
    np.testing.assert_array_equal(ground.rgba[0, :, :3], np.tile([0.0, 0.0, 1.0], (4, 1)))
    np.testing.assert_array_equal(ground.rgba[2, :, :3], np.tile([1.0, 0.0, 0.0], (4, 1)))
    assert np.all(ground.rgba[..., 3] == 1.0)
    wide = tmp_path / "wide.png"
    Image.fromarray(np.full((28, 40, 3), 200, np.uint8)).save(wide)
    road = resolve_texture(str(wide), "road")
    assert road.size_m == 1.40 and road.rgba.shape == (28, 40, 4)
    np.testing.assert_allclose(road.rgba[..., :3], 200 / 255)
    alpha = road.rgba[..., 3]  # faded edges applied on top of the image's own (opaque) alpha
    assert alpha[0].min() == alpha[-1].min() == 0.0 and alpha[[0, -1]].mean() < 0.2
    assert np.all(alpha[8:20] == 1.0)
    tiny = tmp_path / "tiny.png"
    Image.fromarray(rgb).save(tiny)
    assert resolve_texture(str(tiny), "road").rgba.shape == (3, 4, 4)  # small images work too


def test_unknown_texture_name():
    with pytest.raises(TextureError, match="unknown texture 'gravel'"):
        resolve_texture("gravel", "road")


def test_unreadable_texture_file(tmp_path):
    path = tmp_path / "broken.png"
    path.write_bytes(b"this is not a PNG")
    with pytest.raises(TextureError, match="broken.png"):
        resolve_texture(str(path), "ground")
    with pytest.raises(TextureError, match="not found"):
        resolve_texture(str(tmp_path / "missing.jpg"), "ground")


def test_unknown_colour_scene():
    with pytest.raises(TextureError, match="unknown scene 4"):
        colour_scene(4)
