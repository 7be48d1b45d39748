"""The continuation's tangent dX/dt = -J^-1 dR/dt with the factor in hand: dR/dt exact, the
predicted state's residual second order in the load step; the predictors reach the same state."""
import numpy as np
import pytest

from maepetsc.solve.continuation import PREDICTORS
from maepetsc.solve.problem import Cantilever
from maepetsc.solve.tangent import tangent
from tests.solve.helpers import PETSc, cfg, solved_case, tip_uz_mm

C = dict(sample=4, params="fitted", H0=-10e3, h_beam=1.0)


def residual_norm(case, X):
    F = X.duplicate()
    case.asm.residual(X, F)
    n = F.norm()
    F.destroy()
    return n


@pytest.mark.mpi
@pytest.mark.parametrize("load", ["H0", "gravity"])
def test_tangent_predicts_to_second_order(load, comm):
    """||R(X + s dX/dt, t + s)|| falls 4x when s halves; the zero predictor (negative control)
    2x. dR/dt by central differences over h = 1 and h = 5000 A/m (0.5 in gravity) agree to
    round-off: R is quadratic in H0 and affine in the gravity factor."""
    c = cfg(**C)
    case = solved_case(c)
    try:
        g, H0 = case.gravity_factor, case.H0
        if load == "H0":
            set_load, t, scale, hs = (lambda h: case.set_load(g, h)), H0, 1e3, (1.0, 5e3)
        else:
            set_load, t, scale, hs = (lambda f: case.set_load(f, H0)), g, 0.05, (1e-4, 0.5)
        V = [case.X.duplicate() for _ in hs]
        assert all(tangent(case.solver, case.X, set_load, t, h, v) for h, v in zip(hs, V))
        d = V[0].copy()
        d.axpy(-1.0, V[1])
        assert d.norm() < 1e-8 * V[0].norm(), (d.norm(), V[0].norm())
        X = case.X.duplicate()
        ratios = {}
        for name, v in (("tangent", V[0]), ("none", None)):
            r = []
            for s in (scale, scale / 2, scale / 4):
                case.X.copy(X)
                if v is not None:
                    X.axpy(s, v)
                set_load(t + s)
                r.append(residual_norm(case, X))
            set_load(t)
            ratios[name] = (r[0] / r[1], r[1] / r[2])
        assert all(3.5 < q < 4.5 for q in ratios["tangent"]), ratios
        assert all(1.7 < q < 2.3 for q in ratios["none"]), ratios
        for v in (*V, X, d):
            v.destroy()
    finally:
        case.destroy()


@pytest.mark.mpi
def test_no_tangent_without_a_converged_factor(comm):
    case = Cantilever(cfg(**C), PETSc)
    try:
        V = case.X.duplicate()
        assert not tangent(case.solver, case.X, lambda f: case.set_load(f, 0.0), 0.0, 0.1, V)
        case.solve_gravity()
        Y = case.X.copy()
        Y.scale(0.5)                                   # not the converged state
        assert not tangent(case.solver, Y, lambda f: case.set_load(f, 0.0), 1.0, 0.1, V)
        assert tangent(case.solver, case.X, lambda f: case.set_load(f, 0.0), 1.0, 0.1, V)
        V.destroy()
        Y.destroy()
    finally:
        case.destroy()


@pytest.mark.mpi
@pytest.mark.parametrize("predictor", PREDICTORS)
def test_every_predictor_reaches_the_same_state(predictor, comm):
    """The same tip to the solver's tolerance (-snes_rtol 1e-10 on the residual; measured
    differences ~1e-9 mm); the tangent predictors need no more Newton iterations than secant."""
    c = cfg(**C)
    tips, its = {}, {}
    for p in ("secant", predictor):
        case = Cantilever(c, PETSc)
        case.solver.predictor = p
        try:
            i1 = case.solve_gravity()[1]
            _, (_, i2, _) = case.follow_H0([c["H0"]])
            tips[p], its[p] = tip_uz_mm(case), i1 + i2
        finally:
            case.destroy()
    assert abs(tips[predictor] - tips["secant"]) < 1e-6, tips
    if predictor in ("tangent", "quadratic"):
        assert its[predictor] <= its["secant"], its
    assert np.isfinite(tips[predictor])
