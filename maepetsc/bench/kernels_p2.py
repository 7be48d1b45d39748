"""Throughput and quadrature sensitivity of the P2/P2 kernels (pure numerics, one core).

``bench_kernels_p2()`` times the energy loops of the family "tri-P2" (``kernels.families``) on random
admissible curved P2 cells (random affine triangles, random affine displacement plus a
quadratic part, random ψ; the three kinds in equal parts): the first call (compile or
cache load) separately, then the best of ``repeats`` residual+Jacobian, residual-only
and energy-only calls. Each cell writes its own dense 18×18 block (``jpos = 324 e +
18 i + j``) so the scatter traffic is that of a real assembly.

``quadrature_sensitivity()`` measures the quadrature error of the total energy of a
pure-bending P2 state of a beam segment (interpolated at the P2 nodes of a structured
mesh) for the degree-4 (default) and degree-6 rules against a composite degree-6
reference (16 sub-triangles per cell).

>>> r = bench_kernels_p2(n_elements=2000, repeats=1)   # doctest: +SKIP
"""

import numpy as np

from kernels.basis import P2_EDGES, P2_NODES
from kernels.constants import param_row
from kernels.element_p2 import element_energy_p2, QUAD_DEGREE_P2, rule_p2
from kernels.families import family
from kernels.quadrature import composite_triangle_rule
from maepetsc.bench.loop_timing import time_loops
from maepetsc.bench.random_cells import random_triangles


def random_cells_p2(n_elements, seed=0, curvature=0.1):
    """Random admissible curved P2 cells: (xe, ue (ne, 12), pe (ne, 6), kind, prow, params, H0),
    one parameter row."""
    rng = np.random.default_rng(seed)
    ne = int(n_elements)
    xe, sc = random_triangles(rng, ne)
    # P2 nodes, then u = D X + t + (curvature / size) * quadratic in (X - x_c)
    xn = np.concatenate([xe, 0.5 * (xe[:, [a for a, _ in P2_EDGES]] + xe[:, [b for _, b in P2_EDGES]])],
                        axis=1)
    D = 0.1 * rng.standard_normal((ne, 2, 2))
    t = 0.1 * rng.standard_normal((ne, 1, 2))
    xc = xe.mean(axis=1, keepdims=True)
    Q = curvature * rng.standard_normal((ne, 2, 3)) / sc[:, None, None]
    r = xn - xc
    quad = np.stack([r[..., 0] ** 2, r[..., 0] * r[..., 1], r[..., 1] ** 2], axis=-1)   # (ne, 6, 3)
    ue = (np.einsum("eij,eaj->eai", D, xn) + t + np.einsum("eik,eak->eai", Q, quad)).reshape(ne, 12)
    pe = rng.standard_normal((ne, 6)) * sc[:, None]
    kind = (np.arange(ne) % 3).astype(np.int32)
    params = param_row(150.0, 1.6, 0.06, 0.003, 1e-5)[None]
    prow = np.zeros(ne, dtype=np.int32)
    H0 = np.array([0.0, 0.05])
    return xe, ue, pe, kind, prow, params, H0


def bench_kernels_p2(n_elements=100_000, repeats=3, degree=None):
    """Time the P2 loops. Returns a dict with ``elements_per_second`` (residual +
    Jacobian), ``residual_only_elements_per_second``, ``energy_only_elements_per_second``,
    ``compile_s`` (first calls), ``n_elements``, ``quadrature_points``, ``degree``."""
    degree = QUAD_DEGREE_P2 if degree is None else int(degree)
    fam = family(2, 2)
    ne = int(n_elements)
    xe, ue, pe, kind, prow, params, H0 = random_cells_p2(ne)
    rpos = np.arange(18 * ne, dtype=np.int64).reshape(ne, 18)
    jpos = np.arange(324 * ne, dtype=np.int64).reshape(ne, 18, 18)
    res = np.zeros(18 * ne)
    jac = np.zeros(324 * ne)

    out = time_loops(fam, (xe, ue, pe, kind, prow, params, H0, rpos, jpos), res, jac, degree, repeats,
                     "bench_kernels_p2")
    return {
        **out,
        "degree": degree,
        "quadrature_points": int(rule_p2(degree)[0].shape[0]),
        "kinds": "beam, air (extension), air (paper) in equal parts",
    }


# ---------------------------------------------------------------- quadrature error ---
def beam_segment_mesh(h, length=2.0, thickness=0.5):
    """Structured right-triangle mesh of [0, length] × [-thickness/2, thickness/2]: xe (ne, 3, 2)."""
    nx, nz = int(round(length / h)), int(round(thickness / h))
    xs = np.linspace(0.0, length, nx + 1)
    zs = np.linspace(-0.5 * thickness, 0.5 * thickness, nz + 1)
    cells = []
    for i in range(nx):
        for j in range(nz):
            a, b = (xs[i], zs[j]), (xs[i + 1], zs[j])
            c, d = (xs[i + 1], zs[j + 1]), (xs[i], zs[j + 1])
            cells += [(a, b, c), (a, c, d)]
    return np.array(cells, dtype=np.float64)


def bending_state(xe, rho):
    """P2 interpolant of the pure bending map of radius ``rho`` (centre (0, rho)) and a
    smooth ψ: (ue (ne, 12), pe (ne, 6))."""
    L = np.array([[1.0 - x - y, x, y] for x, y in P2_NODES])
    X = np.einsum("na,eai->eni", L, xe)
    x, z = X[..., 0], X[..., 1]
    phi = np.stack([(rho - z) * np.sin(x / rho), rho - (rho - z) * np.cos(x / rho)], axis=-1)
    ue = (phi - X).reshape(len(xe), 12)
    pe = 0.05 * (np.sin(x) + z * z + 0.3 * x * z)
    return np.ascontiguousarray(ue), np.ascontiguousarray(pe)


def quadrature_sensitivity(h_values=(0.25, 0.125, 0.0625), radii=(3.0, 1.0), n_sub=4):
    """Relative quadrature error of the beam energy of a bending P2 state (see module
    docstring): list of dicts (rho, h, n_cells, energy_ref, rel_err_deg4, rel_err_deg6)."""
    params = param_row(150.0, 1.6, 0.06, 0.003, 1e-5)[None]
    H0 = np.array([0.0, 0.05])
    rule = composite_triangle_rule(6, n_sub)
    rows = []
    for rho in radii:
        for h in h_values:
            xe = beam_segment_mesh(h)
            ue, pe = bending_state(xe, rho)
            kind = np.zeros(len(xe), dtype=np.int32)
            prow = np.zeros(len(xe), dtype=np.int32)
            e4 = family(2, 2).energy(xe, ue, pe, kind, prow, params, H0, 4)[0]
            e6 = family(2, 2).energy(xe, ue, pe, kind, prow, params, H0, 6)[0]
            ref = sum(element_energy_p2(xe[e], ue[e], pe[e], 0, params[0], H0, False, rule=rule)[0]
                      for e in range(len(xe)))
            rows.append({"rho": rho, "h": h, "n_cells": len(xe), "energy_ref": ref,
                         "rel_err_deg4": abs(e4 - ref) / abs(ref), "rel_err_deg6": abs(e6 - ref) / abs(ref)})
    return rows


if __name__ == "__main__":
    import json

    print(json.dumps({"bench": bench_kernels_p2(), "quadrature": quadrature_sensitivity()}, indent=2))
