"""The continuation tangent dX/dt of a converged state: its load derivative of the residual by
central differences and one solve with the Newton solver's factor in hand (no factorization).
"""
from __future__ import annotations

import time


def tangent(solver, X, set_load, t, h, out) -> bool:
    """``out`` = dX/dt = -J^-1 dR/dt at the state ``X`` converged by ``solver``'s last solve at load
    ``t`` (``set_load(t)`` puts it in), with the factor in hand: J of that solve's last Newton step.
    dR/dt is the central difference over t +- h, exact to round-off for any h: R is affine in the
    gravity factor (gamma u_z) and quadratic in H0 (H = H0 - F^-T grad psi, model.md). Returns False
    (``out`` untouched) when there is no such factor (no converged solve at X, or a failed solve
    since) or a Krylov solve on it fails."""
    if not solver.has_factor_at(X):
        return False
    t0 = time.perf_counter()
    if solver.tangent_work is None:
        solver.tangent_work = (solver.F.duplicate(), solver.F.duplicate())
    rp, rm = solver.tangent_work
    set_load(t + h)
    bad = solver.asm.residual(X, rp)
    set_load(t - h)
    bad += solver.asm.residual(X, rm)
    set_load(t)
    ok = solver.asm.comm.tompi4py().allreduce(bad) == 0
    if ok:
        rp.axpy(-1.0, rm)
        rp.scale(-0.5 / h)
        ok, its = solver.solve_with_factor(rp, out, solver.tangent_rtol)
        solver.n_tangent_krylov += its
    if ok:
        solver.n_tangent += 1
    solver.timings["tangent_s"] += time.perf_counter() - t0
    return ok
