"""The reference renderer: the exact camera image, one ray per pixel.

It is the oracle of the fast sensor and the source of every picture. Three layers:
:func:`_render_frame` draws one frame (serial kernel), :func:`_render_batch` draws
many poses in parallel, :func:`render` validates inputs and allocates. A slow
pure-NumPy twin, :func:`render_pixels_numpy`, recomputes chosen pixels from first
principles for the tests.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from roadevo._jit import njit_parallel, njit_serial
from roadevo.camera.camera import Camera, intersect_ground, pixel_geometry, pixel_rays
from roadevo.scene.road import Road
from roadevo.scene.sampling import candidates_at, composite_point, sky_sample, tile_column_intervals
from roadevo.scene.scenes import Scene


@njit_serial
def _render_row(pose, row, gx, gy, is_sky, saz, sel, ground, gsize, road, tsize, centres, cos_h, sin_h, sky, min_el, out_row):
    """One image row. A row's rays meet the ground along a line, evenly spaced in the column,
    so each tile covers one interval of columns: found once per row, it spares every pixel
    from testing every tile."""
    x0, y0, hd = pose[0], pose[1], pose[2]
    c = math.cos(hd)
    s = math.sin(hd)
    rgb = np.empty(3)
    tmp = np.empty(4)
    width = gx.shape[1]
    first, last = width, -1
    for col in range(width):
        if not is_sky[row, col]:
            first = min(first, col)
            last = col
    n_all = centres.shape[0]
    tiles = np.empty(n_all, np.int64)
    lo = np.empty(n_all, np.int64)
    hi = np.empty(n_all, np.int64)
    cand = np.empty(n_all, np.int64)
    n_row = 0
    if last > first:
        ax = x0 + c * gx[row, first] - s * gy[row, first]
        ay = y0 + s * gx[row, first] + c * gy[row, first]
        bx = x0 + c * gx[row, last] - s * gy[row, last]
        by = y0 + s * gx[row, last] + c * gy[row, last]
        n_row = tile_column_intervals(centres, cos_h, sin_h, tsize, ax, ay, bx, by, float(last - first), first, tiles, lo, hi)
    for col in range(width):
        if is_sky[row, col]:
            az = hd + saz[row, col]
            sky_sample(sky, min_el, az, sel[row, col], rgb)
        else:
            n_c = candidates_at(col, tiles, lo, hi, n_row, cand)
            x = x0 + c * gx[row, col] - s * gy[row, col]
            y = y0 + s * gx[row, col] + c * gy[row, col]
            composite_point(ground, gsize, road, tsize, centres, cos_h, sin_h, cand, n_c, x, y, rgb, tmp)
        for k in range(3):
            out_row[col, k] = rgb[k]


@njit_parallel
def _render_batch(poses, gx, gy, is_sky, saz, sel, ground, gsize, road, tsize, centres, cos_h, sin_h, sky, min_el, out):
    n_frames, height = out.shape[0], out.shape[1]
    for job in numba.prange(n_frames * height):
        f = job // height
        r = job % height
        _render_row(poses[f], r, gx, gy, is_sky, saz, sel, ground, gsize, road, tsize, centres, cos_h, sin_h, sky, min_el, out[f, r])


def render(scene: Scene, road: Road, poses, camera: Camera = Camera()) -> np.ndarray:
    """Camera images (n, height, width, 3), float32 in [0, 1], for poses (n, 3) = (x, y, heading rad)."""
    poses = np.ascontiguousarray(np.atleast_2d(poses), dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != 3 or not np.all(np.isfinite(poses)):
        raise ValueError(f"poses must be finite (n, 3) = (x, y, heading), got shape {poses.shape}")
    g = pixel_geometry(camera)
    out = np.empty((poses.shape[0], camera.height, camera.width, 3), np.float32)
    _render_batch(
        poses, g.ground_x, g.ground_y, g.is_sky, g.sky_azimuth, g.sky_elevation,
        scene.ground.rgba, scene.ground.size_m, scene.road.rgba, road.tile_size,
        road.centres, np.cos(road.headings), np.sin(road.headings),
        scene.sky.rgb, math.radians(scene.sky.min_elevation_deg), out,
    )
    return out


def grid_means(images: np.ndarray, grid: int = 5) -> np.ndarray:
    """Per-cell channel means (n, grid, grid, 3) of images (n, h, w, 3); rows top to bottom."""
    n, h, w, ch = images.shape
    return images.reshape(n, grid, h // grid, grid, w // grid, ch).mean(axis=(2, 4), dtype=np.float64)


# --- the slow oracle ----------------------------------------------------------------------


def _np_bilinear(tex, fr, fc, wrap):
    h, w = tex.shape[:2]
    if not wrap:
        fr = np.clip(fr, 0, h - 1)
        fc = np.clip(fc, 0, w - 1)
    r0 = np.floor(fr).astype(int)
    c0 = np.floor(fc).astype(int)
    if not wrap:
        r0 = np.minimum(r0, h - 2)
        c0 = np.minimum(c0, w - 2)
    tr = (fr - r0)[:, None]
    tc = (fc - c0)[:, None]
    r1, c1 = r0 + 1, c0 + 1
    if wrap:
        r0, r1, c0, c1 = r0 % h, r1 % h, c0 % w, c1 % w
    t = tex.astype(np.float64)
    return (1 - tr) * ((1 - tc) * t[r0, c0] + tc * t[r0, c1]) + tr * ((1 - tc) * t[r1, c0] + tc * t[r1, c1])


def ground_colour_numpy(scene: Scene, road: Road, wx, wy) -> np.ndarray:
    """RGB (n, 3) of the ground plane at world points (wx, wy): the ground texture, then each
    tile covering the point blended 'over' it in drawing order (back to front)."""
    wx = np.asarray(wx, float).ravel()
    wy = np.asarray(wy, float).ravel()
    g = scene.ground
    n_g = g.rgba.shape[0]
    rgb = _np_bilinear(g.rgba[..., :3], wy / g.size_m * n_g - 0.5, wx / g.size_m * g.rgba.shape[1] - 0.5, wrap=True)
    tex = scene.road.rgba
    size = road.tile_size
    for (cx, cy), h in zip(road.centres, road.headings):
        u = math.cos(h) * (wx - cx) + math.sin(h) * (wy - cy)
        v = -math.sin(h) * (wx - cx) + math.cos(h) * (wy - cy)
        inside = (np.abs(u) <= size / 2) & (np.abs(v) <= size / 2)
        if not inside.any():
            continue
        sample = _np_bilinear(tex, (v[inside] / size + 0.5) * tex.shape[0] - 0.5, (u[inside] / size + 0.5) * tex.shape[1] - 0.5, wrap=False)
        a = sample[:, 3:4]
        rgb[inside] = a * sample[:, :3] + (1 - a) * rgb[inside]
    return rgb


def render_pixels_numpy(scene: Scene, road: Road, pose, rows, cols, camera: Camera = Camera()) -> np.ndarray:
    """RGB (n, 3) of the given pixels, recomputed from the camera model in NumPy: the ray, its
    hit on the ground, the ground texture, each covering tile composited in order, or the sky."""
    rows = np.asarray(rows, float) + 0.5
    cols = np.asarray(cols, float) + 0.5
    x0, y0, hd = pose
    rays_robot = pixel_rays(camera, rows, cols)
    gx, gy, sky = intersect_ground(camera, rays_robot)
    c, s = math.cos(hd), math.sin(hd)
    wx = x0 + c * gx - s * gy
    wy = y0 + s * gx + c * gy
    rgb = ground_colour_numpy(scene, road, wx, wy)
    if sky.any():
        world_rays = rays_robot[sky]
        az = hd + np.arctan2(world_rays[:, 1], world_rays[:, 0])
        el = np.arctan2(world_rays[:, 2], np.hypot(world_rays[:, 0], world_rays[:, 1]))
        sk = scene.sky
        min_el = math.radians(sk.min_elevation_deg)
        h_s, w_s = sk.rgb.shape[:2]
        fr = (el - min_el) / (math.pi / 2 - min_el) * h_s - 0.5
        fc = az / (2 * math.pi) * w_s - 0.5
        fr = np.clip(fr, 0, h_s - 1)
        r0 = np.minimum(np.floor(fr).astype(int), h_s - 2)
        c0 = np.floor(fc).astype(int)
        tr = (fr - r0)[:, None]
        tc = (fc - c0)[:, None]
        t = sk.rgb.astype(np.float64)
        c0m, c1m = c0 % w_s, (c0 + 1) % w_s
        rgb[sky] = (1 - tr) * ((1 - tc) * t[r0, c0m] + tc * t[r0, c1m]) + tr * ((1 - tc) * t[r0 + 1, c0m] + tc * t[r0 + 1, c1m])
    return rgb
