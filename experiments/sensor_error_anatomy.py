"""What the fast sensor's error is made of (docs/architecture.md, "Fidelity").

    python experiments/sensor_error_anatomy.py [--poses 60] [--scene-contrast 0.2]

For the nine fidelity scenes of benchmarks/fidelity.py (the colour scenes at H − L =
``--scene-contrast``, default 0.2, the contrast docs/architecture.md's numbers were measured at),
one seeded road and ``--poses`` poses each (seed 0), mean absolute grid errors (×1000) of:

1. the reference itself: `standard` against the one-ray-per-pixel reference and against a
   4×4-supersampled reference (16 rays per pixel, the exact pixel-area mean up to 1/16);
2. the map: the 2 cm level-0 map sampled at every pixel's ground point, against the reference;
3. the strata: `standard`-like presets with more strata (460, 1420, 2550) and the same with
   the map supersampled 2×2, mean and max over the six texture scenes.

Seeded and deterministic; about three minutes on 2 cores. These are diagnostics, not the
contract: benchmarks/fidelity.py measures that on 500 poses per scene.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # for benchmarks.fidelity

from benchmarks.fidelity import fidelity_scenes, poses_near_road  # noqa: E402
from roadevo.camera import render as R  # noqa: E402
from roadevo.camera.camera import Camera, intersect_ground, pixel_geometry, pixel_rays  # noqa: E402
from roadevo.camera.sensor import FastSensor, SensorPreset, build_sensor_maps  # noqa: E402
from roadevo.scene.road import random_road  # noqa: E402
from roadevo.scene.world_map import map_bilinear_numpy  # noqa: E402


def shifted_geometry(camera: Camera, dy: float, dx: float):
    """Per-pixel ray results for rays through (row + dy, col + dx) instead of pixel centres."""
    rows, cols = np.meshgrid(np.arange(camera.height) + dy, np.arange(camera.width) + dx, indexing="ij")
    rays = pixel_rays(camera, rows, cols)
    gx, gy, sky = intersect_ground(camera, rays)
    return gx, gy, sky, np.arctan2(rays[..., 1], rays[..., 0]), np.arctan2(rays[..., 2], np.hypot(rays[..., 0], rays[..., 1]))


def render_with(geometry, scene, road, poses, camera: Camera) -> np.ndarray:
    out = np.empty((len(poses), camera.height, camera.width, 3), np.float32)
    R._render_batch(np.ascontiguousarray(poses), *geometry, scene.ground.rgba, scene.ground.size_m, scene.road.rgba, road.tile_size,
                    road.centres, np.cos(road.headings), np.sin(road.headings), scene.sky.rgb,
                    math.radians(scene.sky.min_elevation_deg), out)
    return out


def supersampled_grids(scene, road, poses, camera: Camera, n: int = 4) -> np.ndarray:
    offsets = (np.arange(n) + 0.5) / n
    grids = [R.grid_means(render_with(shifted_geometry(camera, a, b), scene, road, poses, camera)) for a in offsets for b in offsets]
    return np.mean(grids, axis=0)


def map_per_pixel_grids(scene, road, poses, camera: Camera, reference_images: np.ndarray) -> np.ndarray:
    """Grid means of images whose ground pixels sample map level 0 (sky pixels from the reference)."""
    g = pixel_geometry(camera)
    maps = build_sensor_maps([(scene, road)])
    ground = ~g.is_sky
    out = []
    for (x0, y0, hd), ref in zip(poses, reference_images):
        c, s = math.cos(hd), math.sin(hd)
        img = ref.astype(np.float64).copy()
        img[ground] = map_bilinear_numpy(maps, 0, 0, x0 + c * g.ground_x[ground] - s * g.ground_y[ground],
                                         y0 + s * g.ground_x[ground] + c * g.ground_y[ground])
        out.append(R.grid_means(img[None])[0])
    return np.array(out)


def fast_grids(scene, road, poses, preset) -> np.ndarray:
    sensor = FastSensor(build_sensor_maps([(scene, road)], preset=preset), [scene.sky], preset=preset)
    return sensor.read(np.zeros(len(poses), np.int64), poses).reshape(len(poses), 5, 5, 3)


STRATA_PRESETS = {
    "460 strata (standard)": SensorPreset(),
    "1420 strata": SensorPreset(lateral_splits=(3, 4, 6, 6, 6)),
    "2550 strata": SensorPreset(lateral_splits=(4, 6, 8, 8, 8)),
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=60, help="poses per scene (default 60)")
    ap.add_argument("--scene-contrast", type=float, default=0.2, metavar="C",
                    help="H - L of the colour scenes, in [0, 1] (default 0.2, as docs/architecture.md measured)")
    args = ap.parse_args(argv)
    if not 0.0 <= args.scene_contrast <= 1.0:
        ap.error(f"--scene-contrast {args.scene_contrast}: expected H - L in [0, 1]")
    camera = Camera()
    rng = np.random.default_rng(0)
    data = []
    for scene in fidelity_scenes(args.scene_contrast):
        road = random_road(rng, 20, 20.0, "left")
        poses = poses_near_road(road, rng, args.poses)
        images = R.render(scene, road, poses)
        data.append((scene, road, poses, images, R.grid_means(images)))

    print("1-2. mean abs error x1000      vs 1 ray/px   vs 16 rays/px   1 vs 16 rays   map L0 per pixel")
    for scene, road, poses, images, reference in data:
        fast = fast_grids(scene, road, poses, "standard")
        ss = supersampled_grids(scene, road, poses, camera)
        per_pixel = map_per_pixel_grids(scene, road, poses, camera, images)
        print(f"   {scene.name:26s} {1e3 * np.abs(fast - reference).mean():10.3f} {1e3 * np.abs(fast - ss).mean():14.3f}"
              f" {1e3 * np.abs(reference - ss).mean():14.3f} {1e3 * np.abs(per_pixel - reference).mean():16.3f}")

    print("3. texture scenes, mean / max abs error x1000     map 1x1          map 2x2")
    for name, preset in STRATA_PRESETS.items():
        cells = []
        for ss in (1, 2):
            p = SensorPreset(**{**preset.__dict__, "map_supersample": ss})
            err = np.concatenate([np.abs(fast_grids(sc, rd, po, p) - ref) for sc, rd, po, _, ref in data[3:]])
            cells.append(f"{1e3 * err.mean():6.3f} / {1e3 * err.max():5.1f}")
        print(f"   {name:34s} {cells[0]:>16s} {cells[1]:>16s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
