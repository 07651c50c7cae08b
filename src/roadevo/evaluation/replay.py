"""One agent, one environment, step by step: the engine run with a trace (replay and video share it)."""

from __future__ import annotations

import csv
import math
from dataclasses import replace as dc_replace
from pathlib import Path

import numpy as np

from roadevo.camera.camera import Camera
from roadevo.errors import TextureError
from roadevo.scene.road import DEFAULT_TILE_ANGLES, Road, load_road, random_road
from roadevo.scene.scenes import Scene, colour_scene, texture_scene
from roadevo.scene.texture import DEFAULT_SCENE_CONTRAST
from roadevo.trial.engine import TRACE_COLUMNS, Environment, TrialEngine, TrialSettings


def make_scene(scene: int | None = None, road_texture: str | None = None, ground_texture: str | None = None, texture_seed: int = 0,
               scene_contrast: float = DEFAULT_SCENE_CONTRAST) -> Scene:
    """Colour scene ``scene`` (H − L = ``scene_contrast``), or a named road texture on a named ground."""
    if road_texture or ground_texture:
        if not (road_texture and ground_texture):
            raise TextureError("give both --road-texture and --ground-texture (or --scene)")
        return texture_scene(road_texture, ground_texture, texture_seed)
    return colour_scene(1 if scene is None else scene, texture_seed, scene_contrast)


def make_road(road_file: str | Path | None = None, road_seed: int | None = None, tiles: int = 20, bound_deg: float = 20.0,
              tile_angles: str = DEFAULT_TILE_ANGLES) -> Road:
    """The road of a file, or a random road as evolution draws them (first bend left)."""
    if road_file:
        return load_road(road_file)
    return random_road(np.random.default_rng(0 if road_seed is None else road_seed), tiles, bound_deg, "left",
                       tile_angles=tile_angles)


def replay(genome: np.ndarray, scene: Scene, road: Road, heading_deg: float = 0.0, steps: int = 180,
           noise_seed: int = 0, settings: TrialSettings = TrialSettings(), camera: Camera = Camera()):
    """Run one trial with a trace. Returns (summary dict, trace array (steps_taken, len(TRACE_COLUMNS)))."""
    env = Environment(scene, road, road.headings[0] + math.radians(heading_deg), noise_seed)
    return replay_environment(genome, env, dc_replace(settings, max_steps=steps), camera)


def replay_environment(genome: np.ndarray, environment: Environment, settings: TrialSettings = TrialSettings(),
                       camera: Camera = Camera()):
    """:func:`replay` of a given environment (e.g. one of a generation's) for ``settings.max_steps`` steps."""
    road = environment.road
    engine = TrialEngine([environment], settings, camera)
    res = engine.run(np.asarray(genome)[None, :], trace=True)
    n = int(res.steps[0, 0])
    trace = res.trace[0, 0, :n]
    f = settings.fitness
    summary = {
        "fitness": float(res.fitness[0, 0]),
        "steps": n,
        "left_road": bool(res.left_road[0, 0]),
        "tiles_reached": int(res.tiles_reached[0, 0]),
        "last_tile": int(res.last_tile[0, 0]),
        "n_tiles": road.n_tiles,
        "reached_penultimate": bool(res.tiles_reached[0, 0] >= road.penultimate_tile),
        "distance_ratio": float(res.distance_ratio[0, 0]),
        "wheel_term_mean": float(res.wheel_sum[0, 0] / f.normaliser_steps),
        "distance_term": float(f.distance_reward * res.distance_ratio[0, 0]),
        "eta": f.first_tile_factor if res.last_tile[0, 0] == 0 else 1.0,
        "lambda": 1.0 if res.left_road[0, 0] else f.stayed_on_road_factor,
        "nonfinite": bool(res.nonfinite[0, 0]),
        "final_pose": [float(v) for v in res.final_pose[0, 0]],
    }
    return summary, trace


def write_trace(path: str | Path, trace: np.ndarray) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TRACE_COLUMNS)
        for row in trace:  # the step where a network went non-finite has NaN columns: written as 'nan'
            w.writerow([_int_or_nan(row[0])] + [repr(float(v)) for v in row[1:9]] + [_int_or_nan(row[9]), _int_or_nan(row[10])] + [repr(float(v)) for v in row[11:]])


def _int_or_nan(v: float):
    return int(v) if math.isfinite(v) else "nan"


def read_trace(path: str | Path) -> np.ndarray:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return np.array([[float(v) for v in r] for r in rows[1:]])
