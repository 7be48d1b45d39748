"""PETSc SNES for one load state: Newton (newtonls) with full steps, MUMPS LU or LDL^T.

Each solver has an options prefix (``""`` for a case's own solver, ``"coarse_"`` for the coarse
load path of the two-level solve, see :mod:`maepetsc.solve.loadpath`). Its defaults are pushed
under that prefix only for its ``setFromOptions`` and only where the user set nothing, then
removed; its MUMPS ICNTLs are set on its factor matrix. So every default is overridable from the
command line for one solver, e.g. ``-snes_linesearch_type l2``, ``-pc_factor_mat_solver_type
superlu_dist``, ``-snes_rtol 1e-8``, ``-snes_monitor`` (the case's solver) or
``-coarse_snes_monitor``, ``-coarse_snes_max_it 20`` (the coarse path's):

* ``newtonls`` with the ``basic`` line search (full Newton steps) and a domain pre-check.
  The energy is a saddle point (minimum in u, maximum in psi), so an energy-based line
  search does not apply, and a residual-norm search stalls: with K = 150 G the full Newton
  step raises ||F|| once and then converges quadratically, while ``bt`` cuts it to
  lambda ~ 0.1 and crawls (model.md numerical notes say the same; measurements in
  docs/numerics.md). Globalisation comes from the load continuation (predictor, step halving) instead;
  ``-snes_linesearch_type bt`` restores backtracking.
* The pre-check shortens any Newton step that would make a cell inadmissible:
  det F must stay above ``J2_FRACTION`` of its current value in every cell
  (fraction-to-the-boundary rule), so steps that invert cells are never tried, let alone accepted.
* ``preonly`` with MUMPS: ``lu`` for the extension model's unsymmetric Jacobian, ``cholesky``
  (MUMPS LDL^T, sym = 2) for the paper model's symmetric indefinite one (every equation comes
  from U; faster factorizations on the same Newton path, docs/numerics.md); ``-pc_type lu``
  overrides. MUMPS' analysis (ordering and symbolic
  factorization) is done once per matrix and reused by every Newton step and load step (the
  pattern never changes); only numeric factorizations repeat.
* Convergence: PETSc's default test (``-snes_atol``, ``-snes_rtol``, ``-snes_stol``,
  ``-snes_divergence_tolerance``) plus a stagnation stop (``STAGNATION_*``): a failed solve
  ends after 5-6 iterations instead of 12, with the same accepted steps (docs/numerics.md); in
  the paper model also a slow-contraction stop (``MIN_CONTRACTION``, ``-newton_min_contraction``).
"""
from __future__ import annotations

import contextlib
import time

import numpy as np

from maepetsc.model.options import Air
from maepetsc.solve import linear, mumps
from maepetsc.solve.faults import from_env
from maepetsc.solve.progress import SolveProgress

J2_FRACTION = 0.05
# Stagnation: from iteration STAGNATION_FROM on, a solve whose best residual norm of the last
# STAGNATION_WINDOW iterations is not STAGNATION_FACTOR below the best one before them has left
# Newton's basin (converged solves fall by far more; docs/numerics.md, Newton); it is stopped there
# instead of at -snes_max_it, and the continuation cuts the step sooner.
# ``-snes_convergence_test default`` restores PETSc's test.
STAGNATION_FROM, STAGNATION_WINDOW, STAGNATION_FACTOR = 5, 3, 0.1
# No progress: a solve whose ||F|| after NO_PROGRESS_AT full Newton steps is still above the initial
# one is stopped there: converged solves have fallen well below it by then, the failed attempts of a
# path towards a limit point sit at or above it (docs/numerics.md, Newton).
NO_PROGRESS_AT = 3
# Slow contraction (-<prefix>newton_min_contraction q, 0 = off), per air model: a solve whose
# ||F_k|| is above q^(k-1) ||F_0|| at any iteration k >= 2 is stopped there. The paper model's
# converged solves stay far below that, so only solves that fail anyway stop sooner (the same path).
# The extension model's soft bending mode can raise ||F|| in the first iteration before Newton
# converges quadratically, so it keeps the test off (docs/numerics.md, Newton).
MIN_CONTRACTION = {Air.EXTENSION: 0.0, Air.PAPER: 0.5}
DEFAULT_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    "snes_rtol": 1e-10,
    "snes_atol": 1e-10,
    "snes_stol": 1e-14,
    "snes_max_it": 12,
}
# continuation predictor of this solver's load paths (maepetsc.solve.continuation.PREDICTORS) per
# air model; -<prefix>continuation_predictor overrides it. The paper model stays with the linear
# tangent: with the quadratic one it reached another equilibrium (docs/numerics.md, predictor)
PREDICTOR = {Air.EXTENSION: "quadratic", Air.PAPER: "tangent"}
# Reused factorizations (-<prefix>newton_refactor_its N, N > 0): GMRES on the current Jacobian,
# preconditioned by the factor in hand, which is redone at the first Newton iteration of every
# solve (a load step), when the last GMRES solve took more than N iterations, when the residual
# fell less than REFACTOR_STALL in the last Newton step, and after a failed solve. 0: a
# factorization per Newton iteration, preonly. The default along a load path in 2D, per air model:
# the extension model's Jacobian moves little within a load step, so fewer factorizations take the
# same steps; the paper model's does not. 3D: exact Newton (docs/numerics.md, reused factorizations).
REFACTOR_ITS = {Air.EXTENSION: 3, Air.PAPER: 0}
# Newton from a guess (the two-level solve's real mesh, a convergence study's finer level): reused
# factorizations with this N (:meth:`NewtonSolver.reuse_factorizations`) unless the user chose the
# linear solve (-newton_refactor_its, -ksp_type, -pc_type): the Jacobian moves little from the
# interpolated start to the solution, so GMRES needs about 3 iterations per Newton step with the
# start's factor (docs/numerics.md, reused factorizations)
REFACTOR_ITS_FROM_GUESS = 10
REFACTOR_STALL = 0.5
# GMRES on a reused factor stops at a relative (preconditioned) residual of KRYLOV_RTOL: an inexact
# Newton step whose error (1e-3 of the step) is below what the nonlinearity leaves anyway; Newton
# still stops on the same ||F|| test (docs/numerics.md, reused factorizations)
KRYLOV_RTOL, KRYLOV_MAX_IT = 1e-3, 30
# Relative tolerance of a tangent dX/dt solved by a Krylov method (the fieldsplit, reused
# factorizations): it is only a predictor, whose error from the load step (O(dt^2) for the
# linear one) is far above 1e-6 of dX/dt dt; -<prefix>continuation_tangent_rtol overrides it.
TANGENT_RTOL = 1e-6


class NewtonSolver:
    """SNES on an :class:`maepetsc.fem.assembly.Assembler`; ``solve(X)`` for the current load.

    ``linear_solver``: ``"lu"`` (MUMPS, the module docstring) or ``"fieldsplit"`` (the iterative
    solver of :mod:`maepetsc.solve.linear`, its defaults under the same prefix)."""

    def __init__(self, asm, prefix: str = "", linear_solver: str = "lu", defaults=None):
        PETSc = asm.PETSc
        self.asm = asm
        self.PETSc = PETSc
        self.prefix = prefix
        if linear_solver not in linear.SOLVERS:
            raise ValueError(f"linear_solver = {linear_solver!r}: allowed are {', '.join(map(repr, linear.SOLVERS))}")
        self.iterative = linear_solver == "fieldsplit"
        self.linear_solver = linear_solver
        # every equation comes from the energy U only with the paper air model (model.md)
        self.symmetric = asm.air == Air.PAPER
        opts = PETSc.Options(prefix)
        self._opts = opts
        self.refactor_its = 0 if self.iterative else opts.getInt(
            "newton_refactor_its", REFACTOR_ITS[asm.air] if asm.dim == 2 else 0)
        self._user_linear = any(opts.hasName(k) for k in ("newton_refactor_its", "ksp_type", "pc_type"))
        self.F = asm.create_vec()
        self.J = asm.create_mat()
        # reused factorizations: the factor is of P, a second matrix on the same values whose
        # state (hence PETSc's refactorization) changes only when P.assemble() is called
        self.P = asm.create_mat() if self.refactor_its > 0 else self.J
        snes = PETSc.SNES().create(comm=asm.comm)
        snes.setOptionsPrefix(prefix)
        snes.setFunction(self._function, self.F)
        snes.setJacobian(self._jacobian, self.J, self.P)
        snes.setLineSearchPreCheck(self._precheck)
        # direct solve, set before setFromOptions so that -ksp_type/-pc_type/... override it:
        # LDL^T (MUMPS sym = 2) for the paper model's symmetric indefinite Jacobian, LU for
        # the extension model's unsymmetric one
        ksp = snes.getKSP()
        self._split = None
        if self.iterative:
            self._split = linear.set_up_fieldsplit(ksp, asm)
        elif self.refactor_its > 0:
            self._krylov_on_factor(snes)
        else:
            ksp.setType("preonly")
        if not self.iterative:
            pc = ksp.getPC()
            pc.setType("cholesky" if self.symmetric else "lu")
            pc.setFactorSolverType("mumps")
        # This solver's defaults go into the options database under its prefix only where the
        # user gave none, for setFromOptions alone, and are removed again (as DOLFINx's
        # NonlinearProblem does with petsc_options): the user's options always win, and no
        # other solver (another prefix, or a later one) sees them. The fieldsplit's blocks read
        # theirs at the PC's set-up, in a solve: there the defaults are pushed again (_options).
        # The MUMPS defaults go there too: PETSc 3.18 resets ICNTL(7) on the factor to 7 on one
        # rank when it starts MUMPS, and reads the database at the analysis (inside a solve)
        self._defaults = dict(DEFAULT_OPTIONS, **(linear.DEFAULT_OPTIONS if self.iterative else
                                                  mumps.mumps_defaults(asm.comm.size, self.symmetric, asm.dim)),
                              **(defaults or {}))
        with self._options():
            snes.setFromOptions()
            custom_test = opts.hasName("snes_convergence_test")
            self._divtol = opts.getReal("snes_divergence_tolerance", 1e4)
            linesearch = opts.getString("snes_linesearch_type")
            self.predictor = opts.getString("continuation_predictor", PREDICTOR[asm.air])
            self.tangent_rtol = opts.getReal("continuation_tangent_rtol", TANGENT_RTOL)
            self.min_contraction = opts.getReal("newton_min_contraction", MIN_CONTRACTION[asm.air])
        if not custom_test:
            snes.setConvergenceTest(self._converged)
        self._stopped = None           # why the last solve was stopped early: "stagnation", "no progress", "slow"
        self.snes = snes
        # With full Newton steps the Jacobian is always wanted at the point of the last
        # residual, so both come from one element loop (the Jacobian callback then only
        # marks the matrix changed); with a searching line search they stay separate.
        self.fused = linesearch == "basic"
        self._fused_at = None
        # The line search evaluates F at its work vector W and then copies W into X, so the
        # Jacobian is asked for at another Vec (and state) than the last residual: the point of
        # the last fused evaluation is kept (a copy, O(n)) and compared by value.
        self._fused_x = None
        self.n_fused_reused = 0        # Jacobian callbacks served by the last residual's element loop
        self.timings = {"residual_s": 0.0, "jacobian_s": 0.0, "solve_s": 0.0, "precheck_s": 0.0, "tangent_s": 0.0}
        self.n_tangent = 0             # tangents dX/dt computed with the factor in hand
        self.n_tangent_krylov = 0      # Krylov iterations of those tangents (fieldsplit, reused factors)
        self.n_krylov = 0              # Krylov iterations (reused factorizations, fieldsplit)
        self.krylov_per_newton = []    # fieldsplit: Krylov iterations of every Newton step (converged or not)
        self.n_refactor = 0            # factorizations asked for (reused factorizations)
        self._have_factor = False      # reused factorizations: a factor worth reusing is in hand
        self._pc_failed = PETSc.KSP.ConvergedReason.DIVERGED_PCSETUP_FAILED
        self._factor_ok = False        # the factor is of J near the last converged state
        self._conv_x = None            # the last converged state (a copy) and its load
        self._conv_load = None
        self.tangent_work = None       # two residual vectors for dR/dt (maepetsc.solve.tangent)
        self.n_residual = 0
        self.n_jacobian = 0
        self.history = []          # residual norms of the last solve
        self.load = (0.0, 0.0)     # (gravity factor, H0 in A/m), set by the problem's set_load
        self._max_bad = 0          # most inadmissible local cells in one residual of the current solve

        self._fault = from_env()   # TEST-ONLY fault injection (MAEPETSC_INJECT_FAULT); None normally
        self.meter = SolveProgress(self)   # its ``log``: progress lines inside long solves
        self._set_factor_options()

    @staticmethod
    def _krylov_on_factor(snes):
        """Reused factorizations: GMRES preconditioned by the factor in hand."""
        ksp = snes.getKSP()
        ksp.setType("gmres")
        ksp.setGMRESRestart(KRYLOV_MAX_IT)
        ksp.setTolerances(rtol=KRYLOV_RTOL, max_it=KRYLOV_MAX_IT)
        # a GMRES solve that did not converge is an inexact Newton step, then a refactorization
        # (not a failed load step); a failed factorization still ends the solve (_converged)
        snes.setMaxLinearSolveFailures(1000)

    def reuse_factorizations(self, n: int) -> None:
        """From now on reuse factorizations with ``N = n`` (see ``REFACTOR_ITS``; every solve's
        first Newton iteration refactors). Nothing changes for the fieldsplit, for n <= 0, or when the user chose
        the linear solve (``-newton_refactor_its``, ``-ksp_type``, ``-pc_type`` under the prefix)."""
        if self.iterative or n <= 0 or self._user_linear:
            return
        if self.refactor_its <= 0:
            self.P = self.asm.create_mat()
            self.snes.setJacobian(self._jacobian, self.J, self.P)
            self._krylov_on_factor(self.snes)
            self.snes.getKSP().getPC().reset()
            self._set_factor_options()
            self._factor_ok = False
        self.refactor_its = n

    @contextlib.contextmanager
    def factor_only(self, shared: bool = True):
        """For the block, the KSP is the direct solve on the factor of :attr:`P` (``preonly``), for
        a caller that shares it (the modal analysis' shift-and-invert); ``shared=False``: no change.
        Afterwards the KSP raises on a failed solve only if it did before: SLEPc's shift-and-invert
        sets it to, and a failed factorization in a later Newton solve must stay a rejected step."""
        if not shared:
            yield
            return
        ksp = self.snes.getKSP()
        raises, ksp_type = ksp.getErrorIfNotConverged(), ksp.getType()
        on_factor = self.P is not self.J and not self.iterative
        if on_factor:
            ksp.setType("preonly")
        try:
            yield
        finally:
            ksp.setErrorIfNotConverged(raises)
            if on_factor:
                if ksp_type == "gmres":
                    self._krylov_on_factor(self.snes)
                else:
                    ksp.setType(ksp_type)      # the user's -ksp_type (e.g. preonly: chord steps)

    @contextlib.contextmanager
    def _options(self):
        """This solver's defaults in the options database (under its prefix, where the user gave
        none) for the duration of the block."""
        opts = self._opts
        pushed = [k for k in self._defaults if not opts.hasName(k)]
        for k in pushed:
            opts[k] = self._defaults[k]
        try:
            yield
        finally:
            for k in pushed:
                opts.delValue(k)

    # -- callbacks ------------------------------------------------------------------------
    def _function(self, snes, X, F):
        t = time.perf_counter()
        n_bad = self.asm.residual(X, F, with_jacobian=self.fused)
        if n_bad > self._max_bad:
            self._max_bad = n_bad
        if self._fault is not None:
            self._fault.residual(self, F)
        self._fused_at = (X.handle, X.stateGet()) if self.fused else None
        if self.fused:
            if self._fused_x is None:
                self._fused_x = X.duplicate()
            X.copy(self._fused_x)
        self.timings["residual_s"] += time.perf_counter() - t
        self.n_residual += 1
        self.meter.tick("residual evaluated")

    def _jacobian(self, snes, X, J, P):
        t = time.perf_counter()
        if self.jacobian_current_at(X):
            J.assemble()               # values already written by the last residual evaluation
            self.n_fused_reused += 1
        else:
            self.asm.jacobian(X, J)
        if self._fault is not None:
            self._fault.jacobian(self, J)
        if P is not J and self._refactor_now():
            P.assemble()               # new state: PETSc refactors P (its values are J's)
        self.timings["jacobian_s"] += time.perf_counter() - t
        self.n_jacobian += 1
        self.meter.tick("Jacobian assembled, linear solve next")

    def _refactor_now(self) -> bool:
        """Reused factorizations: whether this Newton iteration refactors (see ``REFACTOR_ITS``)."""
        f = getattr(self, "_fnorms", [])
        stalled = len(f) >= 2 and f[-1] > REFACTOR_STALL * f[-2]
        ksp = self.snes.getKSP()
        slow = ksp.getIterationNumber() > self.refactor_its or ksp.getConvergedReason() < 0
        refactor = not self._have_factor or slow or stalled
        self._have_factor = True
        self.n_refactor += refactor
        return refactor

    def _converged(self, snes, it, norms):
        """PETSc's default test (SNESConvergedDefault: atol, rtol, stol, divergence tolerance,
        NaN; -snes_max_it is the solver's) plus the no-progress, slow-contraction and stagnation
        stops (``NO_PROGRESS_AT``, ``MIN_CONTRACTION``, ``STAGNATION_*``)."""
        C = self.PETSc.SNES.ConvergedReason
        xnorm, ynorm, fnorm = norms
        rtol, atol, stol, _ = snes.getTolerances()
        if it == 0:
            self._fnorms = []
        self._fnorms.append(fnorm)
        self.meter.tick(f"||F|| = {fnorm:.3e}", it, fnorm)
        if it > 0 and self._reused_factor_failed():
            return C.DIVERGED_LINEAR_SOLVE   # (_precheck zeroed the step after it)
        if not np.isfinite(fnorm):
            return C.DIVERGED_FNORM_NAN
        if fnorm < atol:
            return C.CONVERGED_FNORM_ABS
        if it == 0:
            return C.ITERATING
        f0 = self._fnorms[0]
        if fnorm <= rtol * f0:
            return C.CONVERGED_FNORM_RELATIVE
        if ynorm < stol * xnorm:
            return C.CONVERGED_SNORM_RELATIVE
        if self._divtol > 0 and fnorm > self._divtol * f0:
            return C.DIVERGED_DTOL
        if it == NO_PROGRESS_AT and fnorm > f0:
            self._stopped = "no progress"
            return C.DIVERGED_DTOL
        q = self.min_contraction
        if q > 0 and it >= 2 and fnorm > q ** (it - 1) * f0:
            self._stopped = "slow"
            return C.DIVERGED_DTOL
        w = STAGNATION_WINDOW
        if it >= STAGNATION_FROM and min(self._fnorms[-w:]) > STAGNATION_FACTOR * min(self._fnorms[:-w]):
            self._stopped = "stagnation"
            return C.DIVERGED_DTOL
        return C.ITERATING

    def _reused_factor_failed(self) -> bool:
        """Reused factorizations: the last KSP solve's factorization of P failed."""
        return self.P is not self.J and self.snes.getKSP().getConvergedReason() == self._pc_failed

    def _precheck(self, X, Y):
        """Scale the step Y (X_new = X - Y) so that det F > J2_FRACTION * det F_old everywhere; with
        reused factorizations, Y = 0 after a failed factorization (the convergence test names it)."""
        t0 = time.perf_counter()
        self.meter.tick("linear solve done")
        if self._reused_factor_failed():
            # PETSc leaves an Inf step after a failed factorization, whose NaN residual would end
            # the solve before the convergence test names the MUMPS error
            Y.zeroEntries()
            return True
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

    def jacobian_current_at(self, X) -> bool:
        """Whether the matrix values are already the Jacobian at X: the last residual evaluation
        (with full Newton steps, the one that met the convergence test) was at X and filled them."""
        return self._fused_at is not None and (self._fused_at == (X.handle, X.stateGet())
                                               or X.equal(self._fused_x))

    def jacobian_overwritten(self):
        """The matrix values were replaced outside SNES (e.g. a Jacobian assembled for
        sensitivities): the next Jacobian request assembles instead of reusing the last
        residual's element loop."""
        self._fused_at = None

    # -- solve ----------------------------------------------------------------------------
    def solve(self, X):
        """Newton from X (updated in place). Returns (converged, iterations, reason string).

        On failure the reason names the cause (see :meth:`_failure`); a failed factorization
        is thrown away so that the next solve (a shorter load step) starts afresh.
        """
        t = time.perf_counter()
        self.meter.start(t)
        self._max_bad = 0
        self._stopped = None
        self._have_factor = False      # reused factorizations: the first Newton iteration refactors
        if self._fault is not None:
            self._fault.start_solve()
        self.snes.setConvergenceHistory(length=200, reset=True)
        try:
            with self._options():
                self.snes.solve(None, X)
        finally:
            self.timings["solve_s"] += time.perf_counter() - t
        r, lin = self.snes.getConvergenceHistory()
        self.history = list(np.asarray(r, dtype=float))
        reason = self.snes.getConvergedReason()
        its = self.snes.getIterationNumber()
        if self.P is not self.J or self.iterative:       # (preonly counts one iteration per solve)
            self.n_krylov += self.snes.getLinearSolveIterations()
        if self.iterative:
            self.krylov_per_newton += [int(k) for k in np.asarray(lin)[1:]]
        if reason > 0:
            # the factor is of J at the last Newton iterate but one (its = 0: the earlier one's)
            self._factor_ok = self._factor_ok or its > 0
            if self._conv_x is None:
                self._conv_x = X.duplicate()
            X.copy(self._conv_x)
            self._conv_load = self.load
            return True, its, _reason_name(self.PETSc, reason)
        self._factor_ok = False
        self._conv_load = None
        return False, its, self._failure(reason)

    def has_factor_at(self, X) -> bool:
        """Whether the factor in hand is J of the last Newton step of a converged solve at the state
        ``X`` and the current load (no failed solve since)."""
        return bool(self._factor_ok and self._conv_load == self.load and X.equal(self._conv_x))

    def solve_with_factor(self, rhs, out, rtol: float) -> tuple[bool, int]:
        """``out`` = J^-1 ``rhs`` with the factor in hand (see :meth:`has_factor_at`): one
        triangular solve, or GMRES to ``rtol`` on J of the last residual evaluation preconditioned by
        it (reused factorizations, the fieldsplit: its blocks of the last Newton step); nothing is
        refactored. Returns (converged, Krylov iterations)."""
        if self.P is self.J and not self.iterative:
            self.snes.getKSP().getPC().getFactorMatrix().solve(rhs, out)
            return True, 0
        ksp = self.snes.getKSP()
        tol = ksp.getTolerances()
        ksp.setTolerances(rtol=rtol)
        try:
            with self._options():
                ksp.solve(rhs, out)
        finally:
            ksp.setTolerances(*tol)
        self.n_krylov += ksp.getIterationNumber()
        return ksp.getConvergedReason() >= 0, ksp.getIterationNumber()

    def mumps_icntl(self) -> dict:
        """This solver's MUMPS ICNTLs (:func:`mumps_defaults`) as {N: value} of ICNTL(N)."""
        return {int(k.rsplit("_", 1)[1]): v for k, v in mumps.mumps_defaults(self.asm.comm.size, self.symmetric, self.asm.dim).items()}

    def _set_factor_options(self):
        """Put :meth:`mumps_icntl` on this solver's factor matrix (made now if need be), once per
        factor. PETSc reads ``-<prefix>mat_mumps_icntl_N`` at the analysis, after these values, so
        the user's options win. The same values are in the database while this solver sets up and
        solves (:attr:`_defaults`): on one rank PETSc 3.18 resets ICNTL(7) here when it starts
        MUMPS, and an analysis outside those blocks (a shared KSP) still gets the others."""
        ksp = self.snes.getKSP()
        pc = ksp.getPC()
        if pc.getType() not in ("lu", "cholesky") or pc.getFactorSolverType() != "mumps":
            return
        ksp.setOperators(self.J, self.P)
        pc.setFactorSetUpSolverType()
        F = pc.getFactorMatrix()
        for icntl, value in self.mumps_icntl().items():
            F.setMumpsIcntl(icntl, value)

    def _failure(self, reason: int) -> str:
        """``SNES_REASON: what happened`` for a failed solve (the same string on every rank).

        A MUMPS error is read from INFOG(1) (global over the ranks). PETSc 3.18's MUMPS
        interface skips every later numeric factorization once one has failed (it takes
        INFOG(1) < 0 for a failed analysis and keeps reporting the failure), so a failed
        factorization is reset here: the next solve redoes analysis and factorization, and
        a transient failure (cut step) does not become a permanent one.
        """
        PETSc = self.PETSc
        C = PETSc.SNES.ConvergedReason
        name = _reason_name(PETSc, reason)
        pc = self.snes.getKSP().getPC()
        infog1 = mumps.infog1(pc)
        if not self.iterative and ((infog1 is not None and infog1 < 0) or reason == C.DIVERGED_LINEAR_SOLVE):
            pc.reset()
            self._set_factor_options()      # the reset dropped the factor and its ICNTLs
        if reason == C.DIVERGED_LINEAR_SOLVE:
            if infog1 is not None and infog1 < 0:
                return f"{name}: MUMPS factorization failed: {mumps.mumps_error(infog1)}"
            kr = self.snes.getKSP().getConvergedReason()
            kname = next((k for k, v in vars(PETSc.KSP.ConvergedReason).items() if k.isupper() and v == kr), kr)
            return f"{name}: linear solve failed (KSP {kname})"
        if reason == C.DIVERGED_FNORM_NAN:
            bad = self.asm.comm.tompi4py().allreduce(self._max_bad > 0, op=_lor())
            why = " (inadmissible cells: det F <= 0 or no plane-stress solution)" if bad else ""
            return f"{name}: the residual is NaN or infinite{why}"
        if reason == C.DIVERGED_LINE_SEARCH:
            return f"{name}: the line search found no acceptable step"
        if reason == C.DIVERGED_DTOL and self._stopped is not None:
            # PETSc has no reason code of its own for these (DIVERGED_DTOL is returned to SNES)
            if self._stopped == "no progress":
                return (f"DIVERGED_NO_PROGRESS: ||F|| after {NO_PROGRESS_AT} Newton iterations "
                        "above its initial value")
            if self._stopped == "slow":
                k = self.snes.getIterationNumber()
                return (f"DIVERGED_SLOW_CONTRACTION: ||F|| after {k} Newton iterations above "
                        f"{self.min_contraction:g}^{k - 1} of its initial value (-newton_min_contraction)")
            return (f"DIVERGED_STAGNATION: Newton stagnated (||F|| fell less than "
                    f"{1 / STAGNATION_FACTOR:g}x in {STAGNATION_WINDOW} iterations)")
        if reason == C.DIVERGED_MAX_IT:
            return f"{name}: Newton iteration limit (-snes_max_it) reached"
        return name

    def destroy(self):
        for v in (self._fused_x, self._conv_x, *(self.tangent_work or ())):
            if v is not None:
                v.destroy()
        self.snes.destroy()
        for obj in self._split or ():
            obj.destroy()
        if self.P is not self.J:
            self.P.destroy()
        self.J.destroy()
        self.F.destroy()


def _land():
    from mpi4py import MPI

    return MPI.LAND


def _lor():
    from mpi4py import MPI

    return MPI.LOR


def _reason_name(PETSc, reason: int) -> str:
    for k, v in vars(PETSc.SNES.ConvergedReason).items():
        if not k.startswith("_") and v == reason and k.isupper():
            return k
    return str(reason)
