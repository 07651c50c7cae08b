"""Counter-based random numbers shared by the Numba engine and the NumPy oracles.

The sensor's noise channel needs one uniform draw per (environment, step, cell).
A stateful generator inside a ``prange`` loop would make results depend on the
thread schedule, so draws are a pure hash of their coordinates instead
(SplitMix64 finaliser): same seed, same bits, on any number of threads, and the
oracle can reproduce them exactly.
"""

import numpy as np

from roadevo._jit import njit_serial

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53


@njit_serial
def mix64(z):
    """SplitMix64 finaliser of a uint64."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit_serial
def uniform_at(seed, counter):
    """U[0, 1) as a pure function of (seed, counter), both uint64."""
    z = mix64(seed + (counter + np.uint64(1)) * np.uint64(0x9E3779B97F4A7C15))
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


def uniform_at_numpy(seed, counter):
    """NumPy twin of :func:`uniform_at`, vectorised over ``counter``."""
    with np.errstate(over="ignore"):
        seed = np.uint64(seed)
        c = np.asarray(counter, dtype=np.uint64)
        z = seed + (c + np.uint64(1)) * _GOLDEN
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * _TO_UNIT


def noise_channel_value(u, amplitude):
    """The noise channel's value from a U[0, 1) draw ``u`` (a scalar or an array): U(0.5 − a/2,
    0.5 + a/2) for ``amplitude`` a. At a = 1 it is ``u`` itself, bit for bit (the default
    reading), which ``0.5 + (u − 0.5)`` would not always be."""
    if amplitude == 1.0:
        return u
    return 0.5 + amplitude * (u - 0.5)


noise_channel_value_jit = njit_serial(noise_channel_value)
