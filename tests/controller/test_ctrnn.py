import math

import numpy as np
import pytest

from roadevo.controller import ctrnn
from roadevo.controller.ctrnn import GeneRanges, N_GENES, decode, decode_batch, euler_step, motor_and_colour, outputs


def test_layout_covers_every_gene_once():
    covered = np.zeros(N_GENES, int)
    for _, lo, hi, _ in ctrnn.layout_table():
        covered[lo:hi] += 1
    assert N_GENES == 243 and np.all(covered == 1)
    assert 25 * 6 + 6 * 6 + 6 * 7 == 228


FIRST = GeneRanges(weight_input=(-4.0, 4.0), weight_hidden=(-4.0, 4.0), weight_output=(-4.0, 4.0),
                   bias_input=(-4.0, 4.0), bias_hidden=(-4.0, 4.0), bias_output=(-4.0, 4.0),
                   tau=(0.2, 100.0), gain=(1.0, 13.0))


def test_default_ranges_are_the_lab_reading():
    """The default decoding (docs/paper-map.md, "Defaults"): the group's own simulator's ranges."""
    lo, hi = decode(np.zeros(N_GENES)), decode(np.ones(N_GENES))
    assert np.all(lo.w_in == -8) and np.all(hi.w_in == 8)
    assert np.all(lo.w_hh == -10) and np.all(hi.w_out == 10)
    assert lo.bias_input == -4 and np.all(hi.bias_hidden == 5) and hi.bias_output == 5
    assert np.allclose(lo.tau, 0.2) and np.allclose(hi.tau, 10.0**0.8)
    assert lo.gain == 1.0 and hi.gain == 13.0


def test_decode_ranges_of_the_first_reading():
    lo, hi = decode(np.zeros(N_GENES), FIRST), decode(np.ones(N_GENES), FIRST)
    assert np.all(lo.w_in == -4) and np.all(hi.w_out == 4)
    assert np.allclose(lo.tau, 0.2) and np.allclose(hi.tau, 100.0)
    assert lo.gain == 1.0 and hi.gain == 13.0 and lo.bias_input == -4 and hi.bias_output == 4
    mid = decode(np.full(N_GENES, 0.5), FIRST)
    assert math.isclose(mid.tau[0], math.sqrt(0.2 * 100.0))  # log-linear: geometric mean at 0.5
    custom = decode(np.ones(N_GENES), GeneRanges(weight_hidden=(-1.0, 2.0)))
    assert np.all(custom.w_hh == 2.0) and np.all(custom.w_in == 8.0) and np.all(custom.w_out == 10.0)


LAB = GeneRanges(weight_input=(-8.0, 8.0), weight_hidden=(-10.0, 10.0), weight_output=(-10.0, 10.0),
                 bias_input=(-4.0, 4.0), bias_hidden=(-5.0, 5.0), bias_output=(-5.0, 5.0),
                 tau=(0.1, 10.0**0.8), gain=(1.0, 13.0))


def test_per_layer_ranges_by_hand():
    """The lab's reading (READING.md): each layer's genes land in its own range; other layers untouched."""
    g = np.full(N_GENES, 0.25)
    net = decode(g, LAB)
    assert np.all(net.w_in == -4.0)  # -8 + 16 * 0.25
    assert np.all(net.w_hh == -5.0) and np.all(net.w_out == -5.0)  # -10 + 20 * 0.25
    assert net.bias_input == -2.0 and np.all(net.bias_hidden == -2.5) and net.bias_output == -2.5
    assert net.gain == 4.0
    # tau = 10^(-1 + 1.8 gene), the lab's pow(10, low + high * gene) with low = -1, high = 1.8
    assert np.allclose(net.tau, 10.0 ** (-1.0 + 1.8 * 0.25), rtol=1e-12)
    assert np.allclose(decode(np.ones(N_GENES), LAB).tau, 10.0**0.8) and np.allclose(decode(np.zeros(N_GENES), LAB).tau, 0.1)


def test_each_gene_follows_its_own_layer_range():
    """Change one layer's range: exactly that layer's decoded genes change."""
    g = np.random.default_rng(3).random((2, N_GENES))
    base = decode_batch(g)
    for (_, lo, hi, name) in ctrnn.layout_table():
        field = name.split(" ")[0]
        changed = decode_batch(g, GeneRanges(**{field: (0.5, 0.75) if field == "tau" else (-1.0, 1.0)}))
        differs = np.any(changed != base, axis=0)
        assert np.all(differs[lo:hi]) and not np.any(np.delete(differs, np.arange(lo, hi))), name


def test_decode_batch_matches_decode_in_genome_layout():
    g = np.random.default_rng(0).random((3, N_GENES))
    flat = decode_batch(g)
    net = decode(g[1])
    assert np.allclose(flat[1, ctrnn.W_IN].reshape(25, 6), net.w_in)
    assert np.allclose(flat[1, ctrnn.W_OUT].reshape(6, 7), net.w_out)
    assert np.allclose(flat[1, ctrnn.TAU], net.tau) and flat[1, ctrnn.GAIN] == net.gain


def test_one_euler_step_by_hand():
    """First reading; all genes 0.5 except a few: weights 0, biases 0, tau = sqrt(20), gain 7; one input weight set."""
    g = np.full(N_GENES, 0.5)
    g[0 * 6 + 2] = 0.75  # w(sensor 0 -> hidden 2) = 2.0
    g[150 + 2 * 6 + 2] = 0.25  # w(hidden 2 -> hidden 2) = -2.0
    g[186 + 2 * 7 + 4] = 1.0  # w(hidden 2 -> output 4, alpha) = 4.0
    net = decode(g, FIRST)
    inputs = np.zeros(25)
    inputs[0] = 0.5
    h = euler_step(net, np.zeros(6), inputs, 0.2)
    # f_in0 = s(7*0.5 + 0) = s(3.5); f_hidden = s(0) = 0.5 for all
    drive = 2.0 * (1 / (1 + math.exp(-3.5))) + (-2.0) * 0.5
    expected = 0.2 / math.sqrt(20.0) * drive
    assert math.isclose(h[2], expected, rel_tol=1e-12)
    assert np.allclose(np.delete(h, 2), 0.0)
    f = outputs(net, h)
    f_h2 = 1 / (1 + math.exp(-expected))
    assert math.isclose(f[4], 1 / (1 + math.exp(-4.0 * f_h2)), rel_tol=1e-12)
    assert math.isclose(f[0], 0.5) and math.isclose(f[5], 0.5)
    m_l, m_r, a, b, c = motor_and_colour(f)
    assert m_l == 0.0 and m_r == 0.0 and math.isclose(a + b + c, 1.0) and a > b == c


def test_bad_genome_shape():
    with pytest.raises(ValueError, match="243"):
        decode(np.zeros(10))


def test_the_reversal_neurons_genes_follow_the_papers_243():
    """Beyond the paper: six hidden→reversal weights appended, in the hidden→output range; the
    paper's 243 genes keep their places and their decoding."""
    assert ctrnn.genome_length(False) == N_GENES and ctrnn.genome_length(True) == N_GENES + 6 == 249
    covered = np.zeros(ctrnn.N_GENES_WITH_REVERSAL, int)
    for _, lo, hi, _ in ctrnn.layout_table(reversal_neuron=True):
        covered[lo:hi] += 1
    assert np.all(covered == 1)
    g = np.random.default_rng(4).random(ctrnn.N_GENES_WITH_REVERSAL)
    g[ctrnn.W_REVERSAL] = [0.0, 0.25, 0.5, 0.75, 1.0, 0.1]
    with_it, without = decode(g, LAB), decode(g[:N_GENES], LAB)
    np.testing.assert_array_equal(with_it.w_reversal, [-10.0, -5.0, 0.0, 5.0, 10.0, -8.0])  # -10 + 20 gene
    assert without.w_reversal is None and not without.has_reversal and with_it.has_reversal
    for name in ("w_in", "w_hh", "w_out", "tau", "bias_hidden", "bias_input", "bias_output", "gain"):
        np.testing.assert_array_equal(getattr(with_it, name), getattr(without, name))
    with pytest.raises(ValueError, match="249 with the reversal neuron"):
        decode(np.zeros(244))


def test_reversal_rate_by_hand():
    """f_rev = σ(Σ_j w_j σ(y_j + β_j) + β_O): genes 0.5 put every bias at 0, so each hidden rate
    is σ(0) = 1/2 at rest and the rate is σ(Σ w_j / 2)."""
    g = np.full(ctrnn.N_GENES_WITH_REVERSAL, 0.5)
    g[ctrnn.W_REVERSAL] = [1.0, 1.0, 0.5, 0.5, 0.5, 0.0]  # w = 10, 10, 0, 0, 0, -10
    net = decode(g, LAB)
    assert math.isclose(ctrnn.reversal_rate(net, np.zeros(6)), 1 / (1 + math.exp(-5.0)), rel_tol=1e-15)
    with pytest.raises(ValueError, match="no reversal neuron"):
        ctrnn.reversal_rate(decode(g[:N_GENES], LAB), np.zeros(6))
