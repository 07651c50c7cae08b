"""The OpenGL baseline draws the same image as the reference ray-caster.

Two independent implementations (rasterised quads with hardware texture filtering and
blending, against per-pixel rays in float64) agreeing to ~1e-5 on average is the check of
both. Bounds measured with Mesa 22.3 llvmpipe (float32 framebuffer): mean |diff| ≈ 5e-6,
grid max ≈ 3e-5, a handful of single pixels off on tile ends where a pixel centre falls on
the edge; the bounds leave 20-40× margin. Skipped when moderngl or an EGL/GL context is
not available.
"""

import subprocess
import sys

import numpy as np
import pytest

from roadevo.camera.camera import Camera, pixel_geometry
from roadevo.camera.render import grid_means, render
from roadevo.errors import OptionalDependencyError, RoadevoError
from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene

MEAN_ABS_BOUND = 2e-4
GRID_MAX_BOUND = 1e-3
BAD_PIXEL = 0.01
BAD_PIXEL_FRACTION = 1e-3  # tile-edge pixels only (measured: ≤ 1 pixel in 50,000 per frame)


@pytest.fixture(scope="module")
def road():
    return random_road(np.random.default_rng(11), 20)


@pytest.fixture(scope="module")
def poses(road):
    """On the road at several headings, off it looking back, and far from the origin (float32)."""
    c, h = road.centres, road.headings
    return np.array([
        [0.0, 0.0, 0.0],
        [c[3, 0], c[3, 1] + 0.3, h[3] + 0.45],
        [c[9, 0], c[9, 1], h[9] - 0.5],
        [c[15, 0], c[15, 1] - 0.2, h[15] + np.pi],
        [-3.0, 2.0, -0.8],
        [1000.3, -700.7, 2.0],
    ])


def _renderer(scene, road, **kw):
    pytest.importorskip("moderngl")
    from roadevo.camera.opengl import OpenGLRenderer

    try:
        return OpenGLRenderer(scene, road, **kw)
    except OptionalDependencyError as e:
        pytest.skip(f"no OpenGL context: {e}")


@pytest.mark.parametrize("number", [1, 2, 3])
def test_image_and_grid_match_reference(number, road, poses):
    scene = colour_scene(number)
    with _renderer(scene, road) as gl:
        image = gl.render(poses)
        grid = gl.grid(poses)
    ref = render(scene, road, poses)
    assert image.shape == ref.shape and image.dtype == np.float32
    diff = np.abs(image - ref)
    assert diff.mean() < MEAN_ABS_BOUND
    assert (diff.max(axis=-1) > BAD_PIXEL).mean() < BAD_PIXEL_FRACTION
    assert grid.shape == (len(poses), 5, 5, 3)
    assert np.abs(grid - grid_means(ref)).max() < GRID_MAX_BOUND
    # grid() averages exactly what render() reads back (row order included).
    np.testing.assert_allclose(grid, grid_means(image), atol=1e-6)


def test_sky_pass_covers_every_sky_pixel(road, poses):
    """Past the far distance the ground is discarded and the (scissored) sky pass must cover
    what is left: no pixel near the boundary may keep the black clear colour."""
    scene = colour_scene(1)
    with _renderer(scene, road) as gl:
        image = gl.render(poses)
    ref = render(scene, road, poses)
    is_sky = pixel_geometry(Camera()).is_sky
    boundary = np.flatnonzero(is_sky.any(axis=1)).max()
    band = slice(0, boundary + 6)
    assert image[:, band].min() > 0.03  # the darkest texel (L = 0.2 less the grain's 0.14) is 0.06; the clear colour is 0
    assert np.abs(image[:, band] - ref[:, band]).mean() < MEAN_ABS_BOUND


def test_other_camera_matches_reference(road, poses):
    cam = Camera(pitch_deg=10.0, hfov_deg=70.0, forward_offset_m=0.2, mount_height_m=0.6)
    scene = colour_scene(2)
    with _renderer(scene, road, camera=cam) as gl:
        image = gl.render(poses[:3])
    assert np.abs(image - render(scene, road, poses[:3], cam)).mean() < MEAN_ABS_BOUND


def test_rgba8_framebuffer_is_quantised_reference(road, poses):
    scene = colour_scene(3)
    with _renderer(scene, road, framebuffer="rgba8") as gl:
        image = gl.render(poses[:3])
        grid = gl.grid(poses[:3])
        frames = [f.copy() for f in gl.iter_frames(poses[:1])]
    ref = render(scene, road, poses[:3])
    assert frames[0].dtype == np.uint8
    assert np.abs(image - ref).mean() < 2e-3  # rounding to 1/255 costs ~1e-3 on average
    assert np.abs(grid - grid_means(ref)).max() < 2e-3
    np.testing.assert_allclose(grid, grid_means(image), atol=1e-6)


def test_bad_arguments(road):
    from roadevo.camera.opengl import OpenGLRenderer

    with pytest.raises(ValueError, match="framebuffer"):
        OpenGLRenderer(colour_scene(1), road, framebuffer="f16")  # checked before any context is made
    with _renderer(colour_scene(1), road) as gl:
        with pytest.raises(ValueError, match="poses"):
            gl.grid(np.zeros((2, 2)))
        with pytest.raises(ValueError, match="poses"):
            gl.render([[0.0, np.nan, 0.0]])


def test_missing_moderngl_names_the_install(monkeypatch, road):
    from roadevo.camera import opengl

    monkeypatch.setitem(sys.modules, "moderngl", None)  # makes `import moderngl` raise ImportError
    with pytest.raises(OptionalDependencyError, match=r"pip install roadevo\[opengl\]") as info:
        opengl.OpenGLRenderer(colour_scene(1), road)
    assert isinstance(info.value, RoadevoError) and isinstance(info.value, ImportError)
    assert "libegl1" in str(info.value)


def test_importing_does_not_import_moderngl():
    code = "import sys, roadevo, roadevo.camera.opengl; assert 'moderngl' not in sys.modules, 'moderngl imported eagerly'"
    subprocess.run([sys.executable, "-c", code], check=True)
