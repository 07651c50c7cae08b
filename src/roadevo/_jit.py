"""The one place that holds Numba's compilation options.

``fastmath`` is deliberately off: it lets LLVM assume no NaN/inf, which makes the
engine's non-finite checks lie, and it reorders sums so results would depend on
the compiler's mood. ``cache=True`` keeps the second start of a program fast.
"""

import numba

SERIAL = dict(nogil=True, cache=True, error_model="numpy", boundscheck=False)
PARALLEL = dict(SERIAL, parallel=True)


def njit_serial(fn):
    """A serial kernel: the work of one robot, one frame or one tile."""
    return numba.njit(**SERIAL)(fn)


def njit_parallel(fn):
    """A driver that loops with ``prange`` over independent items, writing disjoint slices."""
    return numba.njit(**PARALLEL)(fn)


def njit_inline(fn):
    """A small serial kernel inlined at Numba-IR level into its callers: array arguments
    passed through non-inlined calls cost more than the work of a texture sample."""
    return numba.njit(inline="always", **SERIAL)(fn)
