import numpy as np
import pytest

from roadevo.evaluation.agents import Agent
from roadevo.evaluation.perception import colour_strategy, perceives_dynamically, settle_step
from roadevo.evaluation import postevaluation
from tests.helpers import straight_driver_genome


def test_settle_step_by_hand():
    w = np.tile([0.2, 0.3, 0.5], (10, 1))
    assert settle_step(w) == 0
    w[:3] = [1.0, 0.0, 0.0]  # a start transient of three steps
    assert settle_step(w) == 3
    assert settle_step(np.empty((0, 3))) == 0


def test_fixed_mix_straight_driver(tmp_path):
    """A genome whose colour outputs never change: the same mix in every scene, so it gives the noise
    channel the same weight everywhere and cannot count as dynamic."""
    genome = straight_driver_genome()
    trials = [t for t in postevaluation.test1_suite() if t.heading_deg == 0.0 and t.road_kind == "straight"]
    strategies = colour_strategy(Agent(genome, "straight"), trials)
    assert [s.scene for s in strategies] == [1, 2, 3] and all(s.trials == 1 for s in strategies)
    mixes = np.array([s.mean_weights for s in strategies])
    assert np.allclose(mixes, mixes[0]) and np.isclose(mixes[0].sum(), 1.0)
    assert [s.noise_channel for s in strategies] == [0, 1, 2]
    assert np.isclose(sum(s.noise_weight for s in strategies), 1.0)  # a fixed mix: the noise weights sum to 1
    assert not perceives_dynamically(strategies)
    assert all(s.settle_step_median == 0 for s in strategies)
    assert all(s.success_pct == 100.0 for s in strategies)  # the straight road at heading 0
    assert strategies[0].weights_over_time.shape[1] == 3


def test_the_share_of_reversed_steps_of_a_network_with_the_reversal_neuron():
    """Reversal weights of +10 (genes 1) over hidden neurons that all fire near 1 keep the
    neuron far above 1/2 in every step; weights of -10 keep it below. Without the neuron: None."""
    trials = [t for t in postevaluation.test1_suite() if t.heading_deg == 0.0 and t.road_kind == "straight"]
    genome = straight_driver_genome()
    always = colour_strategy(Agent(np.concatenate([genome, np.ones(6)]), "always"), trials)
    never = colour_strategy(Agent(np.concatenate([genome, np.zeros(6)]), "never"), trials)
    assert [s.reversed_share for s in always] == [1.0, 1.0, 1.0]
    assert [s.reversed_share for s in never] == [0.0, 0.0, 0.0]
    assert [s.reversed_share for s in colour_strategy(Agent(genome, "plain"), trials)] == [None, None, None]
    # never reversing, it is the plain network: the same mixes
    assert [s.mean_weights for s in never] == [s.mean_weights for s in colour_strategy(Agent(genome, "plain"), trials)]
