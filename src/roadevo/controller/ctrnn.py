"""The paper's CTRNN (equations 1-3, typos fixed as in READING.md) and its genotype.

Network: 25 sensor neurons, 6 fully recurrent hidden neurons, 7 output neurons.

- sensor:  y_i = g · I_i,                                   f_i = σ(y_i + β_I)
- hidden:  τ_i dy_i/dt = −y_i + Σ_{j∈sensors∪hidden} w_ji f_j, f_i = σ(y_i + β_i)
- output:  y_i = Σ_{j∈hidden} w_ji f_j,                      f_i = σ(y_i + β_O)

integrated with forward Euler, ΔT = 0.2, hidden states zeroed at the start of a trial.
Outputs (0-based 0..6 = the paper's neurons 32..38): M_L = f33 − f32, M_R = f35 − f34,
(α, β, γ) = (f36, f37, f38) / (f36 + f37 + f38).

Genotype layout (243 genes in [0, 1]; slices below): weights sensor→hidden (25×6,
row = sensor), hidden→hidden (6×6, row = source), hidden→output (6×7, row = source);
then 6 τ, 6 hidden biases, β_I, β_O, and the gain g.

Beyond the paper (its Discussion's proposal for agents that follow a road in one ordering of
its textures only): an optional eighth output, the *reversal neuron*, f_rev = σ(Σ_j w_j f_j + β_O)
over the hidden neurons with the outputs' shared bias. While f_rev > 0.5 every mixed sensor
value v reaches the sensor neurons as 1 − v. Its 6 weights are appended to the genome
(genes 243..248, the hidden→output range), so the paper's 243 genes keep their places.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_INPUTS = 25
"""Sensor neurons: one per cell of the camera's 5 × 5 grid."""
N_HIDDEN = 6
"""Fully recurrent hidden neurons."""

OUTPUT_NEURONS = ("left_minus", "left_plus", "right_minus", "right_plus", "alpha", "beta", "gamma")
"""The output neurons in order (the paper's 32..38): M_L = left_plus − left_minus,
M_R = right_plus − right_minus, and the three unnormalised colour weights."""
LEFT_MINUS, LEFT_PLUS, RIGHT_MINUS, RIGHT_PLUS, OUT_ALPHA, OUT_BETA, OUT_GAMMA = range(len(OUTPUT_NEURONS))
N_OUTPUTS = len(OUTPUT_NEURONS)


def _after(part, n: int) -> slice:
    """The ``n`` genes that follow ``part`` (a slice or a single gene index)."""
    start = part.stop if isinstance(part, slice) else part + 1
    return slice(start, start + n)


# The genome's layout, derived from the network's shape. Slices for NumPy; the kernels read the
# ``*_START`` integers (Numba freezes module-level integers into compiled code as constants).
W_IN = slice(0, N_INPUTS * N_HIDDEN)
W_HH = _after(W_IN, N_HIDDEN * N_HIDDEN)
W_OUT = _after(W_HH, N_HIDDEN * N_OUTPUTS)
TAU = _after(W_OUT, N_HIDDEN)
BIAS_HIDDEN = _after(TAU, N_HIDDEN)
BIAS_INPUT = BIAS_HIDDEN.stop
BIAS_OUTPUT = BIAS_INPUT + 1
GAIN = BIAS_OUTPUT + 1
N_GENES = GAIN + 1
"""243 for 25-6-7: 228 weights + 6 time constants + 8 biases + 1 gain."""
W_REVERSAL = _after(GAIN, N_HIDDEN)
"""Hidden→reversal-neuron weights, present only in a genome with the reversal neuron."""
N_GENES_WITH_REVERSAL = W_REVERSAL.stop
"""249: the paper's 243 genes and the reversal neuron's 6 weights."""
GENOME_LENGTHS = (N_GENES, N_GENES_WITH_REVERSAL)
"""The genome lengths a network can have: without and with the reversal neuron."""
GENOME_LENGTHS_TEXT = f"{N_GENES} genes ({N_GENES_WITH_REVERSAL} with the reversal neuron)"
"""How messages name the genome lengths (the one owner of that wording)."""
REVERSAL_THRESHOLD = 0.5
"""The reversal neuron reverses the sensor values while its firing rate is above this."""
W_IN_START, W_HH_START, W_OUT_START, TAU_START, BIAS_HIDDEN_START, W_REVERSAL_START = (
    part.start for part in (W_IN, W_HH, W_OUT, TAU, BIAS_HIDDEN, W_REVERSAL))


def genome_length(reversal_neuron: bool) -> int:
    """Genes of a network without (243) or with (249) the reversal neuron."""
    return N_GENES_WITH_REVERSAL if reversal_neuron else N_GENES


@dataclass(frozen=True)
class GeneRanges:
    """How a gene in [0, 1] maps to a network parameter, per layer (READING.md).

    The defaults are the research group's own simulator's ranges (the ``lab`` reading of
    ``experiments/readings/``, roadevo's default since its screening); roadevo's first reading
    (every weight and bias in [−4, 4], τ in [0.2, 100]) is ``experiments/readings/first.toml``."""

    weight_input: tuple[float, float] = (-8.0, 8.0)
    """Sensor→hidden connection weights, linear."""
    weight_hidden: tuple[float, float] = (-10.0, 10.0)
    """Hidden→hidden connection weights (self-connections included), linear."""
    weight_output: tuple[float, float] = (-10.0, 10.0)
    """Hidden→output connection weights, linear."""
    bias_input: tuple[float, float] = (-4.0, 4.0)
    """The sensor neurons' shared bias β_I, linear."""
    bias_hidden: tuple[float, float] = (-5.0, 5.0)
    """The hidden neurons' biases β_i, linear."""
    bias_output: tuple[float, float] = (-5.0, 5.0)
    """The output neurons' shared bias β_O, linear."""
    tau: tuple[float, float] = (0.2, 10.0**0.8)
    """Decay constants τ, log-linear: τ = low·(high/low)^gene (low ≥ ΔT keeps forward Euler stable).
    The lab's 10^(−1 + 1.8·gene) spans [0.1, 10^0.8] at its 0.1 s step; at the paper's ΔT = 0.2
    the range keeps its upper end and its ratio τ_min / ΔT = 1."""
    gain: tuple[float, float] = (1.0, 13.0)
    """Sensor gain g, linear."""


LEGACY_GENE_KEYS = {
    "weight": ("weight_input", "weight_hidden", "weight_output"),
    "bias": ("bias_input", "bias_hidden", "bias_output"),
}
"""Keys of configs written before the ranges were per layer: one range for every weight
(every bias), still accepted in a ``[genes]`` table and expanded to the per-layer keys."""


@dataclass(frozen=True)
class Network:
    """Decoded parameters of one CTRNN."""

    w_in: np.ndarray  # (25, 6)
    w_hh: np.ndarray  # (6, 6) [source, target]
    w_out: np.ndarray  # (6, 7) [source, target]
    tau: np.ndarray  # (6,)
    bias_hidden: np.ndarray  # (6,)
    bias_input: float
    bias_output: float
    gain: float
    w_reversal: np.ndarray | None = None  # (6,) hidden→reversal neuron; None without one

    @property
    def has_reversal(self) -> bool:
        return self.w_reversal is not None


def _lin(gene, lo_hi):
    lo, hi = lo_hi
    return lo + (hi - lo) * gene


def decode(genome: np.ndarray, ranges: GeneRanges = GeneRanges()) -> Network:
    """Map one genotype (243,), or (249,) with the reversal neuron, to network parameters."""
    g = np.asarray(genome, dtype=np.float64)
    if g.ndim != 1 or g.size not in GENOME_LENGTHS:
        raise ValueError(f"a genome has {GENOME_LENGTHS_TEXT}, got shape {g.shape}")
    p = decode_batch(g[None, :], ranges)[0]
    return Network(
        w_in=p[W_IN].reshape(N_INPUTS, N_HIDDEN),
        w_hh=p[W_HH].reshape(N_HIDDEN, N_HIDDEN),
        w_out=p[W_OUT].reshape(N_HIDDEN, N_OUTPUTS),
        tau=p[TAU],
        bias_hidden=p[BIAS_HIDDEN],
        bias_input=float(p[BIAS_INPUT]),
        bias_output=float(p[BIAS_OUTPUT]),
        gain=float(p[GAIN]),
        w_reversal=p[W_REVERSAL].copy() if g.size == N_GENES_WITH_REVERSAL else None,
    )


def decode_batch(genomes: np.ndarray, ranges: GeneRanges = GeneRanges()) -> np.ndarray:
    """Decoded parameters of many genomes as one float64 array (n, 243) — (n, 249) with the
    reversal neuron — in the genome's own layout (weights, then τ, biases and gain in parameter
    units, then the reversal neuron's weights) — the form the Numba engine reads."""
    g = np.asarray(genomes, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] not in GENOME_LENGTHS:
        raise ValueError(f"genomes must be (n, genes) with {GENOME_LENGTHS_TEXT}, got {g.shape}")
    out = np.empty_like(g)
    parts = [
        (W_IN, ranges.weight_input), (W_HH, ranges.weight_hidden), (W_OUT, ranges.weight_output),
        (BIAS_HIDDEN, ranges.bias_hidden), (BIAS_INPUT, ranges.bias_input), (BIAS_OUTPUT, ranges.bias_output),
        (GAIN, ranges.gain),
    ]
    if g.shape[1] == N_GENES_WITH_REVERSAL:
        parts.append((W_REVERSAL, ranges.weight_output))
    for part, lo_hi in parts:
        out[:, part] = _lin(g[:, part], lo_hi)
    lo, hi = ranges.tau
    out[:, TAU] = lo * (hi / lo) ** g[:, TAU]
    return out


def sigmoid(x):
    return 1.0 / (1.0 + np.exp(-x))


def outputs(net: Network, hidden_state: np.ndarray) -> np.ndarray:
    """Output firing rates f32..f38 (7,) from the hidden potentials (equation 3)."""
    return sigmoid(sigmoid(hidden_state + net.bias_hidden) @ net.w_out + net.bias_output)


def reversal_rate(net: Network, hidden_state: np.ndarray) -> float:
    """The reversal neuron's firing rate from the hidden potentials (as equation 3)."""
    if not net.has_reversal:
        raise ValueError("this network has no reversal neuron (a genome of 243 genes)")
    return float(sigmoid(sigmoid(hidden_state + net.bias_hidden) @ net.w_reversal + net.bias_output))


def euler_step(net: Network, hidden_state: np.ndarray, inputs: np.ndarray, dt: float = 0.2) -> np.ndarray:
    """New hidden potentials after one forward-Euler step of equation 2 with sensor values ``inputs`` (25,)."""
    f_in = sigmoid(net.gain * np.asarray(inputs) + net.bias_input)
    f_hid = sigmoid(hidden_state + net.bias_hidden)
    drive = f_in @ net.w_in + f_hid @ net.w_hh
    return hidden_state + dt / net.tau * (drive - hidden_state)


def motor_and_colour(f_out: np.ndarray) -> tuple[float, float, float, float, float]:
    """(M_L, M_R, α, β, γ) from the seven output firing rates."""
    m_left = f_out[LEFT_PLUS] - f_out[LEFT_MINUS]
    m_right = f_out[RIGHT_PLUS] - f_out[RIGHT_MINUS]
    weights = f_out[[OUT_ALPHA, OUT_BETA, OUT_GAMMA]]
    mix = weights / np.sum(weights)
    return float(m_left), float(m_right), float(mix[0]), float(mix[1]), float(mix[2])


def layout_table(reversal_neuron: bool = False) -> list[tuple[str, int, int, str]]:
    """(name, first gene, last gene + 1, the GeneRanges field that maps it) for docs and tests."""
    i, h, o = N_INPUTS, N_HIDDEN, N_OUTPUTS
    return [
        (f"w sensor->hidden ({i}x{h}, row = sensor)", W_IN.start, W_IN.stop, "weight_input"),
        (f"w hidden->hidden ({h}x{h}, row = source)", W_HH.start, W_HH.stop, "weight_hidden"),
        (f"w hidden->output ({h}x{o}, row = source)", W_OUT.start, W_OUT.stop, "weight_output"),
        (f"tau hidden ({h})", TAU.start, TAU.stop, "tau (log-linear)"),
        (f"bias hidden ({h})", BIAS_HIDDEN.start, BIAS_HIDDEN.stop, "bias_hidden"),
        ("bias sensors beta_I", BIAS_INPUT, BIAS_INPUT + 1, "bias_input"),
        ("bias outputs beta_O", BIAS_OUTPUT, BIAS_OUTPUT + 1, "bias_output"),
        ("gain g", GAIN, GAIN + 1, "gain"),
    ] + ([(f"w hidden->reversal neuron ({h})", W_REVERSAL.start, W_REVERSAL.stop, "weight_output")] if reversal_neuron else [])
