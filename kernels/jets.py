"""Second-order forward jets: exact value, gradient and Hessian of small expressions.

A jet ``k`` over ``n`` variables lives in three scratch arrays owned by the caller:
``V[k]`` (value), ``G[k, :n]`` (gradient) and ``H[k, :n, :n]`` (Hessian). Every
operation applies the exact chain/product rule, so derivatives are exact up to
round-off (no finite differences). ``order`` = 1 skips the Hessians (residual-only
evaluations). All operations may write their result over one of their operands.

>>> import numpy as np
>>> V, G, H = np.zeros(3), np.zeros((3, 1)), np.zeros((3, 1, 1))
>>> jvar(V, G, H, 0, 1, 0, 3.0, 2)
>>> jmul(V, G, H, 0, 0, 1, 1, 2)          # x*x at x = 3
>>> float(V[1]), float(G[1, 0]), float(H[1, 0, 0])
(9.0, 6.0, 2.0)
"""
from numba import njit


@njit(cache=True, inline="always")
def jvar(V, G, H, k, n, i, value, order):
    """Jet ``k`` := the ``i``-th independent variable with the given value."""
    V[k] = value
    for a in range(n):
        G[k, a] = 0.0
    G[k, i] = 1.0
    if order >= 2:
        for a in range(n):
            for b in range(n):
                H[k, a, b] = 0.0


@njit(cache=True, inline="always")
def jconst(V, G, H, k, n, value, order):
    """Jet ``k`` := a constant."""
    V[k] = value
    for a in range(n):
        G[k, a] = 0.0
    if order >= 2:
        for a in range(n):
            for b in range(n):
                H[k, a, b] = 0.0


@njit(cache=True, inline="always")
def jmul(V, G, H, a, b, out, n, order):
    """Jet ``out`` := jet ``a`` * jet ``b`` (product rule; aliasing-safe)."""
    va = V[a]
    vb = V[b]
    if order >= 2:
        for i in range(n):
            gai = G[a, i]
            gbi = G[b, i]
            for j in range(n):
                H[out, i, j] = (va * H[b, i, j] + vb * H[a, i, j]
                                + gai * G[b, j] + gbi * G[a, j])
    for i in range(n):
        G[out, i] = va * G[b, i] + vb * G[a, i]
    V[out] = va * vb


@njit(cache=True, inline="always")
def jlin(V, G, H, a, b, ca, cb, c0, out, n, order):
    """Jet ``out`` := ca * jet ``a`` + cb * jet ``b`` + c0."""
    if order >= 2:
        for i in range(n):
            for j in range(n):
                H[out, i, j] = ca * H[a, i, j] + cb * H[b, i, j]
    for i in range(n):
        G[out, i] = ca * G[a, i] + cb * G[b, i]
    V[out] = ca * V[a] + cb * V[b] + c0


@njit(cache=True, inline="always")
def jscale(V, G, H, a, ca, c0, out, n, order):
    """Jet ``out`` := ca * jet ``a`` + c0."""
    if order >= 2:
        for i in range(n):
            for j in range(n):
                H[out, i, j] = ca * H[a, i, j]
    for i in range(n):
        G[out, i] = ca * G[a, i]
    V[out] = ca * V[a] + c0


@njit(cache=True, inline="always")
def jfun(V, G, H, a, out, n, order, f0, f1, f2):
    """Jet ``out`` := f(jet ``a``) given f, f', f'' evaluated at ``V[a]``."""
    if order >= 2:
        for i in range(n):
            gi = G[a, i]
            for j in range(n):
                H[out, i, j] = f1 * H[a, i, j] + f2 * gi * G[a, j]
    for i in range(n):
        G[out, i] = f1 * G[a, i]
    V[out] = f0


@njit(cache=True, inline="always")
def jab(V, G, H, out, n, order, f, fa, fb, faa, fab, fbb):
    """Jet ``out`` := f(a, b) with a = x0 + x3, b = x2 - x1 (x = F11, F12, F21, F22, ...).

    ``a`` and ``b`` are the two linear combinations of F that fix its polar rotation.
    """
    for i in range(n):
        G[out, i] = 0.0
    G[out, 0] = fa
    G[out, 1] = -fb
    G[out, 2] = fb
    G[out, 3] = fa
    V[out] = f
    if order >= 2:
        for i in range(n):
            for j in range(n):
                H[out, i, j] = 0.0
        # e_a = (1, 0, 0, 1), e_b = (0, -1, 1, 0)
        ia = (0, 3)
        ib = (1, 2)
        sb = (-1.0, 1.0)
        for p in range(2):
            for q in range(2):
                H[out, ia[p], ia[q]] += faa
                H[out, ib[p], ib[q]] += fbb * sb[p] * sb[q]
                H[out, ia[p], ib[q]] += fab * sb[q]
                H[out, ib[q], ia[p]] += fab * sb[q]
