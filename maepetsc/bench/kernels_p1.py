"""Throughput of the batched element kernels (the family "tri-P1", ``kernels.families``) on one core.

``bench_kernels()`` builds random admissible cells (random affine triangles, mild
random affine displacement, random ψ; the three kinds in equal parts), times the
first call (compilation, or loading numba's cache) separately, then the best of
``repeats`` residual+Jacobian and residual-only calls. Each cell writes its own dense
12×12 block (``jpos = 144 e + 12 i + j``), so the scatter traffic is that of a real
assembly. Returns a JSON-able dict.

>>> r = bench_kernels(n_elements=2000, repeats=1)   # doctest: +SKIP
>>> sorted(r)[:3]
['compile_s', 'elements_per_second', 'kinds']
"""
from __future__ import annotations

import numpy as np

from kernels.constants import param_row
from kernels.families import family
from kernels.quadrature import DEFAULT_DEGREE, triangle_rule
from maepetsc.bench.loop_timing import time_loops
from maepetsc.bench.random_cells import random_triangles


def random_cells(n_elements, seed=0):
    """Random admissible cells: (xe, ue, pe, kind, prow, params, H0)."""
    rng = np.random.default_rng(seed)
    ne = int(n_elements)
    xe, sc = random_triangles(rng, ne)
    # mild displacement: u = D X + t with |D| ~ 0.1 (so J2 > 0)
    D = 0.1 * rng.standard_normal((ne, 2, 2))
    t = 0.1 * rng.standard_normal((ne, 1, 2))
    ue = (np.einsum("eij,eaj->eai", D, xe) + t).reshape(ne, 6)
    pe = rng.standard_normal((ne, 6)) * sc[:, None]
    kind = (np.arange(ne) % 3).astype(np.int32)
    params = param_row(150.0, 1.6, 0.06, 0.003, 1e-5)[None]
    prow = np.zeros(ne, dtype=np.int32)
    H0 = np.array([0.0, 0.05])
    return xe, ue, pe, kind, prow, params, H0


def bench_kernels(n_elements=200_000, repeats=3):
    """Time the energy loops of the family "tri-P1" as the assembly calls them; see the module
    docstring.

    Returns:
        dict with ``elements_per_second`` (residual + Jacobian),
        ``residual_only_elements_per_second``, ``energy_only_elements_per_second``,
        ``compile_s`` (first call, both variants), ``n_elements``,
        ``quadrature_points`` (of the equivalent exact rule; the kernel integrates the
        cell with exact moments, see ``kernels.element``), ``kinds``.
    """
    fam = family(2, 1)
    ne = int(n_elements)
    xe, ue, pe, kind, prow, params, H0 = random_cells(ne)
    rpos = np.arange(12 * ne, dtype=np.int64).reshape(ne, 12)
    jpos = np.arange(144 * ne, dtype=np.int64).reshape(ne, 12, 12)
    res = np.zeros(12 * ne)
    jac = np.zeros(144 * ne)
    dg = fam.quad_degree

    out = time_loops(fam, (xe, ue, pe, kind, prow, params, H0, rpos, jpos), res, jac, dg, repeats,
                     "bench_kernels")
    return {
        **out,
        "quadrature_points": int(triangle_rule(DEFAULT_DEGREE)[0].shape[0]),
        "kinds": "beam, air (extension), air (paper) in equal parts",
    }
