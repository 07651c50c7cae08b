"""Fidelity of the fast sensor: its 5×5×3 grids against the reference renderer's grid means.

    python benchmarks/fidelity.py [--poses 500] [--preset standard] [--seed 0] [--scene-contrast 0.6]

For each of nine scenes (the three colour scenes of Table 1, and six texture scenes in
which each Test II texture is once the road and once the ground), ``--poses`` random
poses on and near four evolution-style roads: lateral offset within ±0.6 m of the centre
line, heading within ±45° of the road. Errors are absolute differences of raw channel
means on the [0, 1] scale. The contract (issue 2): mean <= 0.001 and max <= 0.015. It was set
when the colour scenes' contrast was 0.2 (H − L of Table 1, ``--scene-contrast``); a sensor's
error at a road edge grows with the contrast across it, so the result also gives each colour
scene's errors relative to that contrast (``relative_to_contrast``), which compares contrasts.

Prints the result as JSON, then a short table; ``measure_fidelity`` returns the same dict.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from roadevo.camera.render import grid_means, render
from roadevo.camera.sensor import PRESETS, FastSensor, build_sensor_maps
from roadevo.scene.road import Road, random_road
from roadevo.scene.scenes import colour_scene, texture_scene
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST, TEXTURE_NAMES

CONTRACT = {"mean_abs_error": 0.001, "max_abs_error": 0.015}
ROADS_PER_SCENE = 4
RENDER_CHUNK = 100  # frames per render call: 100 frames of 250×200×3 float32 are 60 MB


def fidelity_scenes(scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> list:
    """The three colour scenes (H − L = ``scene_contrast``), then texture i as road on texture
    i+1 (cyclically)."""
    rings = [(TEXTURE_NAMES[i], TEXTURE_NAMES[(i + 1) % len(TEXTURE_NAMES)]) for i in range(len(TEXTURE_NAMES))]
    return [colour_scene(k, 0, scene_contrast) for k in (1, 2, 3)] + [texture_scene(road, ground) for road, ground in rings]


def poses_near_road(road: Road, rng: np.random.Generator, n: int, max_offset_m: float = 0.6, max_heading_deg: float = 45.0) -> np.ndarray:
    """Poses (n, 3) uniformly along the centre line (the polyline through the tile centres),
    offset sideways within ±max_offset_m and turned within ±max_heading_deg of the line."""
    k = rng.integers(0, road.n_tiles - 1, n)
    a, b = road.centres[k], road.centres[k + 1]
    direction = np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0])
    along = a + rng.uniform(0.0, 1.0, n)[:, None] * (b - a)
    normal = np.stack([-np.sin(direction), np.cos(direction)], axis=1)
    xy = along + rng.uniform(-max_offset_m, max_offset_m, n)[:, None] * normal
    heading = direction + np.radians(rng.uniform(-max_heading_deg, max_heading_deg, n))
    return np.column_stack([xy, heading])


def measure_fidelity(n_poses: int = 500, preset: str = "standard", seed: int = 0,
                     scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> dict:
    """Errors of the fast sensor over ``n_poses`` poses per scene (see the module docstring)."""
    rng = np.random.default_rng(seed)
    scenes = fidelity_scenes(scene_contrast)
    worlds, poses = [], []
    for scene in scenes:
        per_road = np.diff(np.linspace(0, n_poses, ROADS_PER_SCENE + 1).round().astype(int))
        for r, count in enumerate(per_road):
            road = random_road(rng, 20, 20.0, "left" if r % 2 == 0 else "right")
            worlds.append((scene, road))
            poses.append(poses_near_road(road, rng, int(count)))
    t0 = time.perf_counter()
    sensor = FastSensor(build_sensor_maps(worlds, preset=preset), [scene.sky for scene, _ in worlds], preset=preset)
    errors = []
    for e, ((scene, road), p) in enumerate(zip(worlds, poses)):
        reference = np.concatenate([grid_means(render(scene, road, p[i : i + RENDER_CHUNK])) for i in range(0, len(p), RENDER_CHUNK)])
        fast = sensor.read(np.full(len(p), e), p).reshape(reference.shape)
        errors.append(np.abs(fast - reference))
    seconds = time.perf_counter() - t0
    by_scene = []
    for i, scene in enumerate(scenes):
        err = np.concatenate(errors[i * ROADS_PER_SCENE : (i + 1) * ROADS_PER_SCENE])
        row = {"scene": scene.name, "poses": int(err.shape[0]), "mean_abs_error": float(err.mean()), "max_abs_error": float(err.max())}
        if i < 3 and scene_contrast > 0:
            row["relative_to_contrast"] = {"mean": row["mean_abs_error"] / scene_contrast, "max": row["max_abs_error"] / scene_contrast}
        by_scene.append(row)
    err = np.concatenate(errors)
    result = {
        "preset": preset,
        "seed": seed,
        "scene_contrast": scene_contrast,
        "poses": int(err.shape[0]),
        "mean_abs_error": float(err.mean()),
        "max_abs_error": float(err.max()),
        "contract": CONTRACT,
        "meets_contract": bool(err.mean() <= CONTRACT["mean_abs_error"] and err.max() <= CONTRACT["max_abs_error"]),
        "mean_abs_error_by_grid_row": err.mean(axis=(0, 2, 3)).tolist(),
        "p99_abs_error": float(np.quantile(err, 0.99)),
        "by_scene": by_scene,
        "seconds": round(seconds, 1),
    }
    return result


def table(result: dict) -> str:
    lines = [f"{'scene':<26}{'poses':>7}{'mean':>10}{'max':>9}"]
    for row in result["by_scene"] + [dict(result, scene="all")]:
        mean_flag = "*" if row["mean_abs_error"] > CONTRACT["mean_abs_error"] else " "
        max_flag = "*" if row["max_abs_error"] > CONTRACT["max_abs_error"] else " "
        lines.append(f"{row['scene']:<26}{row['poses']:>7}{row['mean_abs_error']:>9.5f}{mean_flag}{row['max_abs_error']:>8.4f}{max_flag}")
    lines.append(f"* above the contract (mean <= {CONTRACT['mean_abs_error']}, max <= {CONTRACT['max_abs_error']}); "
                 f"preset {result['preset']}, colour scenes at H - L = {result['scene_contrast']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Fast sensor vs reference renderer: mean and max absolute grid error.")
    parser.add_argument("--poses", type=int, default=500, help="random poses per scene, over 4 roads (default 500)")
    parser.add_argument("--preset", choices=sorted(PRESETS), default="standard", help="fast-sensor preset (default standard)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the roads and poses (default 0)")
    parser.add_argument("--scene-contrast", type=float, default=DEFAULT_SCENE_CONTRAST, metavar="C",
                        help=f"H - L of the colour scenes, in [0, 1] (default {DEFAULT_SCENE_CONTRAST}, evolution's default)")
    args = parser.parse_args(argv)
    if args.poses < ROADS_PER_SCENE:
        parser.error(f"--poses must be at least {ROADS_PER_SCENE}")
    if not 0.0 <= args.scene_contrast <= 1.0:
        parser.error(f"--scene-contrast {args.scene_contrast}: expected H - L in [0, 1]")
    result = measure_fidelity(args.poses, args.preset, args.seed, args.scene_contrast)
    print(json.dumps(result, indent=1))
    print(table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
