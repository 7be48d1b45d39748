"""Throughput of the 3D tetrahedral kernels (the families "tet-P1", "tet-P2", ``kernels.families``) on one core.

``bench_kernels_3d(u_degree)`` builds random admissible tets (a fixed reference tet under
random affine maps: rotation, size 0.01-1, aspect 0.5-2; random affine displacement with
|D| ~ 0.05 plus, for P2, a quadratic part; random ψ; the three kinds in equal parts; a
remanence off the axis and a field in the xz-plane), times the first calls (compilation or
numba's cache) separately, then the best of ``repeats`` residual+Jacobian, residual-only and
energy-only calls. Each cell writes its own dense block (``jpos = n² e + n i + j``, n = 22
or 40), so the scatter traffic is that of a real assembly. Returns a JSON-able dict.

``quadrature_sensitivity_3d()`` measures the quadrature error of the total beam energy of a
pure-bending P2 state of a box segment (structured tets, interpolated at the P2 nodes) for
the degree-5 (default) and degree-2 rules against a composite degree-5 reference (64
children per cell).

>>> r = bench_kernels_3d(u_degree=1, n_elements=2000, repeats=1)   # doctest: +SKIP
"""

import numpy as np

from kernels.basis_tet import TET10_EDGES
from kernels.constants import param_row
from kernels.element_tet import element_energy_tet, rule_tet
from kernels.families import family
from kernels.quadrature import composite_tet_rule
from maepetsc.bench.loop_timing import time_loops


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
    fam = family(3, u_degree)
    degree = fam.quad_degree

    out = time_loops(fam, (xe, ue, pe, kind, prow, params, H0, rpos, jpos), res, jac, degree, repeats,
                     "bench_kernels_3d")
    return {
        **out,
        "u_degree": u_degree,
        "dofs_per_cell": n,
        "quadrature_points": int(rule_tet(degree)[0].shape[0]),
        "kinds": "beam, air (extension), air (paper) in equal parts",
    }


# ---------------------------------------------------------------- quadrature error ---
def box_tets(n, lo, hi):
    """Structured tets of the box [lo, hi] (3-vectors) with n = (nx, ny, nz) cubes, each cut into
    the 6 tets around its diagonal (0, 0, 0)-(1, 1, 1), positively oriented: xe (ne, 4, 3)."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    n = np.asarray(n)
    h = (hi - lo) / n
    paths = []
    for perm in ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)):
        cur = np.zeros(3)
        v = [cur.copy()]
        for ax in perm:
            cur[ax] = 1.0
            v.append(cur.copy())
        t = np.array(v)
        if np.linalg.det((t[1:] - t[0]).T) < 0:
            t[[1, 2]] = t[[2, 1]]
        paths.append(t)
    cells = [lo + h * (np.array([i, j, k]) + t) for i in range(n[0]) for j in range(n[1]) for k in range(n[2])
             for t in paths]
    return np.array(cells)


def bending_state_3d(xe, rho):
    """P2 interpolant of the pure bending map of radius ``rho`` about y (centre z = rho) and a
    smooth ψ: (ue (ne, 30), pe (ne, 10))."""
    xn = np.concatenate([xe, 0.5 * (xe[:, [a for a, _ in TET10_EDGES]] + xe[:, [b for _, b in TET10_EDGES]])],
                        axis=1)
    x, y, z = xn[..., 0], xn[..., 1], xn[..., 2]
    phi = np.stack([(rho - z) * np.sin(x / rho), y, rho - (rho - z) * np.cos(x / rho)], axis=-1)
    ue = (phi - xn).reshape(len(xe), 30)
    pe = 0.05 * (np.sin(x) + z * z + 0.3 * x * z + 0.2 * y)
    return np.ascontiguousarray(ue), np.ascontiguousarray(pe)


def quadrature_sensitivity_3d(h_values=(0.25, 0.125), radii=(3.0, 1.0), levels=2):
    """Relative quadrature error of the beam energy of a bending P2 state of [0, 2] x [-1/4, 1/4]²
    (units of 2a): list of dicts (rho, h, n_cells, energy_ref, rel_err_deg5, rel_err_deg2)."""
    params = param_row(150.0, 1.6, 0.06, 0.003, 1e-5, Mr_z=0.02)
    H0 = np.array([0.01, 0.0, 0.05])
    rule = composite_tet_rule(5, levels)
    rows = []
    for rho in radii:
        for h in h_values:
            n = (int(round(2.0 / h)), int(round(0.5 / h)), int(round(0.5 / h)))
            xe = box_tets(n, (0.0, -0.25, -0.25), (2.0, 0.25, 0.25))
            ue, pe = bending_state_3d(xe, rho)
            kind = np.zeros(len(xe), dtype=np.int32)
            prow = np.zeros(len(xe), dtype=np.int32)
            e5 = family(3, 2).energy(xe, ue, pe, kind, prow, params[None], H0, 5)[0]
            e2 = family(3, 2).energy(xe, ue, pe, kind, prow, params[None], H0, 2)[0]
            ref = sum(element_energy_tet(xe[e], ue[e], pe[e], 0, params, H0, False, rule=rule)[0]
                      for e in range(len(xe)))
            rows.append({"rho": rho, "h": h, "n_cells": len(xe), "energy_ref": ref,
                         "rel_err_deg5": abs(e5 - ref) / abs(ref), "rel_err_deg2": abs(e2 - ref) / abs(ref)})
    return rows


if __name__ == "__main__":
    import json

    print(json.dumps({"P1": bench_kernels_3d(1), "P2": bench_kernels_3d(2),
                      "quadrature": quadrature_sensitivity_3d()}, indent=2))
