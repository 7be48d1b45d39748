"""TEST-ONLY fault injection through the environment variable ``MAEPETSC_INJECT_FAULT``.

The tests (``tests/solve/test_faults.py``, ``tests/cli/test_bad_input.py``) use it to prove that
the continuation survives transient solver faults and reports persistent ones cleanly, and that
an error on one rank ends every rank; it is not meant for real runs. Unset (the normal case)
:func:`from_env` returns ``None`` and the solver's callbacks pay one ``is not None`` test each.

    MAEPETSC_INJECT_FAULT=KIND[:KEY=VALUE,KEY=VALUE,...]

KIND:

* ``nan``       the residual becomes NaN (as it does for an inadmissible state);
* ``singular``  the values of this rank's first Jacobian row are zeroed after assembly, so
  the matrix MUMPS factors is exactly singular (MUMPS: INFOG(1) = -10);
* ``oom``       MUMPS' working-memory limit ICNTL(23) is set to 1 MB on the existing factor
  before it is refactored, so MUMPS itself runs out of memory (INFOG(1) = -19). Only after
  a first factorization in the same preconditioner (never at the first Newton iteration of
  a solve that follows a failed one);
* ``setup``     an exception on one rank (``rank=R``, or ``setup:R``) before the solve
  (:func:`at_setup`, called by the ``solve`` command).

KEYs (all optional):

* ``H0=A``     only while the applied field satisfies |H0| >= A (A/m);
* ``eval=K``   only from the K-th residual (``nan``) / Jacobian (``singular``, ``oom``)
  evaluation of a Newton solve on, 0 being the first (default 0: from the start);
* ``times=N``  at most N times per solver, i.e. per case (default: every time it is due);
* ``rank=R``   only on MPI rank R (default: every rank).

"""
from __future__ import annotations

import os

import numpy as np

ENV = "MAEPETSC_INJECT_FAULT"
KINDS = ("nan", "singular", "oom", "setup")


class Fault:
    def __init__(self, kind: str, H0: float = 0.0, eval: int = 0, times: int | None = None,
                 rank: int | None = None):
        if kind not in KINDS:
            raise ValueError(f"{ENV}: unknown solver fault kind {kind!r} (one of {', '.join(KINDS)})")
        self.kind, self.H0, self.eval, self.times, self.rank = kind, float(H0), eval, times, rank
        self.fired = 0
        self._count = 0                # evaluations of the watched callback in the current solve

    def start_solve(self):
        self._count = 0

    def _due(self, solver) -> bool:
        k = self._count
        self._count += 1
        if self.rank is not None and solver.asm.comm.rank != self.rank:
            return False
        if self.times is not None and self.fired >= self.times:
            return False
        if k < self.eval:
            return False
        return abs(solver.load[1]) >= self.H0

    # -- hooks called by maepetsc.solve.newton.NewtonSolver ------------------------------------
    def residual(self, solver, F):
        if self.kind == "nan" and self._due(solver):
            F.getArray()[:] = np.nan    # local array only: no collective call on one rank
            self.fired += 1

    def jacobian(self, solver, P):
        """After assembly: the shared value array is what MUMPS reads at the factorization."""
        if self.kind == "singular":
            if self._due(solver):
                asm = solver.asm
                d0, d1 = int(asm._d_ptr[0]), int(asm._d_ptr[1])
                asm.values[d0:d1] = 0.0
                if asm.comm.size > 1:
                    o0, o1 = int(asm._o_ptr[0]), int(asm._o_ptr[1])
                    asm.values[asm.n_diag + o0:asm.n_diag + o1] = 0.0
                self.fired += 1
        elif self.kind == "oom":
            try:
                Fm = solver.snes.getKSP().getPC().getFactorMatrix()   # error before a factorization
            except Exception:                                           # noqa: BLE001
                Fm = None
            if self._due(solver) and Fm is not None:
                Fm.setMumpsIcntl(23, 1)
                self.fired += 1


def parse(spec: str) -> Fault | None:
    """The :class:`Fault` of ``spec``, or None for an unknown kind."""
    kind, _, rest = spec.partition(":")
    if kind not in KINDS:
        return None
    if kind == "setup" and rest.strip().isdigit():
        rest = f"rank={rest.strip()}"
    kw = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        k, eq, v = item.partition("=")
        if not eq or k not in ("H0", "eval", "times", "rank"):
            raise ValueError(f"{ENV}={spec!r}: expected KEY=VALUE with KEY one of H0, eval, times, rank")
        kw[k] = float(v) if k == "H0" else int(v)
    return Fault(kind, **kw)


def from_env() -> Fault | None:
    spec = os.environ.get(ENV)
    return parse(spec) if spec else None


def at_setup() -> None:
    """Raise on the rank a ``setup`` fault names (a no-op otherwise): an error local to one rank."""
    f = from_env()
    if f is None or f.kind != "setup":
        return
    from mpi4py import MPI

    rank = MPI.COMM_WORLD.rank
    if f.rank in (None, rank):
        raise RuntimeError(f"injected fault at setup on rank {rank} ({ENV})")
