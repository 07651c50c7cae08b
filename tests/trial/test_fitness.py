import math

from roadevo.trial.fitness import trial_fitness, wheel_term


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
