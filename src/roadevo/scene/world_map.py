"""World colour maps: the composited road and ground as one mip-mapped image per world.

The fast sensor never renders; it reads area means of the ground from these maps.
World texel (i, j) at level L covers [j, j+1) × [i, i+1) · 2^L · ``texel_m``
(columns along world x, rows along y). A world's map holds a box around its road
(aligned to the ground texture's period) and, outside it, the periodic ground
pyramid — so the lookup is defined everywhere and the two agree at the seam.

Many worlds are packed into one flat float32 array with tables of offsets, the form
in which the Numba engine takes them.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numba
import numpy as np

from roadevo._jit import njit_inline, njit_parallel, njit_serial
from roadevo.scene.road import Road
from roadevo.scene.sampling import candidates_at, composite_tiles, tile_column_intervals
from roadevo.scene.scenes import Scene
from roadevo.scene.texture import Texture

GROUND_MAP_TEXELS = 128
"""Map texels per ground-texture period: 2.56 m / 128 = 2 cm per texel at level 0."""
N_LEVELS = 8
"""Mip levels 0..7; level 7 texels are one ground period wide (its mean)."""


class WorldMaps(NamedTuple):
    """Mip-mapped colour maps of ``n`` worlds packed for the Numba kernels, which take the
    bundle whole (a module-level ``NamedTuple``: Numba reads its fields by name and caches
    the compiled kernels on disk across processes).

    ``road_table[e, L] = (offset, rows, cols, row0, col0)`` places world e's road map at level L
    in ``texels`` (row-major RGB); ``ground_table[e, L] = (offset, side)`` its periodic ground.
    ``texel_m[e]`` is the size of a level-0 texel.

    Texel values are float32 numbers (every store rounds to float32) held in a float64 array:
    the conversion is exact, so the bits are those of float32 storage, and the sensor's inner
    loop is spared twelve float32-to-float64 conversions per stratum (the engine measured about
    a third faster, for twice the memory; docs/performance.md).
    """

    texels: np.ndarray
    road_table: np.ndarray
    ground_table: np.ndarray
    texel_m: np.ndarray

    @property
    def n_worlds(self) -> int:
        return int(self.road_table.shape[0])

    @property
    def nbytes(self) -> int:
        return int(self.texels.nbytes)


@lru_cache(maxsize=128)
def ground_pyramid(ground: Texture, n: int = GROUND_MAP_TEXELS) -> tuple[np.ndarray, ...]:
    """Box-filtered levels (n >> L, n >> L, 3) of a ground texture resampled to n×n per period."""
    rgb = ground.rgba[..., :3].astype(np.float64)
    h, w = rgb.shape[:2]
    if h % n == 0 and w % n == 0:
        base = rgb.reshape(n, h // n, n, w // n, 3).mean(axis=(1, 3))
    else:
        from PIL import Image

        base = np.stack(
            [np.asarray(Image.fromarray(rgb[..., k].astype(np.float32), mode="F").resize((n, n), Image.BOX)) for k in range(3)],
            axis=-1,
        ).astype(np.float64)
    levels = [base]
    while levels[-1].shape[0] > 1 and len(levels) < N_LEVELS:
        a = levels[-1]
        m = a.shape[0] // 2
        levels.append(a.reshape(m, 2, m, 2, 3).mean(axis=(1, 3)))
    while len(levels) < N_LEVELS:
        levels.append(levels[-1])
    return tuple(np.ascontiguousarray(l, dtype=np.float32) for l in levels)


def default_level_reach(texel_m: float) -> np.ndarray:
    """A generous reach per level (metres beyond the tile centres) for when no sensor says better."""
    return 1.0 + 48 * texel_m * 2.0 ** np.arange(N_LEVELS)


@lru_cache(maxsize=128)
def _road_texture_at_map_resolution(road: Texture, texel_m: float) -> np.ndarray:
    """The road texture box-filtered (with premultiplied alpha) down to about the map's texel
    size, as a mip level would be: one sample per map texel then sees every texel of it."""
    rgba = road.rgba.astype(np.float64)
    factor = int(round(texel_m * rgba.shape[1] / road.size_m))
    if factor < 2 or rgba.shape[0] % factor or rgba.shape[1] % factor:
        return road.rgba
    h, w = rgba.shape[0] // factor, rgba.shape[1] // factor
    alpha = rgba[..., 3].reshape(h, factor, w, factor).mean(axis=(1, 3))
    premult = (rgba[..., :3] * rgba[..., 3:]).reshape(h, factor, w, factor, 3).mean(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        rgb = np.where(alpha[..., None] > 0, premult / alpha[..., None], rgba[..., :3].reshape(h, factor, w, factor, 3).mean(axis=(1, 3)))
    out = np.ascontiguousarray(np.dstack([rgb, alpha]), dtype=np.float32)
    out.setflags(write=False)  # cached and shared by every map built from this texture
    return out


def road_map_box(road: Road, texel_m: float, level: int, reach_m: float, block: int = GROUND_MAP_TEXELS):
    """(row0, col0, rows, cols) of level ``level`` of a road map, in that level's texels: a box
    around every tile centre widened by ``reach_m`` and aligned to the ground period (``block``
    level-0 texels). The sensor asks for the reach its level-L strata need from a robot on the
    road, so that its fast path (all taps inside the road map) is the only one taken there."""
    reach = max(reach_m, math.sqrt(0.5) * road.tile_size) + 2 * texel_m * 2**level
    lo = road.centres.min(axis=0) - reach
    hi = road.centres.max(axis=0) + reach
    period = block * texel_m
    c0, r0 = (np.floor(lo / period).astype(int) * block).tolist()
    c1, r1 = (np.ceil(hi / period).astype(int) * block).tolist()
    return r0 >> level, c0 >> level, (r1 - r0) >> level, (c1 - c0) >> level


@njit_serial
def _fill_road_level0(out, row0, col0, texel_m, ground0, road_tex, tile_size, centres, cos_h, sin_h, supersample):
    """Level 0 of a road map: the tiles composited over the ground pyramid's level 0 (an exact
    box mean). With ``supersample`` 1, one sample at each texel centre of a road texture already
    filtered to map resolution; with ``supersample`` s, the mean of s × s samples per texel of the
    full-resolution road texture, which places tile edges and the noisy side fade to a sub-texel
    (the ground under a sub-sample is still its texel's box mean). Sub-sample offsets
    (k + 0.5) / s are exact binary fractions, so s = 1 keeps the bits of the single-sample map.
    Texels are stored rounded to float32 values, in float64 (see :class:`WorldMaps`)."""
    rows, cols = out.shape[0], out.shape[1]
    n = ground0.shape[0]
    n_all = centres.shape[0]
    tiles = np.empty(n_all, np.int64)
    lo = np.empty(n_all, np.int64)
    hi = np.empty(n_all, np.int64)
    cand = np.empty(n_all, np.int64)
    rgb = np.empty(3)
    tmp = np.empty(4)
    ss = supersample
    share = 1.0 / (ss * ss)
    out[:] = 0.0
    for i in range(rows):
        gi = (row0 + i) & (n - 1)
        for si in range(ss):
            y = (row0 + i + (si + 0.5) / ss) * texel_m
            xa = (col0 + 0.5 / ss) * texel_m
            xb = (col0 + cols - 0.5 / ss) * texel_m
            n_row = tile_column_intervals(centres, cos_h, sin_h, tile_size, xa, y, xb, y, float(cols * ss - 1), 0, tiles, lo, hi)
            for j in range(cols):
                gj = (col0 + j) & (n - 1)
                for sj in range(ss):
                    n_c = candidates_at(j * ss + sj, tiles, lo, hi, n_row, cand) if n_row else 0
                    if n_c == 0:
                        for k in range(3):
                            out[i, j, k] += share * ground0[gi, gj, k]
                    else:
                        x = (col0 + j + (sj + 0.5) / ss) * texel_m
                        transmit = composite_tiles(road_tex, tile_size, centres, cos_h, sin_h, cand, n_c, x, y, rgb, tmp)
                        for k in range(3):
                            out[i, j, k] += share * (rgb[k] + transmit * ground0[gi, gj, k])
        for j in range(cols):
            for k in range(3):
                out[i, j, k] = np.float32(out[i, j, k])


@njit_serial
def _next_level(src, src_r0, src_c0, ground, dst, dst_r0, dst_c0):
    """Level L+1 from level L: 2×2 box means where ``src`` covers, the ground pyramid's level L+1 elsewhere."""
    side = ground.shape[0]
    for i in range(dst.shape[0]):
        si = 2 * (dst_r0 + i) - src_r0
        for j in range(dst.shape[1]):
            sj = 2 * (dst_c0 + j) - src_c0
            if si >= 0 and si + 1 < src.shape[0] and sj >= 0 and sj + 1 < src.shape[1]:
                for k in range(3):  # float32 sums, as when the texels were stored as float32
                    total = np.float32(src[si, sj, k]) + np.float32(src[si, sj + 1, k]) + np.float32(src[si + 1, sj, k]) + np.float32(src[si + 1, sj + 1, k])
                    dst[i, j, k] = np.float32(0.25 * total)
            else:
                gi = (dst_r0 + i) & (side - 1)
                gj = (dst_c0 + j) & (side - 1)
                for k in range(3):
                    dst[i, j, k] = ground[gi, gj, k]


@njit_parallel
def _build_maps(texels, road_table, texel_m, ground_table, road_texes, road_tex_index, tile_sizes, centres_all, cos_all, sin_all, tile_start, supersample):
    for e in numba.prange(road_table.shape[0]):
        off, rows, cols, r0, c0 = road_table[e, 0]
        g_off, g_n = ground_table[e, 0]
        ground0 = texels[g_off : g_off + g_n * g_n * 3].reshape((g_n, g_n, 3))
        level0 = texels[off : off + rows * cols * 3].reshape((rows, cols, 3))
        a, b = tile_start[e], tile_start[e + 1]
        _fill_road_level0(level0, r0, c0, texel_m[e], ground0, road_texes[road_tex_index[e]], tile_sizes[e], centres_all[a:b], cos_all[a:b], sin_all[a:b], supersample)
        for L in range(1, road_table.shape[1]):
            o1, h1, w1, r1, c1 = road_table[e, L - 1]
            o2, h2, w2, r2, c2 = road_table[e, L]
            go, gn = ground_table[e, L]
            _next_level(texels[o1 : o1 + h1 * w1 * 3].reshape((h1, w1, 3)), r1, c1,
                        texels[go : go + gn * gn * 3].reshape((gn, gn, 3)),
                        texels[o2 : o2 + h2 * w2 * 3].reshape((h2, w2, 3)), r2, c2)


class MapBuffer:
    """Reusable storage for the texels of successive world maps.

    An evolution builds new maps every generation; writing them into the same memory spares
    the operating system from handing out (and zeroing) tens of megabytes of fresh pages each
    time: 15-20 ms of a generation's 55-75 ms of map building (``python
    benchmarks/engine_speed.py --maps``), and its slowest outliers. Maps built
    into a buffer are valid until the next build into it: the caller owns that rule
    (:func:`roadevo.evolution.run.evolve` builds one generation's maps at a time). Every texel
    of a map is written by its build, so its contents never depend on what the buffer held.
    """

    def __init__(self):
        self._data = np.empty(0, np.float64)

    def take(self, size: int) -> np.ndarray:
        """A float64 view of ``size`` elements, growing the storage (by 25 % headroom) if needed."""
        if size > self._data.size:
            self._data = np.empty(int(size * 1.25), np.float64)
        return self._data[:size]


def build_world_maps(worlds: list[tuple[Scene, Road]], level_reach_m: np.ndarray | None = None, supersample: int = 1,
                     buffer: MapBuffer | None = None) -> WorldMaps:
    """Mip-mapped colour maps for each (scene, road), built in parallel over worlds.

    ``level_reach_m[L]``: how far beyond the tile centres level L must extend (see
    :func:`road_map_box`); the fast sensor supplies it, a generous default otherwise.
    ``supersample``: samples per level-0 texel side (see :func:`_fill_road_level0`).
    ``buffer``: where to put the texels (see :class:`MapBuffer`); fresh memory if None.
    """
    if not (isinstance(supersample, int) and 1 <= supersample <= 8):
        raise ValueError(f"supersample must be an integer in [1, 8], got {supersample!r}")
    if not worlds:
        raise ValueError("build_world_maps needs at least one world")
    n = len(worlds)
    road_table = np.zeros((n, N_LEVELS, 5), np.int64)
    ground_table = np.zeros((n, N_LEVELS, 2), np.int64)
    texel_m = np.array([scene.ground.size_m / GROUND_MAP_TEXELS for scene, _ in worlds])
    # every distinct ground pyramid and road texture once (worlds share scenes)
    grounds: dict[int, int] = {}
    pyramids = []
    road_ids: dict[int, int] = {}
    road_texes = []
    road_tex_index = np.empty(n, np.int64)
    for e, (scene, _) in enumerate(worlds):
        if id(scene.ground) not in grounds:
            grounds[id(scene.ground)] = len(pyramids)
            pyramids.append(ground_pyramid(scene.ground))
        if id(scene.road) not in road_ids:
            road_ids[id(scene.road)] = len(road_texes)
            road_texes.append(scene.road.rgba if supersample > 1 else _road_texture_at_map_resolution(scene.road, scene.ground.size_m / GROUND_MAP_TEXELS))
        road_tex_index[e] = road_ids[id(scene.road)]
    size = 0
    pyramid_tables = []
    for levels in pyramids:
        table = []
        for level in levels:
            table.append((size, level.shape[0]))
            size += level.size
        pyramid_tables.append(table)
    for e, (scene, road) in enumerate(worlds):
        ground_table[e] = pyramid_tables[grounds[id(scene.ground)]]
        reach = default_level_reach(texel_m[e]) if level_reach_m is None else np.maximum.accumulate(level_reach_m)
        for L in range(N_LEVELS):
            r0, c0, rows, cols = road_map_box(road, texel_m[e], L, float(reach[L]))
            road_table[e, L] = (size, rows, cols, r0, c0)
            size += rows * cols * 3
    texels = np.empty(size, np.float64) if buffer is None else buffer.take(size)
    for levels, table in zip(pyramids, pyramid_tables):
        for level, (offset, _) in zip(levels, table):
            texels[offset : offset + level.size] = level.ravel()
    tile_start = np.zeros(n + 1, np.int64)
    tile_start[1:] = np.cumsum([road.n_tiles for _, road in worlds])
    centres_all = np.concatenate([road.centres for _, road in worlds])
    headings_all = np.concatenate([road.headings for _, road in worlds])
    tile_sizes = np.array([road.tile_size for _, road in worlds])
    _build_maps(
        texels, road_table, texel_m, ground_table, numba.typed.List(road_texes), road_tex_index,
        tile_sizes, centres_all, np.cos(headings_all), np.sin(headings_all), tile_start, supersample,
    )
    return WorldMaps(texels, road_table, ground_table, texel_m)


@njit_inline
def map_fetch(texels, road_table, ground_table, e, level, gi, gj):
    """Flat index of world texel (gi, gj) at ``level`` of world e: in its road map if inside,
    else in its periodic ground (whose side is a power of two)."""
    rows = road_table[e, level, 1]
    cols = road_table[e, level, 2]
    ri = gi - road_table[e, level, 3]
    cj = gj - road_table[e, level, 4]
    if ri >= 0 and ri < rows and cj >= 0 and cj < cols:
        return road_table[e, level, 0] + (ri * cols + cj) * 3
    side = ground_table[e, level, 1]
    return ground_table[e, level, 0] + ((gi & (side - 1)) * side + (gj & (side - 1))) * 3


@njit_inline
def _floor_int(v):
    return int(math.floor(v))  # llvm.floor: branch-free, unlike int() and a sign test


@njit_serial
def map_bilinear_slow(texels, road_table, ground_table, inv_texel, e, level, x, y):
    """Bilinear RGB at world (x, y) from mip ``level`` of world e (texels ``1 / inv_texel`` m
    wide), each tap from the road map or, outside it, the periodic ground."""
    fc = x * inv_texel - 0.5
    fr = y * inv_texel - 0.5
    j0 = _floor_int(fc)
    i0 = _floor_int(fr)
    tc = fc - j0
    tr = fr - i0
    p00 = map_fetch(texels, road_table, ground_table, e, level, i0, j0)
    p01 = map_fetch(texels, road_table, ground_table, e, level, i0, j0 + 1)
    p10 = map_fetch(texels, road_table, ground_table, e, level, i0 + 1, j0)
    p11 = map_fetch(texels, road_table, ground_table, e, level, i0 + 1, j0 + 1)
    w00 = (1 - tr) * (1 - tc)
    w01 = (1 - tr) * tc
    w10 = tr * (1 - tc)
    w11 = tr * tc
    return (
        w00 * texels[p00] + w01 * texels[p01] + w10 * texels[p10] + w11 * texels[p11],
        w00 * texels[p00 + 1] + w01 * texels[p01 + 1] + w10 * texels[p10 + 1] + w11 * texels[p11 + 1],
        w00 * texels[p00 + 2] + w01 * texels[p01 + 2] + w10 * texels[p10 + 2] + w11 * texels[p11 + 2],
    )


def map_bilinear_numpy(maps: WorldMaps, e: int, level: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """NumPy twin of the sensor's map sampling (fast path and :func:`map_bilinear_slow`) for arrays of points: (n, 3) float64."""
    t = maps.texel_m[e] * 2**level
    fc = np.asarray(x) / t - 0.5
    fr = np.asarray(y) / t - 0.5
    j0 = np.floor(fc).astype(np.int64)
    i0 = np.floor(fr).astype(np.int64)
    tc = (fc - j0)[:, None]
    tr = (fr - i0)[:, None]
    off, rows, cols, r0, c0 = maps.road_table[e, level]
    g_off, side = maps.ground_table[e, level]
    road = maps.texels[off : off + rows * cols * 3].reshape(rows, cols, 3).astype(np.float64)
    ground = maps.texels[g_off : g_off + side * side * 3].reshape(side, side, 3).astype(np.float64)

    def fetch(i, j):
        inside = (i >= r0) & (i < r0 + rows) & (j >= c0) & (j < c0 + cols)
        out = ground[i % side, j % side]
        out[inside] = road[i[inside] - r0, j[inside] - c0]
        return out

    return (1 - tr) * ((1 - tc) * fetch(i0, j0) + tc * fetch(i0, j0 + 1)) + tr * ((1 - tc) * fetch(i0 + 1, j0) + tc * fetch(i0 + 1, j0 + 1))
