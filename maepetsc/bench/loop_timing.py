"""Timing of one element family's batched loops on a set of cells (one core): the first calls'
compile or cache-load time, then the best of ``repeats`` calls of residual + Jacobian, residual
only and energy only, as cells per second."""
from __future__ import annotations

import time


def time_loops(fam, cells, res, jac, degree, repeats, name) -> dict:
    """``cells`` = (xe, ue, pe, kind, prow, params, H0, rpos, jpos) of :mod:`kernels.families`'
    loops; ``res``/``jac`` their output arrays. RuntimeError if a cell of the set is bad."""
    xe, ue, pe, kind, prow, params, H0, rpos, jpos = cells
    ne = xe.shape[0]

    def call(sl, want_jac):
        return fam.assemble(xe[sl], ue[sl], pe[sl], kind[sl], prow[sl], params, H0, rpos[sl], jpos[sl], res, jac,
                            want_jac, degree, None, 0.5)

    def energy(sl):
        return fam.energy(xe[sl], ue[sl], pe[sl], kind[sl], prow[sl], params, H0, degree)

    t0 = time.perf_counter()
    call(slice(0, 3), True)
    call(slice(0, 3), False)
    energy(slice(0, 3))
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
        raise RuntimeError(f"{name}: {out[1]} bad cells in the random set")
    t_res, _ = best(lambda: call(full, False))
    t_en, _ = best(lambda: energy(full))
    return {"elements_per_second": ne / t_full, "residual_only_elements_per_second": ne / t_res,
            "energy_only_elements_per_second": ne / t_en, "compile_s": compile_s, "n_elements": ne}
