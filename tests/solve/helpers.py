"""Shared set-up for solver tests: small configs, cases on a given communicator."""
import contextlib

import numpy as np

from maepetsc.model import config
from maepetsc.solve import quantities
from maepetsc.solve import petsc
from maepetsc.solve.problem import Cantilever

PETSc = petsc.init()
L, A = 0.06, 0.005   # beam length and thickness of model.md, m

SMALL = dict(sample=1, Mr=0.0, chi0=0.0, H0=0.0, rho="1kg/m3", h_beam=0.5)    # a tiny density: with its unit


def beam_formula_mm(c):
    """Eq. 1 with Young's modulus E = 9 kappa G / (3 kappa + 1) of the finite K (eq. 1 takes E = 3G)
    and the Timoshenko shear term a^2 / (k L^2), k = 5/6 (+0.83%)."""
    from maepetsc.model.config import material

    m = material(c)
    E = 9 * m["kappa"] * m["G"] / (3 * m["kappa"] + 1)
    eb = 3 * m["rho"] * 9.81 * L ** 4 / (2 * E * A ** 2)
    return -1e3 * eb * (1 + A ** 2 / (5 / 6 * L ** 2))


def tip_uz_mm(case):
    return quantities.state_summary(case, case.X).tip_uz_mm


def cfg(**kw):
    base = {"h_beam": 1.0}
    if kw.get("far_field") != "kelvin":   # a small box, unless the test asks for the exact far field
        base["box"] = [30.0, 30.0, 45.0]
    base.update(kw)
    return config.validate(base)


def solved_case(c, comm=None, mesh=None):
    """Gravity (and magnets) then H0 (if non-zero) on ``comm`` (default world); returns the case."""
    case = Cantilever(c, PETSc, comm=comm, mesh=mesh)
    if c["rigid"]:
        case.set_load(1.0, c["H0"])
        ok, its, reason = case.solver.solve(case.X)
        assert ok, reason
        return case
    if c["gravity"] or c["magnet"]:          # stage 1: the weight and the magnets
        case.solve_gravity()
    if c["H0"]:
        case.follow_H0([c["H0"]])
    return case


def observed_orders(history):
    """Convergence orders log(r_{k+1}/r_k) / log(r_k/r_{k-1}) of a residual history."""
    r = np.asarray(history, dtype=float)
    r = r[r > 0]
    return [np.log(r[k + 1] / r[k]) / np.log(r[k] / r[k - 1]) for k in range(1, len(r) - 1)]


@contextlib.contextmanager
def user_options(**kw):
    """PETSc options as the user would give them on the command line, removed afterwards."""
    opts = PETSc.Options()
    for k, v in kw.items():
        opts[k] = v
    try:
        yield
    finally:
        for k in kw:
            opts.delValue(k)


def assembled_taylor_orders(case, fused=False, amplitude=2e-3, eps=(2e-3, 1e-3, 5e-4)):
    """Observed orders of |R(X + ε D) - R(X) - ε J(X) D| (assembled, distributed) at a state X and
    direction D that are functions of the raw dof (the same on any number of ranks): (orders, errors)."""
    asm = case.asm
    # state and direction as functions of the raw dof: the same on any number of ranks
    raw = asm.num.raw_of_global[asm.rstart:asm.rend].astype(float)
    X = asm.create_vec()
    X.setArray(amplitude * np.sin(1.7 * raw + 0.3))
    D = asm.create_vec()
    D.setArray(np.cos(2.3 * raw))
    J = asm.create_mat()
    F0, F1, JD = asm.create_vec(), asm.create_vec(), asm.create_vec()
    if fused:
        asm.residual(X, F0, with_jacobian=True)
        J.assemble()
    else:
        asm.residual(X, F0)
        asm.jacobian(X, J)
    J.mult(D, JD)
    errs = []
    for e in eps:
        Y = X.copy()
        Y.axpy(e, D)
        asm.residual(Y, F1)
        F1.axpy(-1.0, F0)
        F1.axpy(-e, JD)
        errs.append(F1.norm())
    return [np.log2(errs[k] / errs[k + 1]) for k in range(len(errs) - 1)], errs


def driver_tip_mm(c, H0):
    """(tip u_x, tip u_z) mm of ``c`` at ``H0`` solved alone by the solve driver (gravity, then H0 by
    continuation, as ``python -m maepetsc solve``) on this rank: the reference of a study's row."""
    from maepetsc.solve import driver

    sol = driver.solve(c.replace(H0=H0), PETSc, comm=PETSc.COMM_SELF)
    sol.case.destroy()
    return [float(sol.result.tip_ux_mm), float(sol.result.tip_uz_mm)]
