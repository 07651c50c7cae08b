"""A Gymnasium environment of the paper's task, built from the engine's own pieces.

``RoadFollowingEnv`` is one robot in one environment, stepped from Python: the fast
sensor (:class:`roadevo.camera.sensor.FastSensor`), the counter-based noise channel,
the differential drive, the on-road test and the fitness terms are the very functions
the batched engine uses, so an episode's return equals the engine's trial fitness
(a test holds it to that).

- **Observation**: ``Box(0, 1, (25, 3), float64)`` — the 5×5 grid of raw R, G, B means,
  rows top to bottom, with the scene's noise channel already replaced by U(0, 1) draws.
  Mixing the channels (the paper's α, β, γ) is the agent's business.
- **Action**: ``Box(-1, 1, (2,))`` — (M_L, M_R); wheel speeds are M · S_max.
- **Reward**: each step, g(S_l, S_r) / T (equation 6 over the normaliser T); on the last
  step, plus what makes the return equal f_e of equation 5: H · D_a / D_r, and the
  effect of η (0.5 if still on the first tile) and λ (1.2 if the robot never left the road).
- **Termination**: the robot leaves the road (its centre farther than 0.60 m from every
  tile centre). **Truncation**: ``max_steps`` steps (paper: 180).
- **Reset**: a new evolution-style road (first bend left or right at random) in colour
  scene 1, 2 or 3 (random, or ``options={"scene": k}``; ``options={"road": Road}`` for your
  own) and a start heading within ±30° of the first tile, all from the env's seeded
  ``np_random``.

Needs the optional dependency: ``pip install roadevo[gym]``.
"""

from __future__ import annotations

import math

import numpy as np

from roadevo._random import noise_channel_value, uniform_at_numpy
from roadevo.camera.camera import Camera
from roadevo.camera.sensor import FastSensor, build_sensor_maps
from roadevo.errors import OptionalDependencyError
from roadevo.evolution.fitness import FitnessParams, trial_fitness, wheel_term
from roadevo.robot.kinematics import RobotParams, differential_drive
from roadevo.scene.road import ON_ROAD_RADIUS_M, Road, random_road, tile_at
from roadevo.scene.scenes import colour_scene

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise OptionalDependencyError("the Gymnasium environment needs gymnasium: pip install 'roadevo[gym]'") from e


class RoadFollowingEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 5}

    def __init__(self, max_steps: int = 180, sensor_preset: str = "standard", render_mode: str | None = None,
                 robot: RobotParams = RobotParams(), fitness: FitnessParams = FitnessParams(), camera: Camera = Camera(),
                 noise_amplitude: float = 1.0):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.max_steps = int(max_steps)
        self.sensor_preset = sensor_preset
        self.render_mode = render_mode
        self.robot, self.fitness, self.camera = robot, fitness, camera
        self.noise_amplitude = float(noise_amplitude)
        self.observation_space = spaces.Box(0.0, 1.0, (camera.grid * camera.grid, 3), np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self._sensor = None

    def _observe(self) -> np.ndarray:
        raw = self._sensor.read(np.zeros(1, np.int64), np.array([self._pose]))[0]
        if self._scene.noise_channel >= 0:
            raw[:, self._scene.noise_channel] = noise_channel_value(
                uniform_at_numpy(self._noise_seed, self._t * raw.shape[0] + np.arange(raw.shape[0])), self.noise_amplitude)
        return np.clip(raw, 0.0, 1.0)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        rng = self.np_random
        scene_number = int(options.get("scene", rng.integers(1, 4)))
        road = options.get("road")
        if road is None:
            road = random_road(rng, 20, 20.0, "left" if rng.random() < 0.5 else "right")
        if not isinstance(road, Road):
            raise TypeError(f"options['road'] must be a roadevo Road, got {type(road).__name__}")
        self._scene, self._road = colour_scene(scene_number), road
        heading = road.headings[0] + math.radians(float(options.get("heading_deg", rng.uniform(-30.0, 30.0))))
        self._noise_seed = int(options.get("noise_seed", rng.integers(0, 2**63 - 1)))
        self._sensor = FastSensor(build_sensor_maps([(self._scene, road)], self.camera, self.sensor_preset), [self._scene.sky], self.camera, self.sensor_preset)
        self._pose = (float(road.centres[0, 0]), float(road.centres[0, 1]), float(heading))
        self._start = self._pose[:2]
        self._t, self._wheel_sum, self._tile, self._returned = 0, 0.0, 0, 0.0
        self._d_ref = float(np.hypot(*(road.centres[-1] - road.centres[0])))
        return self._observe(), self._info(False)

    def step(self, action):
        if self._sensor is None:
            raise RuntimeError("call reset() before step()")
        m_left, m_right = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        s_max = self.robot.max_wheel_speed_mm_s
        s_left, s_right = m_left * s_max, m_right * s_max
        self._wheel_sum += wheel_term(s_left, s_right, s_max)
        self._pose = differential_drive(*self._pose, s_left, s_right, self.robot.track_m, self.robot.step_s)
        self._t += 1
        now = tile_at(self._road, self._pose[0], self._pose[1], ON_ROAD_RADIUS_M)
        terminated = now < 0
        if not terminated:
            self._tile = now
        truncated = not terminated and self._t >= self.max_steps
        f = self.fitness
        reward = wheel_term(s_left, s_right, s_max) / f.normaliser_steps
        if terminated or truncated:
            ratio = math.hypot(self._pose[0] - self._start[0], self._pose[1] - self._start[1]) / self._d_ref
            total = trial_fitness(self._wheel_sum, ratio, self._tile == 0, terminated, f.distance_reward,
                                  f.normaliser_steps, f.first_tile_factor, f.stayed_on_road_factor)
            reward = total - self._returned
        self._returned += reward
        return self._observe(), float(reward), bool(terminated), bool(truncated), self._info(terminated)

    def _info(self, left_road: bool) -> dict:
        return {"tile": self._tile, "steps": self._t, "left_road": left_road, "pose": self._pose, "scene": self._scene.name}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from roadevo.camera.render import render

        return (np.clip(render(self._scene, self._road, np.array([self._pose]), self.camera)[0], 0, 1) * 255).round().astype(np.uint8)
