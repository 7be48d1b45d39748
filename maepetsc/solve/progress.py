"""Progress lines inside a long Newton solve (:class:`SolveProgress`).

At the first callback of the solver (residual, Jacobian, linear solve done, convergence test)
``EVERY_S`` after the solve's start or its last line, one line names the iteration, the load and
what was just done: a solve of minutes (a large 3D mesh) is never silent for long. A single MUMPS
factorization is one C call: nothing is printed while it runs, the next callback reports it.
"""
from __future__ import annotations

import time

EVERY_S = 10.0


class SolveProgress:
    """The progress of one :class:`~maepetsc.solve.newton.NewtonSolver` (its ``load``: (gravity
    factor, H0 in A/m)); ``log`` (a callable taking one line, None: silent) prints."""

    def __init__(self, solver, log=None):
        self.solver = solver
        self.log = log
        self.t_solve = self.t_line = 0.0
        self.iteration = 0
        self.fnorm = None

    def start(self, t: float | None = None) -> None:
        """A solve starts (at ``time.perf_counter()`` ``t``)."""
        self.t_solve = self.t_line = time.perf_counter() if t is None else t
        self.iteration, self.fnorm = 0, None

    def tick(self, what: str, iteration: int | None = None, fnorm: float | None = None) -> None:
        """``what`` was done (at Newton ``iteration`` with residual norm ``fnorm``, if known): a line
        if ``EVERY_S`` have passed since the solve's start or the last line."""
        if iteration is not None:
            self.iteration, self.fnorm = iteration, fnorm
        now = time.perf_counter()
        if self.log is None or now - self.t_line < EVERY_S:
            return
        self.t_line = now
        g, H0 = self.solver.load
        last = f", last ||F|| = {self.fnorm:.3e}" if self.fnorm is not None and fnorm is None else ""
        self.log(f"    ... Newton at gravity {g:g}, H0 = {H0:g} A/m, {self.iteration} iteration(s) done: {what}{last}; "
                 f"{now - self.t_solve:.0f} s into this solve")
