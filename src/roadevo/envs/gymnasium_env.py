"""A Gymnasium environment of the paper's task, built from the engine's own pieces.

``RoadFollowingEnv`` is one robot stepped from Python through the same Numba step as the
vector environment (:mod:`roadevo.envs.kernels`, with one robot): the fast sensor, the
counter-based noise channel, the differential drive, the on-road test and the fitness
terms are the batched engine's functions, so an episode's return equals the engine's trial
fitness (a test holds it to that). Registered as ``roadevo/RoadFollowing-v0`` when
``roadevo`` is imported (see :mod:`roadevo.envs`).

Needs the optional dependency: ``pip install roadevo[gym]``.
"""

from __future__ import annotations

import math

import numpy as np

from roadevo.camera.camera import Camera
from roadevo.envs.kernels import OBSERVE, PERCEPTIONS, STEP, STATE_COLUMNS, RobotBatch, action_size, check_reversal
from roadevo.envs.worlds import EVOLUTION_ENVIRONMENTS, Episode, Worlds, draw_episode, prepare_worlds, resolve_roads, resolve_scenes
from roadevo.errors import OptionalDependencyError
from roadevo.robot.kinematics import RobotParams
from roadevo.scene.road import Road
from roadevo.scene.scenes import Scene
from roadevo.trial.engine import TrialSettings
from roadevo.trial.fitness import FitnessParams

try:
    import gymnasium as gym
    from gymnasium import spaces
    from gymnasium.error import ResetNeeded
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise OptionalDependencyError("the Gymnasium environment needs gymnasium: pip install 'roadevo[gym]'") from e

MAX_STEPS = TrialSettings().max_steps
"""Default episode length: the engine's trial length (paper: 180 steps of 0.2 s)."""
ROAD_POOL = 4
"""Default size of the road pool (each (scene, road) world map holds about 22 MB)."""
RENDER_FPS = 5
"""One control step is 0.2 s of simulated time."""


def observation_space(perception: str, camera: Camera) -> spaces.Box:
    """One robot's observation space for a perception (see ``roadevo.envs.kernels.PERCEPTIONS``)."""
    cells = camera.grid * camera.grid
    return spaces.Box(0.0, 1.0, (cells, 3) if perception == "rgb" else (cells,), np.float64)


def action_space(perception: str, reversal: bool = False) -> spaces.Box:
    """One robot's action space: (M_L, M_R) in [-1, 1], for 'dynamic' three colour weights in
    [0, 1], and with ``reversal`` the reversal output in [0, 1]."""
    n = action_size(perception, reversal)
    low = np.array([-1.0, -1.0, 0.0, 0.0, 0.0, 0.0][:n], np.float32)
    return spaces.Box(low, np.ones(n, np.float32), (n,), np.float32)


def check_perception(perception: str) -> None:
    if perception not in PERCEPTIONS:
        raise ValueError(f"unknown perception {perception!r}: expected one of {', '.join(PERCEPTIONS)}")


def episode_start(road: Road, episode: Episode) -> tuple[float, float, float]:
    """The start pose: on the first tile's centre, heading ``episode.heading_deg`` off the first tile's."""
    return float(road.centres[0, 0]), float(road.centres[0, 1]), float(road.headings[0] + math.radians(episode.heading_deg))


def render_camera(scene: Scene, road: Road, pose, camera: Camera) -> np.ndarray:
    """The reference renderer's camera image at ``pose`` as (height, width, 3) uint8."""
    from roadevo.camera.render import render

    return (np.clip(render(scene, road, np.asarray([pose], np.float64), camera)[0], 0, 1) * 255).round().astype(np.uint8)


def effective_max_steps(**limits) -> int:
    """The smallest of the named episode lengths that are not None (default :data:`MAX_STEPS`)."""
    given = {name: v for name, v in limits.items() if v is not None}
    for name, v in given.items():
        if not (isinstance(v, (int, np.integer)) and v >= 1):
            raise ValueError(f"{name} (an episode length) must be an integer >= 1, got {v!r}")
    return int(min(given.values())) if given else MAX_STEPS


class RoadFollowingEnv(gym.Env):
    """## Description

    The task of "Evolving robust road following with dynamic colour perception" (ECAL 2013):
    a simulated Pioneer 3-AT with a forward camera drives along a road of square tiles
    whose texture differs from the ground's in some colour channels only. The camera image
    is seen as a 5 × 5 grid of R, G, B means (the fast sensor of the evolution engine), and
    in the colour scenes one channel carries only noise.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: (M_L, M_R), the left and right wheel commands; a wheel
    turns at M · S_max (S_max = 300 mm/s), each step lasting 0.2 s. Values outside the box
    are clipped. With ``perception="dynamic"`` the action is ``Box([-1, -1, 0, 0, 0], 1, (5,))``:
    the wheels, then the weights of R, G and B in the next observations (normalised to sum 1).
    With ``reversal=True`` as well, ``Box([-1, -1, 0, 0, 0, 0], 1, (6,))``: a sixth component,
    the reversal output, reverses the next observations (each value v seen as 1 − v) while it
    is above 0.5 (``roadevo.controller.ctrnn.REVERSAL_THRESHOLD``), as the engine's reversal
    neuron does (``trial.reversal_neuron``, the paper's proposal for Test II's textures).

    ## Observation Space

    ``perception="rgb"`` (default): ``Box(0, 1, (25, 3), float64)``, the grid's raw R, G, B
    means, cells row by row from the top left, the scene's noise channel already replaced by
    U(0, 1) draws (see ``noise_amplitude``). ``"grey"``: ``Box(0, 1, (25,), float64)``, each cell's (R + G + B) / 3.
    ``"dynamic"``: ``Box(0, 1, (25,), float64)``, each cell's α R + β G + γ B with the weights
    of the latest action (1/3 each after a reset). With ``colour_space`` other than ``"rgb"``
    the three channels are that space's components instead (e.g. Y, Cb, Cr), in every perception.

    ## Rewards

    Each step g(S_l, S_r) / T, the wheel term of the paper's equation 6 over T = 180: fast,
    straight driving scores. At the episode's end, plus what makes the return equal the
    engine's trial fitness f_e (equation 5): the distance term H · D_a / D_r (H = 1000, D_a the
    straight-line distance covered, D_r that from the first tile to the last), times η = 0.5
    if the robot is still on the first tile and λ = 1.2 if it never left the road.

    ## Starting State

    On the centre of the first tile of a road from the pool, heading U(-30°, 30°) off the
    tile's, in a scene drawn uniformly from the environment's scenes, with a fresh noise seed;
    all from the seeded ``np_random``. ``reset(options=...)`` fixes any of: ``"scene"`` (a
    scene number, or a (road, ground) texture pair), ``"road"`` (an index into the pool, or
    any :class:`roadevo.scene.road.Road`, whose map is then built), ``"heading_deg"``,
    ``"noise_seed"``.

    ## Episode End

    Termination: the robot leaves the road (its centre farther than 0.60 m from every tile
    centre). Truncation: ``max_steps`` steps (registered with ``max_episode_steps=180``; pass
    ``max_steps`` to change the length, so that the final reward comes at the last step).

    ## Arguments

    ```python
    import gymnasium as gym
    import roadevo  # registers the environment

    env = gym.make("roadevo/RoadFollowing-v0", scene=None, textures=None, roads=4, road_seed=0,
                   perception="rgb", sensor_preset="standard", max_steps=180, render_mode=None)
    envs = gym.make_vec("roadevo/RoadFollowing-v0", num_envs=1024)  # native: one Numba call per step
    ```

    - ``scene``: colour scene 1, 2 or 3 of the paper's Table 1, a sequence of them, or None
      (all three, as evolution sees them).
    - ``textures``: instead of colour scenes, a (road, ground) pair of texture names (those of
      Test II: ``roadevo.scene.texture.TEXTURE_NAMES``, or image files) or a list of pairs;
      these scenes have no noise channel. ``sensor_preset="precise"`` meets the sensor's
      fidelity contract in them.
    - ``texture_seed``: seed of the procedural textures (evolution's default 0).
    - ``scene_contrast``: H − L of the colour scenes, each informative channel's road/ground
      difference (evolution's default 0.6; as the config's ``environments.scene_contrast``).
    - ``roads``: the road pool, an int (that many evolution-style roads, 20 tiles, bends
      within ±20°, first bends alternating left and right, drawn from ``road_seed``), a Road
      or a list of Roads. Each (scene, road) world map is built once, on first use.
    - ``perception``: ``"rgb"``, ``"grey"`` or ``"dynamic"`` (see Observation Space).
    - ``sensor_preset``: ``"standard"`` (evolution's), ``"precise"`` or ``"fast"``.
    - ``max_steps``: episode length (default 180).
    - ``noise_amplitude``: a, the noise channel's draws being U(0.5 − a/2, 0.5 + a/2)
      (default 1: U(0, 1), the paper's; as the engine's ``trial.noise_amplitude``).
    - ``colour_space``: ``"rgb"`` (the camera's channels, the paper's), ``"ycbcr"`` or
      ``"opponent"``: the components the observation holds (``roadevo.camera.colour_space``;
      as the engine's ``trial.colour_space``), each the camera's noisy R, G, B mapped into [0, 1].
    - ``reversal``: with ``perception="dynamic"``, the reversal output as a sixth action
      component (see Action Space; default False, the paper's network).
    - ``render_mode``: None or ``"rgb_array"`` (the reference renderer's 250 × 200 camera image).
    - ``robot``, ``fitness``, ``camera``: :class:`~roadevo.robot.kinematics.RobotParams`,
      :class:`~roadevo.trial.fitness.FitnessParams`, :class:`~roadevo.camera.camera.Camera`.

    ## Version History

    - v0: first registered version: road pool, scene / texture / perception options, the
      native vector environment (:class:`roadevo.envs.vector_env.RoadFollowingVectorEnv`).
      Options added since: ``scene_contrast`` (its default follows evolution's), and
      ``colour_space`` and ``reversal``, whose defaults (RGB, off) keep the v0 task.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, *, render_mode: str | None = None, scene=None, textures=None,
                 texture_seed: int = EVOLUTION_ENVIRONMENTS.texture_seed,
                 scene_contrast: float = EVOLUTION_ENVIRONMENTS.scene_contrast, roads=ROAD_POOL, road_seed: int = 0,
                 perception: str = "rgb", sensor_preset: str = "standard", max_steps: int | None = None,
                 robot: RobotParams = RobotParams(), fitness: FitnessParams = FitnessParams(), camera: Camera = Camera(),
                 noise_amplitude: float = TrialSettings().noise_amplitude, colour_space: str = TrialSettings().colour_space,
                 reversal: bool = False):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        check_perception(perception)
        check_reversal(perception, reversal)
        self.render_mode = render_mode
        self.scene_keys, self.scenes = resolve_scenes(scene, textures, texture_seed, scene_contrast)
        self.roads = resolve_roads(roads, road_seed)
        self.perception, self.sensor_preset = perception, sensor_preset
        self.max_steps = effective_max_steps(max_steps=max_steps)
        self.robot, self.fitness, self.camera = robot, fitness, camera
        self.observation_space = observation_space(perception, camera)
        self.reversal = bool(reversal)
        self.action_space = action_space(perception, self.reversal)
        self.noise_amplitude = float(noise_amplitude)
        self._batch = RobotBatch(1, camera.grid * camera.grid, perception, self.max_steps, robot, fitness,
                                 noise_amplitude=self.noise_amplitude, colour_space=colour_space, reversal=self.reversal)
        self._worlds_cache: dict[tuple[int, int], Worlds] = {}
        self._custom: tuple[Road, Worlds] | None = None
        self._worlds: Worlds | None = None

    def _worlds_for(self, scene: int, road) -> Worlds:
        """The (one-world) maps of a scene and a pool road (built once) or a given Road (kept while it is in use)."""
        if isinstance(road, Road):
            if self._custom is None or self._custom[0] is not road or self._custom[1].scenes[0] is not self.scenes[scene]:
                self._custom = (road, prepare_worlds([(self.scenes[scene], road)], self.camera, self.sensor_preset))
            return self._custom[1]
        key = (scene, road)
        if key not in self._worlds_cache:
            self._worlds_cache[key] = prepare_worlds([(self.scenes[scene], self.roads[road])], self.camera, self.sensor_preset)
        return self._worlds_cache[key]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        custom = options.pop("road") if isinstance(options.get("road"), Road) else None
        episode = draw_episode(self.np_random, self.scene_keys, len(self.roads), EVOLUTION_ENVIRONMENTS.start_heading_deg, options)
        road = custom if custom is not None else self.roads[episode.road]
        self._worlds = self._worlds_for(episode.scene, road if custom is not None else episode.road)
        self._scene, self._road, self._road_index = self.scenes[episode.scene], road, (-1 if custom is not None else episode.road)
        self._batch.place(0, 0, *episode_start(road, episode), episode.noise_seed)
        self._batch.step(self._worlds, np.array([OBSERVE]))
        self._left_road = False
        return self._observation(), self._info()

    def step(self, action):
        if self._worlds is None:
            raise ResetNeeded("call reset() before step()")
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape} for perception {self.perception!r}, got {action.shape}")
        rewards, terminated, truncated = self._batch.step(self._worlds, np.array([STEP]), action[None])
        self._left_road = bool(terminated[0])
        return self._observation(), float(rewards[0]), bool(terminated[0]), bool(truncated[0]), self._info()

    def _observation(self) -> np.ndarray:
        return self._batch.obs[0].reshape(self.observation_space.shape).copy()

    def _info(self) -> dict:
        s = dict(zip(STATE_COLUMNS, self._batch.state[0]))
        return {"scene": self._scene.name, "road": self._road_index, "tile": int(s["tile"]), "steps": int(s["steps"]),
                "left_road": self._left_road, "pose": np.array([s["x"], s["y"], s["heading"]]), "reversed": bool(s["reversed"])}

    def render(self):
        if self._worlds is None:
            raise ResetNeeded("call reset() before render(): there is no robot to show yet")
        if self.render_mode != "rgb_array":
            return None
        return render_camera(self._scene, self._road, self._batch.state[0, :3], self.camera)
