import math

import numba
import numpy as np
import pytest

from roadevo.controller import ctrnn
from roadevo.evaluation.oracle import oracle_trial
from roadevo.trial import engine
from roadevo.scene.road import bend_road, straight_road
from roadevo.scene.scenes import colour_scene
from roadevo.trial.engine import Environment, TrialEngine, TrialSettings
from tests.helpers import straight_driver_genome


def _genomes(n, seed=11):
    return np.random.default_rng(seed).random((n, 243))


def test_engine_matches_numpy_oracle_step_by_step(six_environments):
    genomes = np.concatenate([_genomes(4), straight_driver_genome()[None]])
    engine = TrialEngine(six_environments)
    res = engine.run(genomes, trace=True)
    checked_long = 0
    for i in range(genomes.shape[0]):
        for e in (0, 4):
            summary, trace = oracle_trial(genomes[i], six_environments[e])
            n = res.steps[i, e]
            assert summary["steps"] == n
            assert np.allclose(res.trace[i, e, :n], trace, rtol=0, atol=1e-9)
            assert math.isclose(res.fitness[i, e], summary["fitness"], rel_tol=1e-12, abs_tol=1e-9)
            assert res.left_road[i, e] == summary["left_road"] and res.tiles_reached[i, e] == summary["tiles_reached"]
            checked_long += n > 20
    assert checked_long >= 2  # the comparison covered trials that actually drove


@pytest.mark.parametrize("perception", ["grey", "fixed"])
def test_frozen_perception_matches_oracle(six_environments, perception):
    settings = TrialSettings(perception=perception)
    g = _genomes(1, 5)[0]
    res = TrialEngine(six_environments[:3], settings).run(g[None], trace=True)
    for e in range(3):
        summary, trace = oracle_trial(g, six_environments[e], settings)
        n = res.steps[0, e]
        assert np.allclose(res.trace[0, e, :n], trace, atol=1e-9)
        mix = res.trace[0, e, :n, 6:9]
        assert np.allclose(mix, mix[0])  # never changes during the trial
        if perception == "grey":
            assert np.allclose(mix, 1 / 3)


def test_bit_identical_whatever_the_thread_count(six_environments):
    genomes = _genomes(12, 3)
    engine = TrialEngine(six_environments)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = engine.run(genomes)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = engine.run(genomes)
    finally:
        numba.set_num_threads(before)
    for name in ("fitness", "steps", "final_pose", "wheel_sum"):
        assert np.array_equal(getattr(one, name), getattr(many, name)), name


def test_common_random_numbers_same_genome_same_result(six_environments):
    g = _genomes(1, 9)
    res = TrialEngine(six_environments).run(np.concatenate([g, g, g]))
    assert np.array_equal(res.fitness[0], res.fitness[1]) and np.array_equal(res.fitness[0], res.fitness[2])


def test_straight_driver_succeeds_on_straight_road_and_fails_sharp_bend():
    scene = colour_scene(2)
    settings = TrialSettings(max_steps=1000, stop_at_penultimate=True)
    envs = [Environment(scene, straight_road(28), 0.0, 1), Environment(scene, bend_road(40, 28, "left"), 0.0, 1)]
    res = TrialEngine(envs, settings).run(straight_driver_genome()[None])
    assert res.tiles_reached[0, 0] >= 26 and not res.left_road[0, 0]
    assert res.left_road[0, 1] and res.tiles_reached[0, 1] < 10


def test_fitness_terms_of_a_straight_full_run():
    """Straight driver on a long straight road for the paper's 180 steps: never leaves, λ = 1.2."""
    env = Environment(colour_scene(1), straight_road(60), 0.0, 7)
    res = TrialEngine([env]).run(straight_driver_genome()[None])
    assert res.steps[0, 0] == 180 and not res.left_road[0, 0]
    s = res.wheel_sum[0, 0] / 180  # mean g per step; both wheels equal, so g = S_l + S_r
    dist = res.final_pose[0, 0, 0]
    assert math.isclose(dist, 180 * 0.2 * s / 2000, rel_tol=1e-9)  # x advanced = v * t
    d_ref = 59 * 0.75 * 1.4
    assert math.isclose(res.fitness[0, 0], 1.2 * (s + 1000 * dist / d_ref), rel_tol=1e-9)


def test_backwards_driver_stays_on_first_tile_and_is_halved():
    env = Environment(colour_scene(1), straight_road(20), 0.0, 7)
    res = TrialEngine([env]).run(straight_driver_genome(-1.0)[None])
    assert res.left_road[0, 0] and res.last_tile[0, 0] == 0
    s_sum = res.wheel_sum[0, 0]
    assert s_sum < 0
    expected = 0.5 * (s_sum / 180 + 1000 * res.distance_ratio[0, 0])
    assert math.isclose(res.fitness[0, 0], expected, rel_tol=1e-12)


def test_nonfinite_network_ends_the_trial_as_the_worst(six_environments):
    g = _genomes(1, 2)[0]
    engine = TrialEngine(six_environments[:1])
    bad = np.full((1, 243), np.nan)
    res = engine.run(np.concatenate([g[None], bad]))
    assert res.nonfinite[1, 0] and res.steps[1, 0] == 1
    assert res.fitness[1, 0] < -720 < res.fitness[0, 0]


def test_environments_sharing_a_world_share_its_map_with_identical_results():
    from roadevo.scene.road import random_road

    road = random_road(np.random.default_rng(3), 20, 20.0, "left")
    envs = [Environment(colour_scene(2), road, h, 9) for h in (0.0, 0.3, -0.3)]
    genomes = _genomes(3, 4)
    shared = TrialEngine(envs)
    assert shared.sensor.maps.n_worlds == 1
    separate = np.stack([TrialEngine([e]).run(genomes).fitness[:, 0] for e in envs], axis=1)
    assert np.array_equal(shared.run(genomes).fitness, separate)


def test_milder_noise_reading_matches_oracle_and_narrows_the_draws(six_environments):
    """trial.noise_amplitude: the engine's noise channel equals the oracle's and lies in
    [0.5 - a/2, 0.5 + a/2]; with a straight-driving genome the mixed input is seen in the trace."""
    settings = TrialSettings(noise_amplitude=0.2)
    g = straight_driver_genome()
    env = six_environments[0]
    res = TrialEngine([env], settings).run(g[None], trace=True)
    summary, trace = oracle_trial(g, env, settings)
    n = res.steps[0, 0]
    assert n == summary["steps"] and n > 5
    assert np.allclose(res.trace[0, 0, :n], trace, atol=1e-9)
    from roadevo._random import noise_channel_value, uniform_at_numpy

    u = uniform_at_numpy(env.noise_seed, np.arange(1000))
    v = noise_channel_value(u, 0.2)
    assert v.min() >= 0.4 and v.max() < 0.6 and abs(v.mean() - 0.5) < 0.01
    assert noise_channel_value(u, 1.0) is u  # the default reading: the draw itself
    harsh = TrialEngine([env]).run(g[None], trace=True)
    assert not np.array_equal(harsh.trace[0, 0, :n, 11:], res.trace[0, 0, :n, 11:])


def test_owners_of_the_choices_and_the_radius():
    """config.py takes the perceptions, sensor presets and on-road radius from their owners
    (the engine's modes, the sensor's presets, the road's radius), in the owners' order."""
    from roadevo.camera.sensor import PRESETS
    from roadevo.config import CHOICES, TrialConfig
    from roadevo.scene.road import ON_ROAD_RADIUS_M
    from roadevo.trial.engine import PERCEPTION_MODES

    assert CHOICES["trial.perception"] == tuple(PERCEPTION_MODES)
    assert CHOICES["trial.sensor_preset"] == tuple(PRESETS)
    assert TrialConfig().on_road_radius_m == ON_ROAD_RADIUS_M == TrialSettings().on_road_radius_m


def test_genome_layout_and_kernel_slots_follow_the_network_shape():
    from roadevo.controller import ctrnn
    from roadevo.trial import engine

    parts = [ctrnn.W_IN, ctrnn.W_HH, ctrnn.W_OUT, ctrnn.TAU, ctrnn.BIAS_HIDDEN]
    sizes = [ctrnn.N_INPUTS * ctrnn.N_HIDDEN, ctrnn.N_HIDDEN**2, ctrnn.N_HIDDEN * ctrnn.N_OUTPUTS, ctrnn.N_HIDDEN, ctrnn.N_HIDDEN]
    assert [p.stop - p.start for p in parts] == sizes
    assert [p.start for p in parts[1:]] == [p.stop for p in parts[:-1]] and parts[0].start == 0
    assert [ctrnn.W_IN_START, ctrnn.W_HH_START, ctrnn.W_OUT_START, ctrnn.TAU_START, ctrnn.BIAS_HIDDEN_START] == [p.start for p in parts]
    assert (ctrnn.BIAS_INPUT, ctrnn.BIAS_OUTPUT, ctrnn.GAIN, ctrnn.N_GENES) == tuple(parts[-1].stop + k for k in range(4))
    assert ctrnn.N_OUTPUTS == len(ctrnn.OUTPUT_NEURONS)
    assert engine.TRACE_COLUMNS[engine.TRACE_SENSOR] == "sensor_0" and len(engine.TRACE_COLUMNS) == engine.TRACE_SENSOR + ctrnn.N_INPUTS
    assert engine.TRACE_COLUMNS[engine.TRACE_TILE] == "tile" and engine.RESULT_SLOTS[engine.R_HEADING] == "heading"


@pytest.mark.slow
def test_a_second_process_loads_the_kernels_from_numbas_disk_cache():
    """The kernels take NamedTuple bundles; Numba must still cache them on disk across processes."""
    import subprocess
    import sys

    probe = ("import numpy as np\n"
             "from roadevo.trial.engine import Environment, TrialEngine, _run_trials\n"
             "from roadevo.scene.road import straight_road\n"
             "from roadevo.scene.scenes import colour_scene\n"
             "TrialEngine([Environment(colour_scene(1), straight_road(5), 0.0, 1)]).run(np.full((1, 243), 0.5), max_steps=5)\n"
             "print(sum(_run_trials.stats.cache_hits.values()), sum(_run_trials.stats.cache_misses.values()))\n")
    for _ in range(2):  # the first may compile and write the cache
        out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.split()
    hits, misses = map(int, out)
    assert hits == 1 and misses == 0


@pytest.mark.parametrize("perception", ["dynamic", "fixed"])
def test_the_reversal_neuron_matches_the_oracle(six_environments, perception):
    settings = TrialSettings(perception=perception, reversal_neuron=True)
    genomes = np.random.default_rng(1).random((4, ctrnn.N_GENES_WITH_REVERSAL))
    res = TrialEngine(six_environments, settings).run(genomes, trace=True)
    reversed_col = engine.TRACE_COLUMNS.index("reversed")
    seen = set()
    for i in range(genomes.shape[0]):
        for e in (0, 2, 4):
            summary, trace = oracle_trial(genomes[i], six_environments[e], settings)
            n = res.steps[i, e]
            assert summary["steps"] == n
            assert np.allclose(res.trace[i, e, :n], trace, rtol=0, atol=1e-9)
            assert math.isclose(res.fitness[i, e], summary["fitness"], rel_tol=1e-12, abs_tol=1e-9)
            flags = res.trace[i, e, :n, reversed_col]
            seen.update(np.unique(flags))
            if perception == "fixed":
                assert np.all(flags == flags[0])  # held at its start, as the mix is
    assert seen == {0.0, 1.0}  # both states were exercised


def test_a_firing_reversal_neuron_reverses_what_the_network_sees(six_environments):
    """Genes 0.5 put the biases at 0, so the hidden neurons start at σ(0) = 1/2: reversal weights
    of +10 each drive the neuron to σ(30), far above 1/2, and -10 each to σ(-30), far below."""
    g = _genomes(1, 3)[0]
    g[ctrnn.BIAS_HIDDEN] = 0.5
    g[ctrnn.BIAS_OUTPUT] = 0.5
    g[ctrnn.W_HH] = 0.5
    g[ctrnn.W_IN] = 0.5  # the hidden potentials stay at 0: the reversal neuron keeps its start state
    on, off = np.concatenate([g, np.ones(6)]), np.concatenate([g, np.zeros(6)])
    plain = TrialEngine(six_environments[:3]).run(g[None], trace=True)
    reversing = TrialEngine(six_environments[:3], TrialSettings(reversal_neuron=True)).run(np.stack([on, off]), trace=True)
    first = engine.TRACE_SENSOR
    np.testing.assert_allclose(reversing.trace[0, :, 0, first:], 1.0 - plain.trace[0, :, 0, first:], rtol=0, atol=1e-15)
    assert np.all(reversing.trace[0, :, :, engine.TRACE_REVERSED][reversing.trace[0, :, :, 0] >= 0] == 1.0)
    # never firing, it changes nothing: the 243-gene network's trials, bit for bit
    for name in ("fitness", "steps", "tiles_reached", "final_pose"):
        np.testing.assert_array_equal(getattr(reversing, name)[1], getattr(plain, name)[0])
    np.testing.assert_array_equal(np.delete(reversing.trace[1], engine.TRACE_REVERSED, axis=-1),
                                  np.delete(plain.trace[0], engine.TRACE_REVERSED, axis=-1))


def test_genomes_must_match_the_settings_reversal_neuron(six_environments):
    with pytest.raises(ValueError, match=r"\(n, 249\) for networks with the reversal neuron \(trial.reversal_neuron = true\)"):
        TrialEngine(six_environments[:1], TrialSettings(reversal_neuron=True)).run(_genomes(1))
    with pytest.raises(ValueError, match=r"\(n, 243\) for networks without"):
        TrialEngine(six_environments[:1]).run(np.full((1, 249), 0.5))


@pytest.mark.parametrize("space", ["ycbcr", "opponent"])
def test_other_colour_spaces_match_the_oracle(six_environments, space):
    """The engine mixes the colour space's components of the noisy camera channels, as the
    oracle's NumPy transform does; and a different space changes what the network sees."""
    settings = TrialSettings(colour_space=space)
    genomes = _genomes(3, 8)
    res = TrialEngine(six_environments, settings).run(genomes, trace=True)
    plain = TrialEngine(six_environments).run(genomes, trace=True)
    for i in range(genomes.shape[0]):
        for e in (0, 4):
            summary, trace = oracle_trial(genomes[i], six_environments[e], settings)
            n = res.steps[i, e]
            assert summary["steps"] == n
            assert np.allclose(res.trace[i, e, :n], trace, rtol=0, atol=1e-9)
            assert math.isclose(res.fitness[i, e], summary["fitness"], rel_tol=1e-12, abs_tol=1e-9)
    first = engine.TRACE_SENSOR
    assert not np.allclose(res.trace[:, :, 0, first:], plain.trace[:, :, 0, first:])
    with pytest.raises(ValueError, match="unknown colour space"):
        TrialEngine(six_environments[:1], TrialSettings(colour_space="hsv"))
