"""Adding one element's residual and Jacobian into the global arrays at precomputed positions."""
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
