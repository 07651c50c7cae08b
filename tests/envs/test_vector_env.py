"""The native vector environment against N single environments, and its Gymnasium contract."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import roadevo  # noqa: E402,F401  (registers the environment)
from roadevo.envs import ENV_ID  # noqa: E402
from roadevo.envs.gymnasium_env import RoadFollowingEnv  # noqa: E402
from roadevo.envs.vector_env import RoadFollowingVectorEnv  # noqa: E402
from roadevo.scene.road import random_road  # noqa: E402


@pytest.fixture(scope="module")
def short_roads():
    """Two 6-tile roads: small world maps, episodes that end within a few dozen steps."""
    rng = np.random.default_rng(5)
    return [random_road(rng, 6, 20.0, "left"), random_road(rng, 6, 20.0, "right")]


def _policy(rng, n, size):
    """Seeded actions that mix fast driving with hard turns, so episodes both truncate and leave the road."""
    a = rng.uniform(-1.0, 1.0, (n, size))
    a[:, :2] = np.clip(a[:, :2] * 0.6 + np.array([0.7, 0.5]), -1, 1)
    return a.astype(np.float32)


@pytest.mark.parametrize("perception, scene, reversal", [("rgb", (1, 3), False), ("dynamic", 2, False), ("grey", (2, 3), False),
                                                       ("dynamic", (1, 3), True)])
def test_vector_env_equals_single_envs_with_the_same_seeds(short_roads, perception, scene, reversal):
    """Same seeds, same actions: the vector env's observations, rewards, ends and infos are
    bit for bit those of Gymnasium's SyncVectorEnv over single environments, autoresets included."""
    n, kwargs = 3, dict(scene=scene, roads=short_roads, perception=perception, max_steps=22, reversal=reversal)
    vec = RoadFollowingVectorEnv(n, **kwargs)
    sync = gym.vector.SyncVectorEnv([lambda: RoadFollowingEnv(**kwargs) for _ in range(n)])
    obs_v, info_v = vec.reset(seed=11)
    obs_s, info_s = sync.reset(seed=11)
    assert obs_v.shape == obs_s.shape == vec.observation_space.shape and np.array_equal(obs_v, obs_s)
    rng = np.random.default_rng(0)
    ends = {"terminated": 0, "truncated": 0}
    for _ in range(70):
        actions = _policy(rng, n, vec.single_action_space.shape[0])
        out_v = vec.step(actions)
        out_s = sync.step(actions)
        for a, b in zip(out_v[:4], out_s[:4]):
            assert np.array_equal(a, b)
        for key in ("tile", "steps", "left_road", "road", "scene", "reversed"):
            assert np.array_equal(out_v[4][key], out_s[4][key]), key
        assert np.array_equal(out_v[4]["pose"], np.stack(out_s[4]["pose"]))
        ends["terminated"] += int(out_v[2].sum())
        ends["truncated"] += int(out_v[3].sum())
    assert ends["terminated"] > 0 and ends["truncated"] > 0  # both kinds of end, and the autoresets after them
    assert vec.observation_space.contains(out_v[0])


def test_next_step_autoreset(short_roads):
    vec = RoadFollowingVectorEnv(2, scene=1, roads=short_roads, max_steps=3)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    vec.reset(seed=1)
    for _ in range(3):
        _, _, terminated, truncated, info = vec.step(np.full((2, 2), 0.5, np.float32))
    assert truncated.all() and not terminated.any() and (info["steps"] == 3).all()
    obs, reward, terminated, truncated, info = vec.step(np.full((2, 2), 0.5, np.float32))
    assert (reward == 0).all() and not terminated.any() and not truncated.any() and (info["steps"] == 0).all()
    assert np.allclose(info["pose"][:, :2], np.stack([short_roads[r].centres[0] for r in info["road"]]))


def test_world_maps_are_built_once(short_roads, monkeypatch):
    import roadevo.envs.worlds as worlds

    calls = []
    real = worlds.build_sensor_maps
    monkeypatch.setattr(worlds, "build_sensor_maps", lambda pairs, *a, **k: calls.append(len(pairs)) or real(pairs, *a, **k))
    vec = RoadFollowingVectorEnv(4, scene=(1, 2), roads=short_roads, max_steps=4)
    vec.reset(seed=0)
    for _ in range(12):  # three episodes each
        vec.step(np.full((4, 2), 0.9, np.float32))
    vec.reset(seed=1)
    assert calls == [4]  # one build of the 2 scenes x 2 roads, none on any reset


def test_reset_mask_resets_only_the_masked(short_roads):
    vec = RoadFollowingVectorEnv(3, scene=1, roads=short_roads)
    obs0, _ = vec.reset(seed=4)
    for _ in range(5):
        obs, *_ = vec.step(np.full((3, 2), 0.6, np.float32))
    mask = np.array([True, False, True])
    again, info = vec.reset(seed=4, options={"reset_mask": mask})
    assert np.array_equal(again[mask], obs0[mask]) and np.array_equal(again[~mask], obs[~mask])
    assert list(info["steps"]) == [0, 5, 0]


def test_make_vec_uses_the_native_vector_env_and_its_options(short_roads):
    envs = gym.make_vec(ENV_ID, num_envs=2, scene=3, roads=short_roads, perception="grey")
    assert isinstance(envs.unwrapped, RoadFollowingVectorEnv)
    assert envs.unwrapped.max_steps == gym.spec(ENV_ID).max_episode_steps
    obs, info = envs.reset(seed=0, options={"road": 1, "heading_deg": 0.0})
    assert obs.shape == (2, 25) and list(info["road"]) == [1, 1] and list(info["scene"]) == ["scene3"] * 2
    envs.close()


def test_vector_env_errors_name_the_argument(short_roads):
    with pytest.raises(ValueError, match="num_envs"):
        RoadFollowingVectorEnv(0, roads=short_roads)
    vec = RoadFollowingVectorEnv(2, scene=1, roads=short_roads)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        vec.step(np.zeros((2, 2)))
    with pytest.raises(gym.error.ResetNeeded, match="render"):
        vec.render()
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="actions must have shape"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        vec.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="road pool"):
        vec.reset(options={"road": short_roads[0]})
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1, 2, 3])


def test_noise_amplitude_is_the_engines(short_roads):
    """The noise channel (R in scene 1) is the engine's draw through its amplitude formula, in both envs."""
    from roadevo._random import noise_channel_value, uniform_at_numpy

    kwargs = dict(scene=1, roads=short_roads, noise_amplitude=0.5)
    vec = RoadFollowingVectorEnv(2, **kwargs)
    single = RoadFollowingEnv(**kwargs)
    obs_v, _ = vec.reset(seed=3, options={"noise_seed": 99})
    obs_s, _ = single.reset(seed=3, options={"noise_seed": 99})
    for _ in range(2):
        obs_v, *_ = vec.step(np.full((2, 2), 0.5, np.float32))
        obs_s, *_ = single.step([0.5, 0.5])
    expected = noise_channel_value(uniform_at_numpy(99, 2 * 25 + np.arange(25)), 0.5)
    assert np.array_equal(obs_s[:, 0], expected) and np.array_equal(obs_v[0], obs_s)  # seed 3 in both
    assert np.array_equal(obs_v[1][:, 0], expected)  # seed 4: another episode, the same noise seed
    assert 0.25 <= expected.min() and expected.max() <= 0.75
