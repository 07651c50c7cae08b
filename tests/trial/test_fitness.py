import math

import numpy as np
import pytest

from roadevo.trial.fitness import FitnessParams, genome_fitness, trial_fitness, wheel_term, worst_scene_weight_at


def test_wheel_term_equation_6():
    assert wheel_term(300, 300, 300) == 600  # straight at full speed: no penalty
    assert wheel_term(300, -300, 300) == 0.0  # spinning on the spot
    assert math.isclose(wheel_term(300, 0, 300), 300 * (1 - math.sqrt(0.5)))
    assert math.isclose(wheel_term(-150, -150, 300), -300)


def test_trial_fitness_equation_5_golden_values():
    args = dict(distance_reward=1000.0, normaliser_steps=180, first_tile_factor=0.5, stayed_on_road_factor=1.2)
    # full trial at full speed straight, never left the road, reached 80% of D_r
    assert math.isclose(trial_fitness(180 * 600.0, 0.8, False, False, **args), 1.2 * (600 + 800))
    # stopped after 100 steps by leaving the road: T stays 180 in the normaliser, lambda = 1
    assert math.isclose(trial_fitness(100 * 600.0, 0.4, False, True, **args), 100 * 600 / 180 + 400)
    # still on the first tile: halved
    assert math.isclose(trial_fitness(180 * 10.0, 0.05, True, False, **args), 0.5 * 1.2 * (10 + 50))


def test_genome_fitness_at_weight_zero_is_equation_4_to_the_bit():
    rng = np.random.default_rng(3)
    f = rng.normal(500.0, 300.0, size=(7, 6))
    assert np.array_equal(genome_fitness(f, ["scene1", "scene2", "scene3"] * 2, 0.0), f.mean(axis=1))


def test_genome_fitness_blends_the_worst_scene_hand_computed():
    # genome 0 follows roads in scenes 1 and 2 only; genome 1 does a little less in all three
    f = np.array([[3000.0, 3000.0, 300.0, 3000.0, 3000.0, 300.0],
                  [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]])
    scenes = [1, 2, 3, 1, 2, 3]
    assert genome_fitness(f, scenes, 0.0).tolist() == [2100.0, 2000.0]  # equation 4 prefers genome 0
    assert genome_fitness(f, scenes, 0.5).tolist() == [0.5 * 2100.0 + 0.5 * 300.0, 2000.0]
    assert genome_fitness(f, scenes, 1.0).tolist() == [300.0, 2000.0]


def test_genome_fitness_scene_means_follow_the_labels_not_the_column_order():
    f = np.array([[1.0, 10.0, 3.0, 30.0]])
    # scene "a" has 1 and 3 (mean 2), scene "b" 10 and 30 (mean 20); overall mean 11
    assert genome_fitness(f, ["a", "b", "a", "b"], 0.25).tolist() == [0.75 * 11.0 + 0.25 * 2.0]


def test_genome_fitness_refuses_bad_input():
    with pytest.raises(ValueError, match="one scene per column"):
        genome_fitness(np.zeros((2, 3)), [1, 2], 0.5)
    with pytest.raises(ValueError, match="must lie in"):
        genome_fitness(np.zeros((2, 3)), [1, 2, 3], 1.5)


def test_the_worst_scene_weight_starts_at_its_generation():
    f = FitnessParams(worst_scene_weight=0.5, worst_scene_from_generation=500)
    assert [worst_scene_weight_at(f, g) for g in (0, 499, 500, 1999)] == [0.0, 0.0, 0.5, 0.5]
    assert worst_scene_weight_at(FitnessParams(), 1999) == 0.0


def test_the_blend_started_by_the_escape_starts_after_the_first_window_above_the_blind_driver():
    """Best fitness 300 for 60 generations, then 500: the 50-generation mean first exceeds 400
    when 26 of its generations are at 500, at generation 60 + 25 = 85, so the blend ranks from
    86 on (and not before worst_scene_from_generation)."""
    from roadevo.trial.fitness import ESCAPE_WINDOW, blend_start, final_ranking_from

    assert ESCAPE_WINDOW == 50
    best = [300.0] * 60 + [500.0] * 60
    f = FitnessParams(worst_scene_weight=0.5, worst_scene_after_escape=True)
    assert blend_start(f, best) == 86 and final_ranking_from(f, best) == 86
    assert blend_start(f, best[:86]) == 86 and blend_start(f, best[:85]) is None  # known at 86 from the generations before it
    assert [worst_scene_weight_at(f, g, best) for g in (0, 85, 86, 119)] == [0.0, 0.0, 0.5, 0.5]
    assert blend_start(FitnessParams(worst_scene_weight=0.5, worst_scene_after_escape=True, worst_scene_from_generation=100), best) == 100
    assert blend_start(f, [300.0] * 200) is None and final_ranking_from(f, [300.0] * 200) == 0  # never escaped: equation 4 throughout
    assert blend_start(f, [500.0] * 49) is None and blend_start(f, [500.0] * 50) == 50  # a full window first
    assert blend_start(FitnessParams(worst_scene_after_escape=True), best) is None  # no blend without a weight
    assert blend_start(FitnessParams(worst_scene_weight=0.5, worst_scene_from_generation=7), [300.0]) == 7  # records unused
