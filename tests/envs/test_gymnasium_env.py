import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from roadevo.evolution.engine import Environment, TrialEngine  # noqa: E402
from roadevo.scene.road import random_road  # noqa: E402
from roadevo.scene.scenes import colour_scene  # noqa: E402


def test_passes_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    from roadevo.envs.gymnasium_env import RoadFollowingEnv

    check_env(RoadFollowingEnv(max_steps=20), skip_render_check=True)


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
