"""The fast sensor: the 5×5×3 grid of channel means, without rendering the image.

The camera is fixed on the robot, so what each grid cell sees is a fixed region of
the ground in the robot frame (plus a fixed set of sky directions). Once per camera
that region is cut into *strata*, patches roughly square on the ground (thin rows
near the horizon, larger blocks near the robot); each is replaced by its
pixel-weighted centre, its weight (pixels / cell pixels) and the mip level matching
its footprint. Per step and robot a cell mean is then a short weighted sum of
bilinear samples of the world map (:mod:`roadevo.scene.world_map`) plus the cell's
sky share, read from a per-heading table.

Layers: :func:`sense_one` (serial kernel, one robot), :func:`_sense_batch` (parallel
driver), :meth:`FastSensor.read` (validates, allocates). :func:`sense_numpy` is the
slow twin the tests compare against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numba
import numpy as np

from roadevo._jit import njit_inline, njit_parallel
from roadevo.camera.camera import Camera, pixel_geometry
from roadevo.scene.road import ON_ROAD_RADIUS_M
from roadevo.scene.sampling import sky_sample
from roadevo.scene.sky import Sky
from roadevo.scene.world_map import GROUND_MAP_TEXELS, N_LEVELS, MapBuffer, WorldMaps, build_world_maps, map_bilinear_numpy, map_bilinear_slow


@dataclass(frozen=True)
class SensorPreset:
    """How finely cells are cut into strata (fidelity against speed)."""

    lateral_splits: tuple[int, ...] = (2, 2, 3, 3, 3)
    """Strata across a cell's width, per grid row (top to bottom)."""
    depth_ratio: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0)
    """Depth of a stratum relative to its width (1: square on the ground), per grid row."""
    level_bias: tuple[float, ...] = (-1.0, -1.0, -1.0, -0.5, -0.5)
    """Added to log2(footprint / texel) before rounding to a mip level, per grid row."""
    max_band_rows: int = 40
    """No stratum spans more pixel rows than this."""
    map_supersample: int = 1
    """Samples per side of each level-0 world-map texel (1: one at its centre); see
    :func:`roadevo.scene.world_map.build_world_maps`."""


PRESETS = {
    "precise": SensorPreset(lateral_splits=(4, 6, 6, 6, 6), depth_ratio=(1.0, 1.0, 0.5, 0.5, 0.5),
                            level_bias=(-1.5, -0.5, -0.5, -0.5, -0.5), map_supersample=2),
    "standard": SensorPreset(lateral_splits=(2, 2, 3, 3, 3), depth_ratio=(1.0,) * 5, level_bias=(-1.0, -1.0, -1.0, -0.5, -0.5)),
    "fast": SensorPreset(lateral_splits=(2, 2, 2, 2, 3), depth_ratio=(2.0, 2.0, 1.0, 1.0, 1.0), level_bias=(-1.0,) * 5),
}
"""Named fidelity presets (``benchmarks/fidelity.py`` measures each; docs/performance.md has
the numbers). ``standard`` (460 strata), the evolution default, meets the fidelity contract in
the three colour scenes evolution sees. ``precise`` (about 2,500 strata, a map supersampled
2 × 2) meets it in the Test II texture scenes too, whose grain needs strata half as deep near
the robot and six across every near cell; Test II uses it by default. The error of a cell
falls roughly as the inverse square root of its strata, and a sub-texel map lowers the
largest single errors, made by tile edges and the side fade crossing a near cell. A level
sharper than the footprint measured better far away, where road edges and the far clip
dominate; near the robot, where texture grain dominates, half a level sharper is best."""


@dataclass(frozen=True, eq=False)
class SensorGeometry:
    """Strata of every cell, concatenated: ``cell_start[c]:cell_start[c+1]`` are cell c's."""

    x: np.ndarray
    y: np.ndarray
    weight: np.ndarray
    level: np.ndarray
    cell_start: np.ndarray
    sky_rows: np.ndarray
    """Flattened pixel indices (row-major) of the sky pixels, grouped by cell via ``sky_start``."""
    sky_start: np.ndarray
    cell_pixels: int
    texel_m: float

    def __post_init__(self):
        # The kernel walks strata level by level, so that each level's table entries and texel
        # size are loaded once per frame rather than once per sample (measured 3x faster).
        order = np.argsort(self.level, kind="stable")
        cell = np.repeat(np.arange(self.cell_start.size - 1), np.diff(self.cell_start))
        for name, value in (
            ("kernel_x", self.x[order]), ("kernel_y", self.y[order]), ("kernel_weight", self.weight[order]),
            ("kernel_cell", cell[order].astype(np.int64)),
            ("level_start", np.searchsorted(self.level[order], np.arange(N_LEVELS + 1)).astype(np.int64)),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n_cells(self) -> int:
        return int(self.cell_start.size - 1)

    def level_reach(self, on_road_radius_m: float = ON_ROAD_RADIUS_M) -> np.ndarray:
        """Per mip level, the farthest its strata lie from a robot within ``on_road_radius_m``
        of a tile centre: how far each level of a world map must reach (see ``road_map_box``)."""
        dist = np.hypot(self.x, self.y)
        reach = np.zeros(N_LEVELS)
        np.maximum.at(reach, self.level, dist)
        return reach + on_road_radius_m

    @property
    def n_strata(self) -> int:
        return int(self.x.size)


@lru_cache(maxsize=16)
def sensor_geometry(camera: Camera = Camera(), preset: SensorPreset | None = None, texel_m: float = 2.56 / GROUND_MAP_TEXELS) -> SensorGeometry:
    """Cut every grid cell into strata (NumPy, once per camera and preset; default: standard)."""
    preset = PRESETS["standard"] if preset is None else preset
    g = pixel_geometry(camera)
    n = camera.grid
    ch, cw = camera.height // n, camera.width // n
    xs, ys, ws, ls, starts = [], [], [], [], [0]
    sky_idx, sky_start = [], [0]
    # Ground line of a pixel row: constant forward distance; its depth extent from the rows' neighbours.
    row_x = np.where(g.is_sky, np.nan, g.ground_x)
    for gr in range(n):
        for gc in range(n):
            r0, c0 = gr * ch, gc * cw
            block_sky = g.is_sky[r0 : r0 + ch, c0 : c0 + cw]
            rr, cc = np.nonzero(block_sky)
            sky_idx.extend(((rr + r0) * camera.width + (cc + c0)).tolist())
            sky_start.append(len(sky_idx))
            splits = preset.lateral_splits[gr]
            ratio = preset.depth_ratio[gr]
            bias = preset.level_bias[gr]
            rows = [r for r in range(r0 + ch - 1, r0 - 1, -1) if not g.is_sky[r, c0 : c0 + cw].all()]  # near to far
            i = 0
            while i < len(rows):
                # grow a band of rows until its depth reaches depth_ratio × (cell width / lateral_splits)
                band = [rows[i]]
                i += 1
                while i < len(rows) and len(band) < preset.max_band_rows:
                    xs_band = row_x[band + [rows[i]], c0 : c0 + cw]
                    width = np.nanmax(g.ground_y[band[0], c0 : c0 + cw]) - np.nanmin(g.ground_y[band[0], c0 : c0 + cw])
                    depth = np.nanmax(xs_band) - np.nanmin(xs_band)
                    if depth > ratio * width / splits:
                        break
                    band.append(rows[i])
                    i += 1
                bounds = np.linspace(c0, c0 + cw, splits + 1).round().astype(int)
                for a, b in zip(bounds[:-1], bounds[1:]):
                    sub_sky = g.is_sky[band, a:b]
                    if sub_sky.all():
                        continue
                    px = g.ground_x[band, a:b][~sub_sky]
                    py = g.ground_y[band, a:b][~sub_sky]
                    count = px.size
                    # footprint: depth from the band's row spacing, width from the columns
                    top, bottom = min(band), max(band)
                    depth = _row_depth_extent(camera, top, bottom)
                    width = (np.max(py) - np.min(py)) * (b - a) / max(b - a - 1, 1)
                    footprint = math.sqrt(max(depth, 1e-9) * max(width, 1e-9))
                    level = int(np.clip(np.round(math.log2(footprint / texel_m) + bias), 0, N_LEVELS - 1))
                    xs.append(px.mean())
                    ys.append(py.mean())
                    ws.append(count / (ch * cw))
                    ls.append(level)
            starts.append(len(xs))
    return SensorGeometry(
        np.array(xs), np.array(ys), np.array(ws), np.array(ls, np.int64), np.array(starts, np.int64),
        np.array(sky_idx, np.int64), np.array(sky_start, np.int64), ch * cw, texel_m,
    )


def _row_depth_extent(camera: Camera, top: int, bottom: int) -> float:
    """Ground depth covered by pixel rows top..bottom (edges, not centres), clipped at the far plane."""
    from roadevo.camera.camera import intersect_ground, pixel_rays

    rays = pixel_rays(camera, np.array([float(top), bottom + 1.0]), np.array([camera.width / 2, camera.width / 2]))
    gx, _, sky = intersect_ground(camera, rays)
    far_x = camera.far_m
    x_top = far_x if sky[0] else gx[0]
    return float(abs(x_top - gx[1]))


HEADING_BINS = 1440
"""Sky table resolution: 0.25° of heading."""


@njit_parallel
def _sky_table(sky, min_el, azimuth, elevation, sky_idx, sky_start, cell_pixels, out):
    n_bins = out.shape[0]
    for b in numba.prange(n_bins):
        heading = 2 * math.pi * b / n_bins
        rgb = np.empty(3)
        for c in range(sky_start.shape[0] - 1):
            acc0 = 0.0
            acc1 = 0.0
            acc2 = 0.0
            for p in range(sky_start[c], sky_start[c + 1]):
                idx = sky_idx[p]
                sky_sample(sky, min_el, heading + azimuth[idx], elevation[idx], rgb)
                acc0 += rgb[0]
                acc1 += rgb[1]
                acc2 += rgb[2]
            out[b, c, 0] = acc0 / cell_pixels
            out[b, c, 1] = acc1 / cell_pixels
            out[b, c, 2] = acc2 / cell_pixels


@lru_cache(maxsize=16)
def sky_table(sky: Sky, camera: Camera = Camera(), preset: SensorPreset | None = None) -> np.ndarray:
    """(HEADING_BINS + 1, cells, 3): each cell's sky pixels summed and divided by the cell's pixel
    count, for headings 0..360° (last row = first, for interpolation without a wrap)."""
    geo = sensor_geometry(camera, preset)
    g = pixel_geometry(camera)
    out = np.empty((HEADING_BINS, geo.cell_start.size - 1, 3))
    _sky_table(sky.rgb, math.radians(sky.min_elevation_deg), g.sky_azimuth.ravel(), g.sky_elevation.ravel(),
               geo.sky_rows, geo.sky_start, float(geo.cell_pixels), out)
    return np.concatenate([out, out[:1]])


class SensorTables(NamedTuple):
    """What the sensor kernel reads besides the world maps, as one bundle (see
    :class:`roadevo.scene.world_map.WorldMaps`): the strata sorted by mip level
    (``level_start[L]:level_start[L+1]`` are level L's), each with its robot-frame centre
    (kx, ky), weight kw and cell kcell, and the sky's share per world: ``sky_tabs[sky_of_world[e]]``
    (heading bins × cells × 3)."""

    kx: np.ndarray
    ky: np.ndarray
    kw: np.ndarray
    kcell: np.ndarray
    level_start: np.ndarray
    sky_tabs: np.ndarray
    sky_of_world: np.ndarray


@njit_inline
def sense_one(maps, tables, e, x, y, heading, out):
    """Raw channel means (cells, 3) seen by one robot at (x, y, heading) in world e, from its
    :class:`WorldMaps` ``maps`` and the :class:`SensorTables` ``tables``; the sky's share is
    interpolated between heading bins."""
    texels, road_table, ground_table = maps.texels, maps.road_table, maps.ground_table
    kx, ky, kw, kcell, level_start = tables.kx, tables.ky, tables.kw, tables.kcell, tables.level_start
    texel_m = maps.texel_m[e]
    sky_tab = tables.sky_tabs[tables.sky_of_world[e]]
    c = math.cos(heading)
    s = math.sin(heading)
    n_bins = sky_tab.shape[0] - 1
    h = heading / (2 * math.pi)
    h = (h - math.floor(h)) * n_bins
    b = min(int(h), n_bins - 1)
    t = h - b
    for cell in range(out.shape[0]):
        for k in range(3):
            out[cell, k] = (1 - t) * sky_tab[b, cell, k] + t * sky_tab[b + 1, cell, k]
    for level in range(level_start.shape[0] - 1):
        off = road_table[e, level, 0]
        rows = road_table[e, level, 1]
        cols = road_table[e, level, 2]
        r0 = road_table[e, level, 3]
        c0 = road_table[e, level, 4]
        inv = 1.0 / (texel_m * (1 << level))
        for k in range(level_start[level], level_start[level + 1]):
            wx = x + c * kx[k] - s * ky[k]
            wy = y + s * kx[k] + c * ky[k]
            fc = wx * inv - 0.5
            fr = wy * inv - 0.5
            j0 = int(math.floor(fc))
            i0 = int(math.floor(fr))
            ri = i0 - r0
            cj = j0 - c0
            w = kw[k]
            cell = kcell[k]
            if ri >= 0 and ri + 1 < rows and cj >= 0 and cj + 1 < cols:
                tc = fc - j0
                tr = fr - i0
                w00 = (1 - tr) * (1 - tc) * w
                w01 = (1 - tr) * tc * w
                w10 = tr * (1 - tc) * w
                w11 = tr * tc * w
                p = off + (ri * cols + cj) * 3
                q = p + cols * 3
                out[cell, 0] += w00 * texels[p] + w01 * texels[p + 3] + w10 * texels[q] + w11 * texels[q + 3]
                out[cell, 1] += w00 * texels[p + 1] + w01 * texels[p + 4] + w10 * texels[q + 1] + w11 * texels[q + 4]
                out[cell, 2] += w00 * texels[p + 2] + w01 * texels[p + 5] + w10 * texels[q + 2] + w11 * texels[q + 5]
            else:  # off the road map (robot far from the road): taps from the periodic ground
                r, g, bb = map_bilinear_slow(texels, road_table, ground_table, inv, e, level, wx, wy)
                out[cell, 0] += w * r
                out[cell, 1] += w * g
                out[cell, 2] += w * bb


@njit_parallel
def _sense_batch(maps, tables, world, poses, out):
    for i in numba.prange(poses.shape[0]):
        sense_one(maps, tables, world[i], poses[i, 0], poses[i, 1], poses[i, 2], out[i])


def build_sensor_maps(worlds, camera: Camera = Camera(), preset: SensorPreset | str = "standard", buffer: MapBuffer | None = None) -> WorldMaps:
    """World maps sized for the strata of this camera and preset (into ``buffer`` if given)."""
    preset = PRESETS[preset] if isinstance(preset, str) else preset
    texel = worlds[0][0].ground.size_m / GROUND_MAP_TEXELS
    return build_world_maps(worlds, sensor_geometry(camera, preset, texel).level_reach(), preset.map_supersample, buffer)


class FastSensor:
    """Grid means for a batch of robots in a set of worlds (maps + their skies)."""

    def __init__(self, maps: WorldMaps, skies: list[Sky], camera: Camera = Camera(), preset: SensorPreset | str = "standard"):
        self.preset = PRESETS[preset] if isinstance(preset, str) else preset
        self.camera = camera
        self.maps = maps
        unique = {}
        self.sky_of_world = np.array([unique.setdefault(id(s), len(unique)) for s in skies], np.int64)
        if self.sky_of_world.size != maps.n_worlds:
            raise ValueError(f"one sky per world expected: {len(skies)} skies for {maps.n_worlds} worlds")
        by_id = {id(s): s for s in skies}
        self.sky_tables = np.stack([sky_table(by_id[k], camera, self.preset) for k in unique])
        texel = float(maps.texel_m[0])
        if not np.allclose(maps.texel_m, texel):
            raise ValueError("all worlds of one sensor must share the map texel size")
        self.geometry = sensor_geometry(camera, self.preset, texel)
        g = self.geometry
        self.tables = SensorTables(g.kernel_x, g.kernel_y, g.kernel_weight, g.kernel_cell, g.level_start, self.sky_tables, self.sky_of_world)

    def read(self, world: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """Raw channel means (n, grid*grid, 3) for robots in worlds ``world`` (n,) at ``poses`` (n, 3)."""
        world = np.ascontiguousarray(world, dtype=np.int64)
        poses = np.ascontiguousarray(np.atleast_2d(poses), dtype=np.float64)
        if poses.shape != (world.size, 3):
            raise ValueError(f"poses must be (n, 3) matching world (n,), got {poses.shape} and {world.shape}")
        if world.size and (world.min() < 0 or world.max() >= self.maps.n_worlds):
            raise ValueError(f"world indices must be in [0, {self.maps.n_worlds})")
        out = np.empty((world.size, self.geometry.n_cells, 3))
        _sense_batch(self.maps, self.tables, world, poses, out)
        return out


def sense_numpy(sensor: FastSensor, e: int, pose) -> np.ndarray:
    """Slow NumPy twin of :func:`sense_one` for one robot: (cells, 3)."""
    g = sensor.geometry
    x0, y0, hd = pose
    c, s = math.cos(hd), math.sin(hd)
    wx = x0 + c * g.x - s * g.y
    wy = y0 + s * g.x + c * g.y
    samples = np.empty((g.n_strata, 3))
    for level in np.unique(g.level):
        sel = g.level == level
        samples[sel] = map_bilinear_numpy(sensor.maps, e, int(level), wx[sel], wy[sel])
    tab = sensor.sky_tables[sensor.sky_of_world[e]]
    n_bins = tab.shape[0] - 1
    h = (hd / (2 * math.pi)) % 1.0 * n_bins
    b = min(int(h), n_bins - 1)
    t = h - b
    out = (1 - t) * tab[b] + t * tab[b + 1]
    cells = np.repeat(np.arange(g.cell_start.size - 1), np.diff(g.cell_start))
    np.add.at(out, cells, g.weight[:, None] * samples)
    return out
