"""Adding one element's residual and Jacobian into the global arrays at precomputed positions, and
the bad-cell bookkeeping of the batched loops (``kernels.loops``: the loops' contract)."""
import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac):
    """res[rpos[e, i]] += re[i]; jac[jpos[e, i, j]] += Ke[i, j] (positions -1 are dropped)."""
    n = re.shape[0]
    for i in range(n):
        r = rpos[e, i]
        if r >= 0:
            res[r] += re[i]
    if want_jac:
        for i in range(n):
            for j in range(n):
                p = jpos[e, i, j]
                if p >= 0:
                    jac[p] += Ke[i, j]


@njit(cache=True, inline="always")
def note_bad(e, n_bad, first_bad):
    """The bad-cell count and the first bad cell's index after bad cell ``e``: (n_bad, first_bad)."""
    return n_bad + 1, (e if first_bad < 0 else first_bad)


@njit(cache=True, inline="always")
def loop_result(energy, n_bad, first_bad):
    """A batched loop's (energy, n_bad, first_bad): the energy is +inf if any cell was bad."""
    return (np.inf if n_bad > 0 else energy), n_bad, first_bad


@njit(cache=True, inline="always")
def zero_outputs(re, Ke, want_jac):
    """re[:] = 0 and, if ``want_jac``, Ke[:, :] = 0 (an element's outputs before accumulation)."""
    n = re.shape[0]
    for i in range(n):
        re[i] = 0.0
        if want_jac:
            for j in range(n):
                Ke[i, j] = 0.0
