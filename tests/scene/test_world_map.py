"""World maps: the supersampled level 0 against the NumPy ground oracle, and reusable buffers."""

import numpy as np
import pytest

from roadevo.camera.render import ground_colour_numpy
from roadevo.scene.road import random_road
from roadevo.scene.scenes import Scene, texture_scene
from roadevo.scene.texture import Texture
from roadevo.scene.world_map import MapBuffer, build_world_maps


def level0(maps, e=0):
    off, rows, cols, r0, c0 = maps.road_table[e, 0]
    return maps.texels[off : off + rows * cols * 3].reshape(rows, cols, 3).astype(np.float64), int(r0), int(c0)


def flat_ground_scene():
    """The grass road (its noisy side fade included) over a ground of one colour: the map's ground
    term is then exact, and a level-0 texel must equal the mean of the oracle at its sub-samples."""
    grass = texture_scene("grass", "sand")
    flat = np.empty((64, 64, 4), np.float32)
    flat[...] = (0.2, 0.5, 0.7, 1.0)
    return Scene("flat", grass.road, Texture(flat, grass.ground.size_m), grass.sky)


@pytest.mark.parametrize("supersample", [2, 4])
def test_level0_texels_are_the_mean_of_their_subsamples(supersample):
    scene = flat_ground_scene()
    road = random_road(np.random.default_rng(11), 20, 25.0, "right")
    maps = build_world_maps([(scene, road)], supersample=supersample)
    texels, r0, c0 = level0(maps)
    t = float(maps.texel_m[0])
    rng = np.random.default_rng(0)
    i = rng.integers(0, texels.shape[0], 6000)
    j = rng.integers(0, texels.shape[1], 6000)
    offsets = (np.arange(supersample) + 0.5) / supersample
    oy, ox = np.meshgrid(offsets, offsets, indexing="ij")
    wx = ((c0 + j)[:, None] + ox.ravel()[None, :]) * t
    wy = ((r0 + i)[:, None] + oy.ravel()[None, :]) * t
    expected = ground_colour_numpy(scene, road, wx, wy).reshape(len(i), -1, 3).mean(axis=1)
    got = texels[i, j]
    partly_road = np.abs(expected - (0.2, 0.5, 0.7)).max(axis=1) > 1e-6
    assert partly_road.sum() > 200  # the sample crosses road interiors, edges and bare ground
    np.testing.assert_allclose(got, expected, atol=2e-6, rtol=0)  # float32 storage


def test_supersampling_places_road_edges_better():
    # Against a 16 × 16 oracle mean per texel, 2 × 2 sub-samples of the full-resolution road
    # texture err less at the tile edges than one sample of a pre-filtered texture.
    scene = flat_ground_scene()
    road = random_road(np.random.default_rng(12), 20, 25.0, "left")
    maps = {ss: build_world_maps([(scene, road)], supersample=ss) for ss in (1, 2)}
    t = maps[1].texel_m[0]
    texels1, r0, c0 = level0(maps[1])
    rng = np.random.default_rng(1)
    i = rng.integers(0, texels1.shape[0], 4000)
    j = rng.integers(0, texels1.shape[1], 4000)
    off = (np.arange(16) + 0.5) / 16
    oy, ox = np.meshgrid(off, off, indexing="ij")
    truth = ground_colour_numpy(scene, road, ((c0 + j)[:, None] + ox.ravel()) * t, ((r0 + i)[:, None] + oy.ravel()) * t)
    truth = truth.reshape(len(i), -1, 3).mean(axis=1)
    errors = {ss: np.abs(level0(m)[0][i, j] - truth) for ss, m in maps.items()}
    assert errors[2].max() < 0.5 * errors[1].max()
    assert errors[2].mean() < errors[1].mean()


def test_maps_built_into_a_dirty_buffer_equal_fresh_maps():
    rng = np.random.default_rng(3)
    worlds = [(texture_scene("sand", "asphalt2"), random_road(rng, 20, 20.0, "left")),
              (texture_scene("grass", "asphalt1"), random_road(rng, 20, 30.0, "right"))]
    fresh = build_world_maps(worlds)
    buffer = MapBuffer()
    buffer.take(fresh.texels.size + 1000)[:] = np.nan  # garbage a previous generation left
    reused = build_world_maps(worlds, buffer=buffer)
    assert np.shares_memory(reused.texels, buffer.take(1))
    assert reused.texels.tobytes() == fresh.texels.tobytes()
    np.testing.assert_array_equal(reused.road_table, fresh.road_table)
    bigger = build_world_maps(worlds + [(texture_scene("asphalt3", "grass"), random_road(rng, 20, 20.0, "left"))], buffer=buffer)
    assert bigger.texels.size > fresh.texels.size and np.isfinite(bigger.texels).all()


def test_supersample_must_be_a_small_positive_integer():
    worlds = [(texture_scene("sand", "grass"), random_road(np.random.default_rng(0), 20, 20.0, "left"))]
    for bad in (0, 9, 1.5):
        with pytest.raises(ValueError, match="supersample"):
            build_world_maps(worlds, supersample=bad)
