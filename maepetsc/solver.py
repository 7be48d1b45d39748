"""PETSc SNES for one load state: Newton (newtonls) with a backtracking line search, MUMPS LU.

Defaults (all overridable from the command line, e.g. ``-snes_linesearch_type l2``,
``-pc_factor_mat_solver_type superlu_dist``, ``-snes_rtol 1e-8``, ``-snes_monitor``):

* ``newtonls`` with the ``basic`` line search (full Newton steps) and a domain pre-check.
  The energy is a saddle point (minimum in u, maximum in psi), so an energy-based line
  search does not apply, and a residual-norm search stalls: with K = 150 G the full Newton
  step raises ||F|| at the second iteration (2e-5 -> 4e-5) and then converges quadratically
  (-> 2e-9 -> 1e-12), while ``bt`` cuts it to lambda ~ 0.1 and crawls (model.md numerical
  notes say the same). Measured, sample 4 fitted, H0 = -40 kA/m, h_beam 1 mm, box 30 30 45:
  basic 8 load steps / 35 Newton its / 2.0 s; bt 13 / 95 / 5.5 s; l2 10 / 74 / 10 s.
  Globalisation comes from the load continuation (predictor, step halving) instead;
  ``-snes_linesearch_type bt`` restores backtracking.
* The pre-check shortens any Newton step that would make a cell inadmissible:
  det F must stay above ``J2_FRACTION`` of its current value in every cell
  (fraction-to-the-boundary rule), so steps that invert cells are never tried, let alone accepted.
* ``preonly`` + ``lu`` with MUMPS: the extension model's Jacobian is unsymmetric, the paper
  model's symmetric indefinite; LU handles both.
"""
from __future__ import annotations

import time

import numpy as np

J2_FRACTION = 0.05
DEFAULT_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    "snes_rtol": 1e-10,
    "snes_atol": 1e-10,
    "snes_stol": 1e-14,
    "snes_max_it": 12,
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
}


class NewtonSolver:
    """SNES on an :class:`maepetsc.assembly.Assembler`; ``solve(X)`` for the current load."""

    def __init__(self, asm, prefix: str = ""):
        PETSc = asm.PETSc
        self.asm = asm
        self.PETSc = PETSc
        opts = PETSc.Options(prefix)
        for k, v in DEFAULT_OPTIONS.items():
            if not opts.hasName(k):
                opts[k] = v
        self.F = asm.create_vec()
        self.J = asm.create_mat()
        snes = PETSc.SNES().create(comm=asm.comm)
        snes.setOptionsPrefix(prefix)
        snes.setFunction(self._function, self.F)
        snes.setJacobian(self._jacobian, self.J, self.J)
        snes.setLineSearchPreCheck(self._precheck)
        snes.setFromOptions()
        self.snes = snes
        # With full Newton steps the Jacobian is always wanted at the point of the last
        # residual, so both come from one element loop (the Jacobian callback then only
        # marks the matrix changed); with a searching line search they stay separate.
        self.fused = opts.getString("snes_linesearch_type", "basic") == "basic"
        self._fused_at = None
        self.timings = {"residual_s": 0.0, "jacobian_s": 0.0, "solve_s": 0.0, "precheck_s": 0.0}
        self.n_residual = 0
        self.n_jacobian = 0
        self.history = []          # residual norms of the last solve

    # -- callbacks ------------------------------------------------------------------------
    def _function(self, snes, X, F):
        t = time.perf_counter()
        self.asm.residual(X, F, with_jacobian=self.fused)
        self._fused_at = (X.handle, X.stateGet()) if self.fused else None
        self.timings["residual_s"] += time.perf_counter() - t
        self.n_residual += 1

    def _jacobian(self, snes, X, J, P):
        t = time.perf_counter()
        if self._fused_at == (X.handle, X.stateGet()):
            P.assemble()               # values already written by the last residual evaluation
        else:
            self.asm.jacobian(X, P)
        self.timings["jacobian_s"] += time.perf_counter() - t
        self.n_jacobian += 1

    def _precheck(self, X, Y):
        """Scale the step Y (X_new = X - Y) so that det F > J2_FRACTION * det F_old everywhere."""
        t0 = time.perf_counter()
        asm = self.asm
        ux, _ = asm.gather(X)
        uy, _ = asm.gather(Y)
        j_old = asm.min_J2_cells(ux)
        s = 1.0
        for _ in range(40):
            ok = bool((asm.min_J2_cells(ux - s * uy) > J2_FRACTION * j_old).all())
            ok = asm.comm.tompi4py().allreduce(ok, op=_land())
            if ok:
                break
            s *= 0.5
        self.timings["precheck_s"] += time.perf_counter() - t0
        if s < 1.0:
            Y.scale(s)
            return True
        return False

    # -- solve ----------------------------------------------------------------------------
    def solve(self, X):
        """Newton from X (updated in place). Returns (converged, iterations, reason string)."""
        t = time.perf_counter()
        self.snes.setConvergenceHistory(length=200, reset=True)
        try:
            self.snes.solve(None, X)
        finally:
            self.timings["solve_s"] += time.perf_counter() - t
        r, _ = self.snes.getConvergenceHistory()
        self.history = list(np.asarray(r, dtype=float))
        reason = self.snes.getConvergedReason()
        return reason > 0, self.snes.getIterationNumber(), _reason_name(self.PETSc, reason)

    def destroy(self):
        self.snes.destroy()
        self.J.destroy()
        self.F.destroy()


def _land():
    from mpi4py import MPI

    return MPI.LAND


def _reason_name(PETSc, reason: int) -> str:
    for k, v in vars(PETSc.SNES.ConvergedReason).items():
        if not k.startswith("_") and v == reason and k.isupper():
            return k
    return str(reason)
