"""What the batched loops share (the loops' contract: ``kernels.families``): adding one element's
residual and Jacobian into the global arrays at precomputed positions, the bad-cell bookkeeping,
and the field loops' return type ``CellFields``."""
from typing import NamedTuple

import numpy as np
from numba import njit

from .constants import OK


class CellFields(NamedTuple):
    """Centroid fields per cell (dimensionless), returned by every family's ``fields`` loop (d = 2
    or 3): F (ne, d, d); J (ne,) det F (2D: the in-plane J2); lam (ne,) the plane-stress
    out-of-plane stretch (2D) or ones (3D); E (ne, d, d) Green-Lagrange; H (ne, d); B (ne, d) the
    dimensionless B̄; status (ne,) int32 (``kernels.constants``)."""
    F: np.ndarray
    J: np.ndarray
    lam: np.ndarray
    E: np.ndarray
    H: np.ndarray
    B: np.ndarray
    status: np.ndarray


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
def check_cell(e, st, re, n_bad, first_bad):
    """The bookkeeping of cell ``e`` with kernel status ``st`` and residual ``re``: (good, n_bad,
    first_bad). A cell is bad if ``st`` is not OK or ``re`` holds a NaN or an inf."""
    if st == OK:
        z = 0.0
        for i in range(re.shape[0]):
            # 0 * x is NaN exactly when x is NaN or inf, and a sum of zeros cannot overflow
            z += 0.0 * re[i]
        if z == 0.0:
            return True, n_bad, first_bad
    return False, n_bad + 1, (e if first_bad < 0 else first_bad)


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
