"""One trial of one agent recorded for watching: everything a video frame shows, per step.

The trial is exactly the one :func:`roadevo.evaluation.replay.replay` runs (same engine, same
seeds). Beside its trace, a :class:`TrialRecord` holds for each step ``t`` the pose the robot
sensed from (the pose *before* the step moved it; the start pose for t = 0), the raw R, G, B
grid means of the fast sensor at that pose *before* the scene's noise channel is replaced,
and the fitness the trial would score if it ended after step t (equation 5 from the trace,
:func:`running_fitness`). :mod:`roadevo.analysis.video` draws and writes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadevo.camera.camera import Camera
from roadevo.camera.sensor import FastSensor, build_sensor_maps
from roadevo.evaluation.replay import replay
from roadevo.scene.road import Road
from roadevo.scene.scenes import Scene
from roadevo.trial.engine import TRACE_COLUMNS, TrialSettings
from roadevo.trial.fitness import NONFINITE_TRIAL_FITNESS, trial_fitness, wheel_term

COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
"""Trace column index by name."""


@dataclass(frozen=True, eq=False)
class TrialRecord:
    """One trial and everything a frame needs, per step t (arrays of length ``steps``)."""

    scene: Scene
    road: Road
    summary: dict
    trace: np.ndarray
    """The trace of :func:`replay` (steps, len(TRACE_COLUMNS)): the state *after* each step."""
    sense_poses: np.ndarray
    """(steps, 3) pose the robot sensed from in each step (before moving)."""
    raw_grids: np.ndarray
    """(steps, 25, 3) fast-sensor R, G, B means at ``sense_poses``, before the noise channel is replaced."""
    fitness_so_far: np.ndarray
    """(steps,) f_e of equation 5 had the trial ended after step t."""
    settings: TrialSettings
    heading_deg: float
    noise_seed: int
    label: str = ""
    road_name: str = ""
    camera: Camera = Camera()

    @property
    def steps(self) -> int:
        return int(self.trace.shape[0])

    @property
    def leave_step(self) -> int | None:
        """The step that took the robot off the road (the last one), or None."""
        off = np.flatnonzero(self.trace[:, COL["on_road"]] == 0)
        return int(off[0]) if off.size else None


def start_pose(road: Road, heading_deg: float) -> np.ndarray:
    """The start pose exactly as :func:`replay` builds it."""
    return np.array([road.centres[0, 0], road.centres[0, 1], road.headings[0] + math.radians(heading_deg)])


def sensing_poses(trace: np.ndarray, road: Road, heading_deg: float) -> np.ndarray:
    """Pose at the start of each step: the start pose, then the trace's pose after the step before.
    A non-finite pose (a trial stopped by a non-finite network) repeats the last finite one."""
    poses = np.empty((trace.shape[0], 3))
    poses[0] = start_pose(road, heading_deg)
    poses[1:] = trace[:-1, COL["x"] : COL["heading"] + 1]
    for k in range(1, poses.shape[0]):
        if not np.all(np.isfinite(poses[k])):
            poses[k] = poses[k - 1]
    return poses


def running_fitness(trace: np.ndarray, road: Road, settings: TrialSettings = TrialSettings()) -> np.ndarray:
    """f_e (equation 5) the trial would score if it ended after each step: the wheel term summed
    so far, D_a from the pose after the step, η from the last on-road tile, λ = 1 from the step
    that leaves the road. The last value equals the trial's fitness."""
    f = settings.fitness
    s_max = settings.robot.max_wheel_speed_mm_s
    x0, y0 = road.centres[0]
    d_ref = math.hypot(*(road.centres[-1] - road.centres[0]))
    out = np.empty(trace.shape[0])
    wheel_sum = 0.0
    tile = 0
    for k, row in enumerate(trace):
        s_l, s_r = row[COL["s_left"]], row[COL["s_right"]]
        if not (math.isfinite(s_l) and math.isfinite(s_r) and math.isfinite(row[COL["x"]])):
            out[k:] = NONFINITE_TRIAL_FITNESS
            break
        wheel_sum += wheel_term(s_l, s_r, s_max)
        left = row[COL["on_road"]] == 0
        if not left:
            tile = int(row[COL["tile"]])
        ratio = math.hypot(row[COL["x"]] - x0, row[COL["y"]] - y0) / d_ref
        out[k] = trial_fitness(wheel_sum, ratio, tile == 0, left, f.distance_reward, float(f.normaliser_steps),
                               f.first_tile_factor, f.stayed_on_road_factor)
    return out


def raw_grids(scene: Scene, road: Road, poses: np.ndarray, settings: TrialSettings = TrialSettings(),
              camera: Camera = Camera()) -> np.ndarray:
    """Fast-sensor R, G, B cell means (n, 25, 3) at ``poses``, as the engine senses them before
    it replaces the noise channel."""
    sensor = FastSensor(build_sensor_maps([(scene, road)], camera, settings.sensor_preset), [scene.sky], camera, settings.sensor_preset)
    return sensor.read(np.zeros(len(poses), np.int64), poses)


def record_trial(genome, scene: Scene, road: Road, heading_deg: float = 0.0, steps: int = 180, noise_seed: int = 0,
                 settings: TrialSettings = TrialSettings(), label: str = "", road_name: str = "",
                 camera: Camera = Camera()) -> TrialRecord:
    """Run the trial with :func:`replay` (with the run's camera) and gather what the frames show."""
    summary, trace = replay(genome, scene, road, heading_deg, steps, noise_seed, settings, camera)
    poses = sensing_poses(trace, road, heading_deg)
    return TrialRecord(scene, road, summary, trace, poses, raw_grids(scene, road, poses, settings, camera),
                       running_fitness(trace, road, settings), settings, float(heading_deg), int(noise_seed), label, road_name,
                       camera)
