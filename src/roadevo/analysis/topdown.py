"""Top-down pictures of a road on its ground.

The picture is read straight out of the world colour map the fast sensor samples
(:mod:`roadevo.scene.world_map`), so it shows the composited world exactly as the
sensor sees it, with no second compositing code to drift out of step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from roadevo.analysis.style import LEFT_ROAD_COLOUR, START_TILE_COLOUR, TRAIL_COLOUR
from roadevo.scene.road import ON_ROAD_RADIUS_M, Road
from roadevo.scene.scenes import Scene
from roadevo.scene.world_map import N_LEVELS, build_world_maps


@dataclass(frozen=True)
class TopDown:
    """An RGB picture of the ground plane, north up: row 0 is the largest y."""

    rgb: np.ndarray
    """(rows, cols, 3) float32 in [0, 1]."""
    extent: tuple[float, float, float, float]
    """(x_min, x_max, y_min, y_max) in metres, the outer edges of the picture."""
    metres_per_px: float


def topdown_image(scene: Scene, road: Road, margin_m: float = 1.0, max_px: int = 1600) -> TopDown:
    """The road and the ground within ``margin_m`` of the tiles, at the finest mip level of the
    world map whose picture is at most ``max_px`` on its longer side (level 0: 2 cm per pixel)."""
    half_diagonal = math.sqrt(0.5) * road.tile_size
    reach = margin_m + half_diagonal
    lo = road.centres.min(axis=0) - reach
    hi = road.centres.max(axis=0) + reach
    # The map is built to cover exactly this reach at every level, and no more.
    maps = build_world_maps([(scene, road)], level_reach_m=np.full(N_LEVELS, reach))
    texel0 = float(maps.texel_m[0])
    level = 0
    while level < N_LEVELS - 1 and float(np.max(hi - lo)) / (texel0 * 2**level) > max_px:
        level += 1
    off, rows, cols, row0, col0 = (int(v) for v in maps.road_table[0, level])
    texel = texel0 * 2**level
    level_rgb = maps.texels[off : off + rows * cols * 3].reshape(rows, cols, 3)
    j0, i0 = (np.floor(lo / texel).astype(int) - (col0, row0)).tolist()
    j1, i1 = (np.ceil(hi / texel).astype(int) - (col0, row0)).tolist()
    rgb = np.clip(level_rgb[i0:i1, j0:j1][::-1], 0.0, 1.0)
    extent = ((col0 + j0) * texel, (col0 + j1) * texel, (row0 + i0) * texel, (row0 + i1) * texel)
    return TopDown(np.ascontiguousarray(rgb), extent, texel)


def tile_outline(road: Road, k: int) -> np.ndarray:
    """Corners (5, 2) of tile k, closed."""
    half = 0.5 * road.tile_size
    c, s = math.cos(road.headings[k]), math.sin(road.headings[k])
    local = np.array([[-half, -half], [half, -half], [half, half], [-half, half], [-half, -half]])
    return road.centres[k] + local @ np.array([[c, s], [-s, c]])


def draw_topdown(ax, scene: Scene, road: Road, annotate: bool = False, pose=None, title: str | None = None) -> None:
    """Draw the top-down picture on a Matplotlib axes, in metres. ``annotate`` adds the circles
    of the on-road test, the start tile and the penultimate tile (reaching it is a success in
    the post-evaluation tests); ``pose`` (x, y, heading in radians) draws the robot."""
    from matplotlib.patches import Circle, FancyArrow

    img = topdown_image(scene, road)
    ax.imshow(img.rgb, extent=img.extent, interpolation="nearest")
    if annotate:
        for k, (x, y) in enumerate(road.centres):
            ax.add_patch(Circle((x, y), ON_ROAD_RADIUS_M, fill=False, lw=0.6, ec="white", alpha=0.8,
                                label=f"on-road circles (r = {ON_ROAD_RADIUS_M:.2f} m)" if k == 0 else None))
        for k, colour, label in ((0, START_TILE_COLOUR, "start tile"), (road.penultimate_tile, LEFT_ROAD_COLOUR, "penultimate tile")):
            outline = tile_outline(road, k)
            ax.plot(outline[:, 0], outline[:, 1], color=colour, lw=1.5, label=label)
    if pose is not None:
        x, y, heading = pose
        ax.add_patch(Circle((x, y), 0.30, fill=False, lw=1.2, ec=TRAIL_COLOUR, label="robot"))
        ax.add_patch(FancyArrow(x, y, 0.5 * math.cos(heading), 0.5 * math.sin(heading), width=0.05,
                                head_width=0.18, length_includes_head=True, color=TRAIL_COLOUR))
    if annotate or pose is not None:
        ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    ax.set_xlim(img.extent[0], img.extent[1])
    ax.set_ylim(img.extent[2], img.extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=9)


def save_topdown(path: str | Path, scene: Scene, road: Road, annotate: bool = False, pose=None, title: str | None = None) -> None:
    """Write :func:`draw_topdown` as an image file (format from the extension)."""
    from matplotlib.figure import Figure

    width_m, height_m = topdown_extent_m(road)
    width_in = 8.0
    height_in = max(2.5, width_in * height_m / width_m) + 0.6  # + room for the title and axis labels
    fig = Figure(figsize=(width_in, height_in), dpi=150, layout="constrained")
    draw_topdown(fig.add_subplot(), scene, road, annotate, pose, title or scene.name)
    fig.savefig(path)


def topdown_extent_m(road: Road, margin_m: float = 1.0) -> tuple[float, float]:
    """(width, height) in metres of :func:`topdown_image`'s picture, for sizing figures."""
    reach = margin_m + math.sqrt(0.5) * road.tile_size
    span = road.centres.max(axis=0) - road.centres.min(axis=0) + 2 * reach
    return float(span[0]), float(span[1])
