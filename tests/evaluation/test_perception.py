import numpy as np
import pytest

from roadevo.evaluation.agents import Agent
from roadevo.evaluation.perception import camera_channel_shares, colour_strategy, perceives_dynamically, settle_step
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


def test_camera_channel_shares_by_hand():
    """In RGB the shares are the weights; all on Y (BT.601 luma) gives luma's own coefficients;
    all on the red-green axis gives R and G half each (the signs of 0.5 R - 0.5 G do not matter);
    rows stay rows and NaN (a trial's end) stays NaN."""
    w = np.array([[0.2, 0.3, 0.5], [1.0, 0.0, 0.0], [np.nan] * 3])
    np.testing.assert_allclose(camera_channel_shares(w, "rgb")[:2], w[:2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(camera_channel_shares(w[1], "ycbcr"), [0.299, 0.587, 0.114], atol=1e-12)
    np.testing.assert_allclose(camera_channel_shares(w[1], "opponent"), [0.5, 0.5, 0.0], atol=1e-12)
    # half Cb, half Cr: e = 0.5 (-0.168736 + 0.5, -0.331264 - 0.418688, 0.5 - 0.081312)
    e = np.abs(0.5 * np.array([-0.168736 + 0.5, -0.331264 - 0.418688, 0.5 - 0.081312]))
    np.testing.assert_allclose(camera_channel_shares([0.0, 0.5, 0.5], "ycbcr"), e / e.sum(), atol=1e-12)
    assert np.isnan(camera_channel_shares(w, "opponent")[2]).all()
    np.testing.assert_allclose(camera_channel_shares(np.random.default_rng(0).dirichlet([1, 1, 1], 50), "ycbcr").sum(axis=1), 1.0)


@pytest.mark.parametrize("space", ["ycbcr", "opponent"])
def test_a_fixed_mix_in_another_colour_space_is_not_dynamic(tmp_path, space):
    """The straight driver's fixed mix, in a run whose α, β, γ weight another space's components:
    the channels' shares do not change between scenes, so the noise shares of the three scenes
    sum to 1 and the agent cannot count as dynamic; α, β, γ are the RGB run's."""
    from roadevo.config import ExperimentConfig, config_to_toml
    import dataclasses

    cfg = ExperimentConfig()
    cfg = dataclasses.replace(cfg, trial=dataclasses.replace(cfg.trial, colour_space=space))
    (tmp_path / "config.toml").write_text(config_to_toml(cfg))
    genome = straight_driver_genome()
    trials = [t for t in postevaluation.test1_suite() if t.heading_deg == 0.0 and t.road_kind == "straight"]
    other = colour_strategy(Agent(genome, space, run_dir=tmp_path), trials)
    rgb = colour_strategy(Agent(genome, "rgb"), trials)
    shares = np.array([s.channel_weights for s in other])
    assert np.allclose(shares, shares[0]) and np.isclose(shares[0].sum(), 1.0)
    assert not np.allclose(shares[0], [s.mean_weights for s in rgb][0])  # the components' weights are not the channels'
    assert np.isclose(sum(s.noise_weight for s in other), 1.0) and not perceives_dynamically(other)
    assert [s.mean_weights for s in other] == [s.mean_weights for s in rgb]
    np.testing.assert_allclose([s.channel_weights for s in rgb], [s.mean_weights for s in rgb], rtol=0, atol=1e-12)


def test_the_colour_over_time_figure_names_shares_in_another_space(tmp_path, monkeypatch):
    """In RGB its lines are α, β, γ; in another space they are the channels' shares of the mix."""
    from roadevo.analysis import figures

    drawn = []
    monkeypatch.setattr(figures, "_save", lambda fig, path: drawn.append(fig))
    trials = [t for t in postevaluation.test1_suite() if t.heading_deg == 0.0 and t.road_kind == "straight"]
    strategies = colour_strategy(Agent(straight_driver_genome(), "s"), trials)
    figures.colour_over_time_figure("s", strategies, tmp_path / "a.png")
    figures.colour_over_time_figure("s", strategies, tmp_path / "b.png", colour_space="opponent")
    legends = [[t.get_text() for t in fig.axes[0].get_legend().get_texts()] for fig in drawn]
    assert legends[0] == ["α (red) = noise", "β (green)", "γ (blue)"]
    assert legends[1] == ["red = noise", "green", "blue"]
    assert drawn[1].axes[0].get_ylabel() == "share of the opponent mix (mean over trials)"
