import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from roadevo.scene.road import random_road  # noqa: E402
from roadevo.scene.scenes import colour_scene  # noqa: E402
from roadevo.trial.engine import Environment, TrialEngine  # noqa: E402


def test_passes_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    from roadevo.envs.gymnasium_env import RoadFollowingEnv

    check_env(RoadFollowingEnv(max_steps=20), skip_render_check=True)  # the registered id with render: below


def test_return_equals_engine_fitness_for_a_fixed_policy():
    """Drive with the outputs the engine's straight-driving genome produces: both must agree."""
    from roadevo.envs.gymnasium_env import RoadFollowingEnv
    from tests.helpers import straight_driver_genome

    road = random_road(np.random.default_rng(8), 20, 20.0, "left")
    env = RoadFollowingEnv()
    obs, _ = env.reset(seed=1, options={"scene": 2, "road": road, "heading_deg": 5.0, "noise_seed": 77})
    genome = straight_driver_genome()
    engine = TrialEngine([Environment(colour_scene(2), road, road.headings[0] + math.radians(5.0), 77)])
    res = engine.run(genome[None], trace=True)
    n = int(res.steps[0, 0])
    speeds = res.trace[0, 0, :n, 4:6] / 300.0
    total, steps, done = 0.0, 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(speeds[steps])
        total += reward
        steps += 1
        done = terminated or truncated
    assert steps == n and terminated == bool(res.left_road[0, 0])
    assert math.isclose(total, res.fitness[0, 0], rel_tol=1e-9)
    assert obs.shape == (25, 3) and 0 <= obs.min() and obs.max() <= 1


def test_seeded_resets_are_reproducible():
    from roadevo.envs.gymnasium_env import RoadFollowingEnv

    a, b = RoadFollowingEnv(), RoadFollowingEnv()
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    assert np.array_equal(oa, ob)
    for _ in range(5):
        ra = a.step([0.5, 0.4])
        rb = b.step([0.5, 0.4])
        assert np.array_equal(ra[0], rb[0]) and ra[1] == rb[1]


def test_registered_and_passes_the_env_checker_with_render_check():
    import roadevo  # noqa: F401
    from gymnasium.utils.env_checker import check_env

    from roadevo.envs import ENV_ID, MAX_EPISODE_STEPS
    from roadevo.trial.engine import TrialSettings

    spec = gym.spec(ENV_ID)
    assert spec.max_episode_steps == MAX_EPISODE_STEPS == TrialSettings().max_steps
    assert spec.vector_entry_point == "roadevo.envs.vector_env:RoadFollowingVectorEnv"
    road = random_road(np.random.default_rng(1), 6, 20.0, "left")
    env = gym.make(ENV_ID, roads=[road], scene=1, max_steps=20)
    check_env(env.unwrapped, skip_render_check=False)
    frame_env = gym.make(ENV_ID, roads=[road], render_mode="rgb_array")
    frame_env.reset(seed=0)
    frame = frame_env.render()
    assert frame.dtype == np.uint8 and frame.shape == (200, 250, 3)


def test_render_and_step_before_reset_say_to_reset():
    from roadevo.envs.gymnasium_env import RoadFollowingEnv

    env = RoadFollowingEnv(render_mode="rgb_array")
    with pytest.raises(gym.error.ResetNeeded, match=r"reset\(\) before render\(\)"):
        env.render()
    with pytest.raises(gym.error.ResetNeeded, match=r"reset\(\) before step\(\)"):
        env.step([0.0, 0.0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(scene=4), "scene must be a colour scene"), (dict(perception="hsv"), "unknown perception"),
    (dict(roads=0), "roads must be >= 1"), (dict(scene=1, textures=("sand", "grass")), "either scene"),
    (dict(textures=("sand",)), "textures must be"), (dict(max_steps=0), "max_steps \\(an episode length\\)"),
    (dict(scene_contrast=1.5), "scene contrast 1.5: expected H - L in \\[0, 1\\]"),
    (dict(colour_space="hsv"), "unknown colour space 'hsv'"),
    (dict(reversal=True), "reversal needs perception 'dynamic'"), (dict(perception="dynamic", reversal=1), "reversal must be True or False"),
])
def test_bad_arguments_are_named(kwargs, match):
    from roadevo.envs.gymnasium_env import RoadFollowingEnv

    with pytest.raises(ValueError, match=match):
        RoadFollowingEnv(**kwargs)


def test_the_colour_scenes_take_the_configs_contrast():
    from roadevo.envs.gymnasium_env import RoadFollowingEnv
    from roadevo.envs.vector_env import RoadFollowingVectorEnv

    assert RoadFollowingEnv(scene=2).scenes == (colour_scene(2),)
    assert RoadFollowingEnv(scene=2, scene_contrast=0.6).scenes == (colour_scene(2, 0, 0.6),)
    assert RoadFollowingVectorEnv(2, scene=(1, 3), scene_contrast=0.6, roads=1).scenes == (
        colour_scene(1, 0, 0.6), colour_scene(3, 0, 0.6))


def test_reset_options_are_checked_and_textures_have_no_noise():
    from roadevo.envs.gymnasium_env import RoadFollowingEnv

    road = random_road(np.random.default_rng(2), 6, 20.0, "right")
    env = RoadFollowingEnv(textures=[("sand", "grass"), ("asphalt1", "grass")], roads=[road])
    obs, info = env.reset(seed=0, options={"scene": ("asphalt1", "grass")})
    assert info["scene"] == "asphalt1/grass" and env._worlds.noise_channel[0] == -1
    with pytest.raises(ValueError, match="options\\['scene'\\]"):
        env.reset(options={"scene": 1})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"speed": 1})
    with pytest.raises(ValueError, match="road pool"):
        env.reset(options={"road": 3})


@pytest.mark.parametrize("space", ["ycbcr", "opponent"])
def test_other_colour_spaces_observe_the_components_of_the_noisy_rgb_grid(space):
    """The same episode in RGB and in another space: the observations are the space's components
    of the RGB grid, step by step, as they are ('rgb') and mixed by the latest weights
    ('dynamic'); the env checker passes and the vector environment takes the option too."""
    from gymnasium.utils.env_checker import check_env

    from roadevo.camera.colour_space import to_components
    from roadevo.envs.gymnasium_env import RoadFollowingEnv
    from roadevo.envs.vector_env import RoadFollowingVectorEnv

    options = {"scene": 1, "road": 0, "heading_deg": 0.0, "noise_seed": 5}
    wheels, weights = [0.6, 0.55], np.array([0.2, 0.7, 0.1])
    for perception in ("rgb", "dynamic"):
        raw, other = RoadFollowingEnv(), RoadFollowingEnv(perception=perception, colour_space=space)
        raw_obs, _ = raw.reset(seed=3, options=options)
        obs, _ = other.reset(seed=3, options=options)
        mix = np.full(3, 1 / 3)  # after a reset
        for _ in range(4):
            expected = to_components(raw_obs, space)
            np.testing.assert_allclose(obs, expected if perception == "rgb" else expected @ mix, rtol=0, atol=1e-12)
            raw_obs, *_ = raw.step(wheels)
            obs, *_ = other.step(wheels if perception == "rgb" else [*wheels, *weights])
            mix = weights / weights.sum()
    assert not np.allclose(to_components(raw_obs, space), raw_obs)  # the space changes what is seen
    check_env(RoadFollowingEnv(max_steps=10, colour_space=space), skip_render_check=True)
    assert RoadFollowingVectorEnv(2, colour_space=space, roads=1).reset(seed=0)[0].shape == (2, 25, 3)


def test_the_reversal_output_reverses_the_mix_as_the_engines_reversal_neuron_does():
    """Drive the environment with what a network with the reversal neuron did in the engine
    (its wheels, then the next step's weights and reversal): every observation is the engine's
    next sensor values (mixed, and 1 - v while reversed), and the return its trial fitness."""
    from gymnasium.utils.env_checker import check_env

    from roadevo.envs.gymnasium_env import RoadFollowingEnv
    from roadevo.trial.engine import TRACE_ALPHA, TRACE_GAMMA, TRACE_REVERSED, TRACE_S_LEFT, TRACE_S_RIGHT, TRACE_SENSOR, TrialSettings

    road = random_road(np.random.default_rng(8), 20, 20.0, "left")
    engine = TrialEngine([Environment(colour_scene(2), road, road.headings[0] + math.radians(5.0), 77)], TrialSettings(reversal_neuron=True))
    genomes = np.random.default_rng(0).uniform(0.0, 1.0, (256, 249))
    res = engine.run(genomes, trace=True)
    steps = res.steps[:, 0].astype(int)
    reversed_share = np.array([res.trace[k, 0, 1:n, TRACE_REVERSED].mean() for k, n in enumerate(steps)])
    toggling = np.flatnonzero((steps >= 100) & (reversed_share > 0.2) & (reversed_share < 0.8))
    assert toggling.size  # a seeded network whose reversal neuron switches on and off along a long trial
    k = int(toggling[0])
    n, trace = int(steps[k]), res.trace[k, 0]

    env = RoadFollowingEnv(perception="dynamic", reversal=True)
    assert env.action_space.shape == (6,)
    env.reset(seed=1, options={"scene": 2, "road": road, "heading_deg": 5.0, "noise_seed": 77})
    total = 0.0
    for t in range(n):
        nxt = trace[min(t + 1, n - 1)]
        action = [*(trace[t, [TRACE_S_LEFT, TRACE_S_RIGHT]] / 300.0), *nxt[TRACE_ALPHA : TRACE_GAMMA + 1], nxt[TRACE_REVERSED]]
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if t + 1 < n:
            np.testing.assert_allclose(obs, trace[t + 1, TRACE_SENSOR:], rtol=0, atol=1e-12)
            assert info["reversed"] == bool(trace[t + 1, TRACE_REVERSED])
    assert terminated == bool(res.left_road[k, 0]) and truncated == (not terminated)
    assert math.isclose(total, res.fitness[k, 0], rel_tol=1e-9)
    check_env(RoadFollowingEnv(max_steps=10, perception="dynamic", reversal=True), skip_render_check=True)
