"""Speed of the fast sensor and of the reference renderer, in camera frames per second.

    python benchmarks/sensor_speed.py [--preset standard] [--repeats 3]

Fast sensor: 360 robots batched over 6 worlds (the three colour scenes × a left- and a
right-starting evolution road), 60 robots per world, each reading 50 consecutive poses
0.06 m apart along its road, as in a trial: one batched ``FastSensor.read`` per step.
Reference renderer: a batch of full 250×200 images. Both best of ``--repeats``, after
a warm-up call (Numba compilation is not timed). Prints JSON; the targets of issue 2
are >= 100,000 sensor frames/s and >= 300 rendered frames/s on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numba
import numpy as np

from roadevo.camera.render import render
from roadevo.camera.sensor import PRESETS, FastSensor, build_sensor_maps
from roadevo.scene.road import Road, random_road
from roadevo.scene.scenes import colour_scene

ROBOTS = 360
WORLDS = 6
STEPS = 50
STEP_M = 0.06


def evolution_worlds(seed: int = 0) -> list:
    """Three colour scenes × two roads (first turn left, then right), as in one generation."""
    rng = np.random.default_rng(seed)
    roads = [random_road(rng, 20, 20.0, first) for first in ("left", "right")]
    return [(colour_scene(k), road) for k in (1, 2, 3) for road in roads]


def poses_along(road: Road, start_m: np.ndarray, turn: np.ndarray, steps: int, step_m: float) -> np.ndarray:
    """Poses (steps, n, 3) of n robots moving ``step_m`` per step along the centre line (the
    polyline through the tile centres) from arc length ``start_m``, looking ``turn`` (rad) off
    its direction."""
    seg = np.diff(road.centres, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    knots = np.concatenate([[0.0], np.cumsum(seg_len)])
    s = np.minimum(start_m[None, :] + step_m * np.arange(steps)[:, None], knots[-1] - 1e-9)
    k = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, seg.shape[0] - 1)
    direction = np.arctan2(seg[k, 1], seg[k, 0])
    xy = road.centres[k] + ((s - knots[k]) / seg_len[k])[..., None] * seg[k]
    return np.concatenate([xy, (direction + turn[None, :])[..., None]], axis=-1)


def trial_batch(worlds: list, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """World index (ROBOTS,) and poses (STEPS, ROBOTS, 3): ROBOTS / len(worlds) robots per world."""
    rng = np.random.default_rng(seed)
    per_world = ROBOTS // len(worlds)
    world = np.repeat(np.arange(len(worlds)), per_world)
    poses = []
    for _, road in worlds:
        start = rng.uniform(0.0, road.length() - STEPS * STEP_M, per_world)
        poses.append(poses_along(road, start, np.radians(rng.uniform(-30, 30, per_world)), STEPS, STEP_M))
    return world, np.concatenate(poses, axis=1)


def _best_seconds(fn, repeats: int) -> float:
    fn()  # warm-up: compilation, caches, thread pool
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def measure_sensor_speed(preset: str = "standard", repeats: int = 3) -> dict:
    """Fast-sensor frames/s for the trial-like batch described in the module docstring."""
    worlds = evolution_worlds()
    t0 = time.perf_counter()
    sensor = FastSensor(build_sensor_maps(worlds, preset=preset), [scene.sky for scene, _ in worlds], preset=preset)
    setup = time.perf_counter() - t0
    world, poses = trial_batch(worlds)

    def trial():
        for step in poses:
            sensor.read(world, step)

    best = _best_seconds(trial, repeats)
    return {
        "preset": preset,
        "robots": ROBOTS,
        "worlds": len(worlds),
        "steps": STEPS,
        "strata": sensor.geometry.n_strata,
        "best_seconds": best,
        "frames_per_second": ROBOTS * STEPS / best,
        "map_and_sky_setup_seconds": setup,
        "map_megabytes": sensor.maps.nbytes / 2**20,
    }


def measure_render_speed(frames: int = 120, repeats: int = 3) -> dict:
    """Reference-renderer frames/s for a batch of ``frames`` poses along a road of scene 1."""
    scene, road = evolution_worlds()[0]
    rng = np.random.default_rng(2)
    poses = poses_along(road, rng.uniform(0.0, road.length(), frames), np.radians(rng.uniform(-30, 30, frames)), 1, STEP_M)[0]
    best = _best_seconds(lambda: render(scene, road, poses), repeats)
    return {"frames": frames, "best_seconds": best, "frames_per_second": frames / best}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Frames/s of the fast sensor (360 robots over 6 roads) and of the reference renderer.")
    parser.add_argument("--preset", choices=sorted(PRESETS), default="standard", help="fast-sensor preset (default standard)")
    parser.add_argument("--repeats", type=int, default=3, help="timed repetitions, the best is kept (default 3)")
    args = parser.parse_args(argv)
    result = {
        "cpu_count": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
        "fast_sensor": measure_sensor_speed(args.preset, args.repeats),
        "reference_renderer": measure_render_speed(repeats=args.repeats),
    }
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
