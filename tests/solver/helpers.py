"""Shared set-up for solver tests: small configs, cases on a given communicator."""
import numpy as np

from maepetsc import config, petsc
from maepetsc.problem import Cantilever

PETSc = petsc.init()


def cfg(**kw):
    base = {"h_beam": 1.0, "box": [30.0, 30.0, 45.0]}
    base.update(kw)
    return config.validate(base)


def solved_case(c, comm=None, mesh=None):
    """Gravity then H0 (if non-zero) on ``comm`` (default world); returns the case."""
    case = Cantilever(c, PETSc, comm=comm, mesh=mesh)
    if c["rigid"]:
        case.set_load(0.0, c["H0"])
        ok, its, reason = case.solver.solve(case.X)
        assert ok, reason
        return case
    if c["gravity"]:
        case.solve_gravity()
    if c["H0"]:
        case.follow_H0([c["H0"]])
    return case


def observed_orders(history):
    """Convergence orders log(r_{k+1}/r_k) / log(r_k/r_{k-1}) of a residual history."""
    r = np.asarray(history, dtype=float)
    r = r[r > 0]
    return [np.log(r[k + 1] / r[k]) / np.log(r[k] / r[k - 1]) for k in range(1, len(r) - 1)]
