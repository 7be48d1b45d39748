"""Physics options in 3D through the 2D code paths (issue #37 item 6): programmed remanence
([[remanence]] segments, a remanence function), material regions ([[region]] boxes: mesh
planes of the generated tetrahedral mesh) and the saturating soft-magnetic laws (ms_law).
Taylor tests of the assembled 3D residual/Jacobian with each option, and physical checks
against the 2D model or the option's own limit."""
import numpy as np
import pytest
from petsc4py import PETSc

from maepetsc.model import config as cfgmod
from maepetsc.solve import loadpath, quantities
from maepetsc.solve.problem import Cantilever
from tests.solve.helpers import assembled_taylor_orders

# a coarse 3D case (P1 u: fast Taylor tests)
COARSE = {"dim": 3, "length": 20.0, "thickness": 4.0, "width": 6.0, "corner_radius": 0.0, "h_beam": 2.0,
          "box": [8.0, 8.0, 8.0], "h_far": 6.0, "u_degree": 1, "sample": 4, "params": "fitted", "H0_angle": 30.0}
SEGMENTS = [{"x_mm": [0.0, 9.0], "angle_deg": 60.0}, {"x_mm": [9.0, 20.0], "angle_deg": 200.0, "Mr": 20e3}]
LAYER = [{"z_mm": [-2.0, 0.0], "x_mm": [4.0, 20.0], "G": 5e5, "chi0": 0.5, "rho": 1200.0}]


def _case(**kw):
    return Cantilever(cfgmod.validate({**COARSE, **kw}), PETSc)


@pytest.mark.parametrize("u_degree, air", [(1, "extension"), (2, "extension"), (1, "paper")])
def test_taylor_3d_with_segments_and_a_region(u_degree, air):
    """Two remanence segments at angles and a softer, permeable bottom layer: per-cell rows of the
    3D kernels; the assembled Jacobian is the derivative of the residual (order 2)."""
    c = _case(u_degree=u_degree, air=air, remanence=SEGMENTS, region=LAYER)
    assert c.rows.n_rows >= 4
    x_mm = c.mesh.points[c.mesh.cells].mean(axis=1)[:, 0] * 1e3
    beam = c.mesh.region == 0
    assert {tuple(np.unique(c.cell_row[beam & (x_mm < 9.0)]))} != {tuple(np.unique(c.cell_row[beam & (x_mm > 9.0)]))}
    c.set_load(1.0, -30e3)
    orders, errs = assembled_taylor_orders(c)
    assert min(orders) > 1.9, (orders, errs)
    c.destroy()
