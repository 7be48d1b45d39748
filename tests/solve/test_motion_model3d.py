"""motion_model = 'neo-hookean' in 3D (kernels.motion_tet through the assembler): the assembled
Jacobian is the residual's derivative, and at a moderate field the tip does not depend on the
mesh motion beyond the air's discretisation."""
import numpy as np
import pytest
from petsc4py import PETSc

from maepetsc.model import config as cfgmod
from maepetsc.solve import quantities
from maepetsc.solve.problem import Cantilever

# the small 3D case of tests/solve/test_solve3d.py
SMALL = {"dim": 3, "h_beam": 2.5, "box": [20.0, 20.0, 30.0], "h_far": 10.0}


def _case(**kw):
    return Cantilever(cfgmod.validate({**SMALL, **kw}), PETSc)


@pytest.mark.parametrize("u_degree", [1, 2])
def test_taylor_of_the_assembled_3d_cantilever_with_neo_hookean_motion(u_degree):
    """||R(X + t dX) - R(X) - t J dX|| is O(t^2) at a random state (every cell admissible) in an
    oblique field with gravity; the motion rows' Jacobian off by 1 % is first order (negative
    control); the residual minus the linear motion's is quadratic in the state (the hook took the
    new rows)."""
    c = _case(u_degree=u_degree, motion_model="neo-hookean", H0_angle=60.0)
    c.set_load(1.0, 30e3)
    rng = np.random.default_rng(7 + c.comm.rank)
    X, dX = c.X.duplicate(), c.X.duplicate()
    X.setArray(rng.normal(size=c.asm.n_own) * 2e-3)
    dX.setArray(rng.normal(size=c.asm.n_own))
    F, G, Ad = (c.X.duplicate() for _ in range(3))
    A = c.asm.create_mat()
    assert c.asm.residual(X, F) == 0
    c.asm.jacobian(X, A)
    A.mult(dX, Ad)
    rem, wrong = [], []
    for t in (1e-4, 5e-5):
        Y = X.copy()
        Y.axpy(t, dX)
        assert c.asm.residual(Y, G) == 0
        G.axpy(-1.0, F)
        G.axpy(-t, Ad)
        rem.append(G.norm())
        G.axpy(-1e-2 * t, Ad)
        wrong.append(G.norm())
    assert rem[0] / rem[1] == pytest.approx(4.0, rel=0.05), rem
    assert wrong[0] / wrong[1] < 2.2, wrong
    # the hook: the rows differ from the linear motion's by O(|grad u|^2) (zero if the
    # assembler had kept the linear rows)
    lin = _case(u_degree=u_degree, H0_angle=60.0)
    lin.set_load(1.0, 30e3)
    diff = []
    for s in (0.25, 0.5):
        Y = X.copy()
        Y.scale(s)
        c.asm.residual(Y, F)
        lin.asm.residual(Y, G)
        G.axpy(-1.0, F)
        diff.append(G.norm())
    assert diff[0] > 0 and diff[1] / diff[0] == pytest.approx(4.0, rel=0.05), diff
    A.destroy()
    c.destroy()
    lin.destroy()


@pytest.mark.slow
def test_tip_does_not_depend_on_the_motion_at_moderate_field():
    """Sample 4 fitted, 20 kA/m, P2 displacement on the small mesh: the tips of the two mesh motions
    agree to 1e-3 relative (the air's discretisation on this coarse mesh; measured 2.1e-4)."""
    tips = []
    for m in ("linear", "neo-hookean"):
        c = _case(u_degree=2, motion_model=m, H0=20e3, gravity_steps=1)
        c.solve_gravity()
        c.follow_H0([20e3])
        s = quantities.state_summary(c, c.X)
        tips.append(s.tip_uz_mm)
        c.destroy()
    assert abs(tips[1] / tips[0] - 1) < 1e-3, tips
