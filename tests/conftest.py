import numpy as np
import pytest

from roadevo.scene.road import random_road
from roadevo.scene.scenes import colour_scene
from roadevo.trial.engine import Environment


@pytest.fixture(scope="session")
def six_environments():
    """An evolution-like set: 2 roads x 3 colour scenes, seeded."""
    rng = np.random.default_rng(2024)
    envs = []
    for side in ("left", "right"):
        road = random_road(rng, 20, 20.0, side)
        for s in (1, 2, 3):
            envs.append(Environment(colour_scene(s), road, float(np.radians(rng.uniform(-30, 30))), int(rng.integers(2**62))))
    return envs
