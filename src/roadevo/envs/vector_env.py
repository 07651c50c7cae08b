"""A native Gymnasium vector environment: N robots stepped in one Numba call.

``RoadFollowingVectorEnv`` is ``num_envs`` copies of :class:`roadevo.envs.gymnasium_env.RoadFollowingEnv`
without the copies: one state array, the world maps of every (scene, road) of the pool
built once at construction (one parallel build), and per step one call of the parallel
driver :func:`roadevo.envs.kernels._step_robots`, the very step the single environment
takes. Sub-environment i draws its episodes from its own generator, seeded as Gymnasium's
``SyncVectorEnv`` seeds its copies (``seed + i``), so its observations, rewards and ends
are bit for bit those of a single environment with that seed (a test holds it to that).

Autoreset is Gymnasium 1.x's default, next-step: the step after a sub-environment ends
ignores its action and returns the first observation of its next episode, reward 0,
neither terminated nor truncated. ``gymnasium.make_vec("roadevo/RoadFollowing-v0",
num_envs=N)`` builds one (it is the registered ``vector_entry_point``).
"""

from __future__ import annotations

import numpy as np

from roadevo.camera.camera import Camera
from roadevo.envs.gymnasium_env import (ROAD_POOL, RENDER_FPS, action_space, check_perception, effective_max_steps,
                                        episode_start, observation_space, render_camera)
from roadevo.envs.kernels import OBSERVE, REVERSED, SKIP, STEP, STEPS, TILE, RobotBatch, check_reversal
from roadevo.envs.worlds import EVOLUTION_ENVIRONMENTS, draw_episode, prepare_worlds, resolve_roads, resolve_scenes
from roadevo.robot.kinematics import RobotParams
from roadevo.scene.road import Road
from roadevo.trial.engine import TrialSettings
from roadevo.trial.fitness import FitnessParams

from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space


class RoadFollowingVectorEnv(VectorEnv):
    """``num_envs`` road-following robots in one Numba call per step.

    Takes the arguments of :class:`~roadevo.envs.gymnasium_env.RoadFollowingEnv` (spaces,
    rewards, episodes and options as documented there), plus ``num_envs`` and
    ``max_episode_steps`` (which ``gymnasium.make_vec`` passes from the registration: the
    episode length is the smaller of it and ``max_steps``). Observations (num_envs, 25, 3)
    (or (num_envs, 25)), actions (num_envs, 2) (or (num_envs, 5), or (num_envs, 6) with ``reversal``). ``reset`` takes a seed
    (an int: sub-environment i gets seed + i; a list: one per sub-environment) and the
    single environment's options, where ``"road"`` must be an index into the pool (the
    roads, and so the world maps, are fixed at construction), plus Gymnasium's
    ``"reset_mask"`` to reset only some sub-environments. Infos hold arrays (num_envs,),
    each with Gymnasium's ``_key`` mask.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, render_mode: str | None = None, scene=None, textures=None,
                 texture_seed: int = EVOLUTION_ENVIRONMENTS.texture_seed,
                 scene_contrast: float = EVOLUTION_ENVIRONMENTS.scene_contrast, roads=ROAD_POOL, road_seed: int = 0,
                 perception: str = "rgb", sensor_preset: str = "standard", max_steps: int | None = None,
                 max_episode_steps: int | None = None, robot: RobotParams = RobotParams(), fitness: FitnessParams = FitnessParams(),
                 camera: Camera = Camera(), noise_amplitude: float = TrialSettings().noise_amplitude,
                 colour_space: str = TrialSettings().colour_space, reversal: bool = False):
        if not (isinstance(num_envs, (int, np.integer)) and num_envs >= 1):
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        check_perception(perception)
        check_reversal(perception, reversal)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.scene_keys, self.scenes = resolve_scenes(scene, textures, texture_seed, scene_contrast)
        self.roads = resolve_roads(roads, road_seed)
        self.perception, self.sensor_preset, self.camera = perception, sensor_preset, camera
        self.max_steps = effective_max_steps(max_steps=max_steps, max_episode_steps=max_episode_steps)
        self.single_observation_space = observation_space(perception, camera)
        self.reversal = bool(reversal)
        self.single_action_space = action_space(perception, self.reversal)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        # world w = scene index × pool size + road index: every map of the pool, built once
        self._worlds = prepare_worlds([(s, r) for s in self.scenes for r in self.roads], camera, sensor_preset)
        self.noise_amplitude = float(noise_amplitude)
        self._batch = RobotBatch(self.num_envs, camera.grid * camera.grid, perception, self.max_steps, robot, fitness,
                                 noise_amplitude=self.noise_amplitude, colour_space=colour_space, reversal=self.reversal)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._episode_scene = np.zeros(self.num_envs, np.int64)
        self._episode_road = np.zeros(self.num_envs, np.int64)
        self._autoreset = np.zeros(self.num_envs, np.bool_)
        self._left_road = np.zeros(self.num_envs, np.bool_)
        self._started = False

    def _seeds(self, seed) -> list:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed must be None, an int or a list of num_envs = {self.num_envs} seeds, got {len(seeds)}")
        return seeds

    def _start_episode(self, i: int, seed, options: dict | None) -> None:
        """Sub-environment i's next episode, drawn as a single environment's reset draws it."""
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        episode = draw_episode(self._rngs[i], self.scene_keys, len(self.roads), EVOLUTION_ENVIRONMENTS.start_heading_deg, options)
        self._episode_scene[i], self._episode_road[i] = episode.scene, episode.road
        world = episode.scene * len(self.roads) + episode.road
        self._batch.place(i, world, *episode_start(self.roads[episode.road], episode), episode.noise_seed)

    def reset(self, *, seed=None, options: dict | None = None):
        if isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, np.bool_)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (self.num_envs,) and mask.any()):
            raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) with a True value")
        elif not self._started and not mask.all():
            raise ResetNeeded("the first reset() must reset every sub-environment (no reset_mask)")
        if isinstance(options.get("road"), Road):
            raise ValueError("options['road'] must be an index into the road pool: a vector environment's roads are "
                             "fixed at construction (pass roads=[...] there)")
        seeds = self._seeds(seed)
        for i in np.flatnonzero(mask):
            self._start_episode(int(i), seeds[i], options)
        self._batch.step(self._worlds, np.where(mask, OBSERVE, SKIP))
        self._autoreset[mask] = False
        self._left_road[mask] = False
        self._started = True
        return self._observations(), self._infos()

    def step(self, actions):
        if not self._started:
            raise ResetNeeded("call reset() before step()")
        for i in np.flatnonzero(self._autoreset):
            self._start_episode(int(i), None, None)
        what = np.where(self._autoreset, OBSERVE, STEP)
        rewards, terminated, truncated = self._batch.step(self._worlds, what, actions)
        self._left_road = terminated.copy()
        self._autoreset = terminated | truncated
        return self._observations(), rewards, terminated, truncated, self._infos()

    def _observations(self) -> np.ndarray:
        return self._batch.obs.reshape(self.observation_space.shape).copy()

    def _infos(self) -> dict:
        s = self._batch.state
        names = np.array([sc.name for sc in self.scenes], dtype=object)
        info = {"scene": names[self._episode_scene], "road": self._episode_road.copy(), "tile": s[:, TILE].astype(np.int64),
                "steps": s[:, STEPS].astype(np.int64), "left_road": self._left_road.copy(), "pose": s[:, :3].copy(),
                "reversed": s[:, REVERSED] != 0.0}
        return {**info, **{f"_{k}": np.ones(self.num_envs, np.bool_) for k in info}}

    def render(self):
        """The camera image of every sub-environment (the reference renderer: slow for many)."""
        if not self._started:
            raise ResetNeeded("call reset() before render(): there is no robot to show yet")
        if self.render_mode != "rgb_array":
            return None
        return tuple(render_camera(self.scenes[self._episode_scene[i]], self.roads[self._episode_road[i]], self._batch.state[i, :3], self.camera)
                     for i in range(self.num_envs))
