"""Throughput of the 3D tetrahedral kernels (``kernels.loops_tet``) on one core.

``bench_kernels_3d(u_degree)`` builds random admissible tets (a fixed reference tet under
random affine maps: rotation, size 0.01-1, aspect 0.5-2; random affine displacement with
|D| ~ 0.05 plus, for P2, a quadratic part; random ψ; the three kinds in equal parts; a
remanence off the axis and a field in the xz-plane), times the first calls (compilation or
numba's cache) separately, then the best of ``repeats`` residual+Jacobian, residual-only and
energy-only calls. Each cell writes its own dense block (``jpos = n² e + n i + j``, n = 22
or 40), so the scatter traffic is that of a real assembly. Returns a JSON-able dict.

>>> r = bench_kernels_3d(u_degree=1, n_elements=2000, repeats=1)   # doctest: +SKIP
"""
import time

import numpy as np

from kernels.basis_tet import TET10_EDGES
from kernels.constants import param_row
from kernels.element_tet import QUAD_DEGREE_TET, QUAD_DEGREE_TET_P2, rule_tet
from kernels.loops_tet import (assemble_energy_cells_tet, assemble_energy_cells_tet_p2,
                               energy_cells_tet, energy_cells_tet_p2)


def random_tets(rng, n):
    """``n`` random positively oriented tets: (xe (n, 4, 3), size factor (n,))."""
    ref = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.85, 0.0], [0.5, 0.3, 0.8]])
    sc = 10.0 ** rng.uniform(-2.0, 0.0, n)
    Q, _ = np.linalg.qr(rng.standard_normal((n, 3, 3)))
    Q *= np.sign(np.linalg.det(Q))[:, None, None]
    A = Q * (sc[:, None] * rng.uniform(0.5, 2.0, (n, 3)))[:, None, :]
    x0 = rng.uniform(-3.0, 3.0, (n, 1, 3))
    return x0 + np.einsum("eij,aj->eai", A, ref), sc


def random_cells_tet(n_elements, u_degree, seed=0, curvature=0.05):
    """Random admissible tet cells: (xe, ue (ne, 12 or 30), pe (ne, 10), kind, prow, params, H0)."""
    rng = np.random.default_rng(seed)
    ne = int(n_elements)
    xe, sc = random_tets(rng, ne)
    xn = np.concatenate([xe, 0.5 * (xe[:, [a for a, _ in TET10_EDGES]] + xe[:, [b for _, b in TET10_EDGES]])],
                        axis=1)
    D = 0.05 * rng.standard_normal((ne, 3, 3))
    t = 0.1 * rng.standard_normal((ne, 1, 3))
    xu = xe if u_degree == 1 else xn
    ue = np.einsum("eij,eaj->eai", D, xu) + t
    if u_degree == 2:
        r = xn - xe.mean(axis=1, keepdims=True)
        ue += curvature * np.einsum("eik,eak->eai", rng.standard_normal((ne, 3, 3)), r * r) / sc[:, None, None]
    pe = rng.standard_normal((ne, 10)) * sc[:, None]
    kind = (np.arange(ne) % 3).astype(np.int32)
    params = param_row(150.0, 1.6, 0.06, 0.003, 1e-5, Mr_z=0.02)[None]
    prow = np.zeros(ne, dtype=np.int32)
    H0 = np.array([0.01, 0.0, 0.05])
    return xe, ue.reshape(ne, -1), pe, kind, prow, params, H0


def bench_kernels_3d(u_degree=1, n_elements=None, repeats=3):
    """Time the tet loops of one displacement degree (1 or 2). Returns a dict with
    ``elements_per_second`` (residual + Jacobian), ``residual_only_elements_per_second``,
    ``energy_only_elements_per_second``, ``compile_s``, ``n_elements``, ``u_degree``,
    ``quadrature_points``, ``dofs_per_cell``."""
    if u_degree not in (1, 2):
        raise ValueError(f"bench_kernels_3d: u_degree = {u_degree!r}: allowed are 1, 2")
    ne = int(n_elements or (40_000 if u_degree == 1 else 8_000))
    xe, ue, pe, kind, prow, params, H0 = random_cells_tet(ne, u_degree)
    n = ue.shape[1] + 10
    rpos = np.arange(n * ne, dtype=np.int64).reshape(ne, n)
    jpos = np.arange(n * n * ne, dtype=np.int64).reshape(ne, n, n)
    res = np.zeros(n * ne)
    jac = np.zeros(n * n * ne)
    asm = assemble_energy_cells_tet if u_degree == 1 else assemble_energy_cells_tet_p2
    en = energy_cells_tet if u_degree == 1 else energy_cells_tet_p2
    degree = QUAD_DEGREE_TET if u_degree == 1 else QUAD_DEGREE_TET_P2

    def call(sl, want_jac):
        return asm(xe[sl], ue[sl], pe[sl], kind[sl], prow[sl], params, H0, rpos[sl], jpos[sl], res, jac, want_jac)

    t0 = time.perf_counter()
    call(slice(0, 3), True)
    call(slice(0, 3), False)
    en(xe[:3], ue[:3], pe[:3], kind[:3], prow[:3], params, H0)
    compile_s = time.perf_counter() - t0

    def best(fn):
        ts, out = [], None
        for _ in range(max(1, int(repeats))):
            res[:] = 0.0
            t = time.perf_counter()
            out = fn()
            ts.append(time.perf_counter() - t)
        return min(ts), out

    full = slice(0, ne)
    t_full, out = best(lambda: call(full, True))
    if out[1] != 0:
        raise RuntimeError(f"bench_kernels_3d: {out[1]} bad cells in the random set")
    t_res, _ = best(lambda: call(full, False))
    t_en, _ = best(lambda: en(xe, ue, pe, kind, prow, params, H0))
    return {
        "elements_per_second": ne / t_full,
        "residual_only_elements_per_second": ne / t_res,
        "energy_only_elements_per_second": ne / t_en,
        "compile_s": compile_s,
        "n_elements": ne,
        "u_degree": u_degree,
        "dofs_per_cell": n,
        "quadrature_points": int(rule_tet(degree)[0].shape[0]),
        "kinds": "beam, air (extension), air (paper) in equal parts",
    }
