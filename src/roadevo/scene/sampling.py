"""Serial Numba kernels that sample textures and composite the road over the ground.

One implementation shared by the reference renderer and the world colour map, so
that both see exactly the same world. Texel (row i, col j) of a texture over
``size`` metres has its centre at ((j + 0.5), (i + 0.5)) · size / n.
"""

import math

from roadevo._jit import njit_inline, njit_serial


@njit_inline
def bilinear_wrap(tex, inv_size, x, y, out):
    """Sample a periodic texture (ground) of side ``1 / inv_size`` metres at world (x, y);
    writes the first ``len(out)`` channels. (Reciprocal sizes: divisions cost more than the taps.)"""
    h, w = tex.shape[0], tex.shape[1]
    fc = x * inv_size * w - 0.5
    fr = y * inv_size * h - 0.5
    c0 = math.floor(fc)
    r0 = math.floor(fr)
    tc = fc - c0
    tr = fr - r0
    c0 = int(c0)
    r0 = int(r0)
    if (w & (w - 1)) == 0 and (h & (h - 1)) == 0:  # power-of-two sizes: masks are much cheaper than %
        c0 &= w - 1
        r0 &= h - 1
        c1 = (c0 + 1) & (w - 1)
        r1 = (r0 + 1) & (h - 1)
    else:
        c0 %= w
        r0 %= h
        c1 = (c0 + 1) % w
        r1 = (r0 + 1) % h
    for k in range(out.shape[0]):
        out[k] = (1 - tr) * ((1 - tc) * tex[r0, c0, k] + tc * tex[r0, c1, k]) + tr * (
            (1 - tc) * tex[r1, c0, k] + tc * tex[r1, c1, k]
        )


@njit_inline
def bilinear_clamp(tex, inv_size, u, v, out):
    """Sample a tile texture of side ``1 / inv_size`` at tile-local (u along, v across)."""
    h, w = tex.shape[0], tex.shape[1]
    fc = (u * inv_size + 0.5) * w - 0.5
    fr = (v * inv_size + 0.5) * h - 0.5
    fc = min(max(fc, 0.0), w - 1.0)
    fr = min(max(fr, 0.0), h - 1.0)
    c0 = min(int(fc), w - 2)
    r0 = min(int(fr), h - 2)
    tc = fc - c0
    tr = fr - r0
    for k in range(out.shape[0]):
        out[k] = (1 - tr) * ((1 - tc) * tex[r0, c0, k] + tc * tex[r0, c0 + 1, k]) + tr * (
            (1 - tc) * tex[r0 + 1, c0, k] + tc * tex[r0 + 1, c0 + 1, k]
        )


@njit_inline
def composite_tiles(road, tile_size, centres, cos_h, sin_h, tiles, n_tiles, x, y, rgb, tmp):
    """Road tiles at world (x, y), composited 'over' one another in drawing order; returns
    the transmittance left for the ground below (add ``transmit * ground`` to ``rgb``).

    ``tiles[:n_tiles]`` lists candidate tile indices in drawing order (any superset of those
    covering the point). Evaluated front to back (last-drawn tile first), which equals
    back-to-front 'over' blending and lets opaque road interiors skip everything below.
    """
    half = 0.5 * tile_size
    reach2 = 0.5 * tile_size * tile_size  # (half diagonal)^2
    inv_tile = 1.0 / tile_size
    rgb[0] = 0.0
    rgb[1] = 0.0
    rgb[2] = 0.0
    transmit = 1.0
    for i in range(n_tiles - 1, -1, -1):
        t = tiles[i]
        dx = x - centres[t, 0]
        dy = y - centres[t, 1]
        if dx * dx + dy * dy > reach2:
            continue
        u = cos_h[t] * dx + sin_h[t] * dy
        v = -sin_h[t] * dx + cos_h[t] * dy
        if u < -half or u > half or v < -half or v > half:
            continue
        bilinear_clamp(road, inv_tile, u, v, tmp)
        a = tmp[3] * transmit
        rgb[0] += a * tmp[0]
        rgb[1] += a * tmp[1]
        rgb[2] += a * tmp[2]
        transmit *= 1.0 - tmp[3]
        if transmit <= 0.0:
            return 0.0
    return transmit


@njit_inline
def composite_point(ground, ground_size, road, tile_size, centres, cos_h, sin_h, tiles, n_tiles, x, y, rgb, tmp):
    """Colour of the ground plane at world (x, y): :func:`composite_tiles` over the tiled ground texture."""
    transmit = composite_tiles(road, tile_size, centres, cos_h, sin_h, tiles, n_tiles, x, y, rgb, tmp)
    if transmit > 0.0:
        bilinear_wrap(ground, 1.0 / ground_size, x, y, tmp)
        rgb[0] += transmit * tmp[0]
        rgb[1] += transmit * tmp[1]
        rgb[2] += transmit * tmp[2]


@njit_serial
def tile_column_intervals(centres, cos_h, sin_h, tile_size, ax, ay, bx, by, span, first, tiles, lo, hi):
    """Points evenly spaced on segment a→b, ``span`` steps apart: for each tile that covers part
    of it, write the tile index and the (inclusive, one-step-padded) range of step indices,
    offset by ``first``, that it may cover. Returns how many tiles were written, in drawing order."""
    half = 0.5 * tile_size
    n_row = 0
    for t in range(centres.shape[0]):
        u0 = cos_h[t] * (ax - centres[t, 0]) + sin_h[t] * (ay - centres[t, 1])
        v0 = -sin_h[t] * (ax - centres[t, 0]) + cos_h[t] * (ay - centres[t, 1])
        du = (cos_h[t] * (bx - ax) + sin_h[t] * (by - ay)) / span
        dv = (-sin_h[t] * (bx - ax) + cos_h[t] * (by - ay)) / span
        k_lo, k_hi = 0.0, span
        for q0, dq in ((u0, du), (v0, dv)):
            if dq == 0.0:
                if q0 < -half or q0 > half:
                    k_lo, k_hi = 1.0, 0.0
            else:
                a = (-half - q0) / dq
                b = (half - q0) / dq
                k_lo = max(k_lo, min(a, b))
                k_hi = min(k_hi, max(a, b))
        if k_lo <= k_hi:
            tiles[n_row] = t
            lo[n_row] = first + int(math.floor(k_lo)) - 1
            hi[n_row] = first + int(math.ceil(k_hi)) + 1
            n_row += 1
    return n_row


@njit_inline
def candidates_at(col, tiles, lo, hi, n_row, cand):
    """Tiles whose column range holds ``col``, in drawing order; returns their count."""
    n_c = 0
    for i in range(n_row):
        if lo[i] <= col and col <= hi[i]:
            cand[n_c] = tiles[i]
            n_c += 1
    return n_c


@njit_serial
def sky_sample(sky, min_elevation, azimuth, elevation, rgb):
    """The skybox colour in a world direction (azimuth, elevation), radians."""
    h, w = sky.shape[0], sky.shape[1]
    fc = (azimuth / (2 * math.pi)) * w - 0.5
    fr = (elevation - min_elevation) / (0.5 * math.pi - min_elevation) * h - 0.5
    fr = min(max(fr, 0.0), h - 1.0)
    r0 = min(int(fr), h - 2)
    tr = fr - r0
    c0f = math.floor(fc)
    tc = fc - c0f
    c0 = int(c0f) % w
    c1 = (c0 + 1) % w
    for k in range(3):
        rgb[k] = (1 - tr) * ((1 - tc) * sky[r0, c0, k] + tc * sky[r0, c1, k]) + tr * (
            (1 - tc) * sky[r0 + 1, c0, k] + tc * sky[r0 + 1, c1, k]
        )
