"""Hand-made genomes for tests."""

import numpy as np

from roadevo.controller import ctrnn


def straight_driver_genome(speed_sign: float = 1.0) -> np.ndarray:
    """A genome that ignores its eyes and drives straight at (almost) full speed.

    Input and recurrent weights are zero (genes 0.5), hidden biases +4 so every hidden
    neuron fires at σ(4) ≈ 0.98, and the hidden→output weights push outputs 33 and 35
    (left and right forward) up and 32 and 34 down.
    """
    g = np.full(ctrnn.N_GENES, 0.5)
    g[ctrnn.BIAS_HIDDEN] = 1.0
    w_out = np.full((6, 7), 0.5)
    hi, lo = (1.0, 0.0) if speed_sign > 0 else (0.0, 1.0)
    w_out[:, [1, 3]] = hi
    w_out[:, [0, 2]] = lo
    g[ctrnn.W_OUT] = w_out.ravel()
    return g
