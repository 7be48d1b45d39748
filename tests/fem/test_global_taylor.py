"""Taylor test of the assembled (distributed) residual and Jacobian, 1 and 2 ranks.

The kernels are Taylor-tested per element; this checks what assembly adds: row selection
(energy vs mesh-motion rows), the motion-row scaling, ghost gathering, the shared CSR
storage and the fused residual+Jacobian path.
"""
import numpy as np
import pytest

from maepetsc.solve.problem import Cantilever
from tests.helpers import assert_partitioned
from tests.solve.helpers import PETSc, assembled_taylor_orders as _orders, cfg


@pytest.mark.mpi
@pytest.mark.parametrize("air, p, u_degree, fused", [
    ("extension", 1.0, 1, False), ("extension", 2.0, 1, True), ("paper", 1.0, 1, False),
    ("extension", 1.0, 2, True), ("paper", 1.0, 2, False),
])
def test_assembled_jacobian_is_the_derivative_of_the_residual(air, p, u_degree, fused, comm):
    c = cfg(sample=4, params="fitted", h_beam=2.5, box=[10.0, 10.0, 10.0], air=air, motion_exponent=p,
            u_degree=u_degree)
    case = Cantilever(c, PETSc)
    assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
    case.set_load(1.0, -30e3)
    orders, errs = _orders(case, fused)
    assert min(orders) > 1.9, (orders, errs)


@pytest.mark.mpi
@pytest.mark.parametrize("u_degree", [1, 2])
def test_programmed_layered_jacobian_is_the_derivative_of_the_residual(u_degree, comm):
    """Per-cell parameter rows: two remanence segments at angles, a softer bottom layer, a field
    at 30 degrees, on a 40 x 4 mm beam."""
    c = cfg(sample=4, params="fitted", h_beam=2.0, box=[10.0, 10.0, 10.0], u_degree=u_degree, length=40.0,
            thickness=4.0, H0_angle=30.0,
            remanence=[{"x_mm": [0.0, 18.0], "angle_deg": 60.0}, {"x_mm": [18.0, 40.0], "angle_deg": 200.0,
                                                                 "Mr": 20e3}],
            region=[{"z_mm": [-2.0, 0.0], "G": 5e5, "chi0": 0.5, "rho": 1200.0}])
    case = Cantilever(c, PETSc)
    assert case.rows.n_rows >= 4
    case.set_load(1.0, -30e3)
    orders, errs = _orders(case, False)
    assert min(orders) > 1.9, (orders, errs)


@pytest.mark.mpi
@pytest.mark.parametrize("air, u_degree", [("extension", 1), ("extension", 2), ("paper", 1)])
def test_jacobian_with_magnets_is_the_derivative_of_the_residual(air, u_degree, comm):
    """Two magnets (one remanent, one soft) in the air: their cells' rows, fixed nodes and the mesh
    motion around them."""
    c = cfg(sample=4, params="fitted", h_beam=2.5, box=[15.0, 15.0, 15.0], air=air, u_degree=u_degree,
            magnet=[{"center_mm": [55.0, -6.0], "size_mm": [6.0, 4.0], "Mr_A_per_m": 2e5, "angle_deg": 70.0},
                    {"center_mm": [30.0, 7.0], "size_mm": [8.0, 3.0], "chi0": 2.0}])
    case = Cantilever(c, PETSc)
    assert case.rows.n_rows == 1 and case.asm.params is not None
    assert set(np.unique(case.cell_row)) == {0, 1, 2}
    case.set_load(1.0, -30e3)
    assert case.asm.params.shape[0] == 3
    orders, errs = _orders(case, False)
    assert min(orders) > 1.9, (orders, errs)
