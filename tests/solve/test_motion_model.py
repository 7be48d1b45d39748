"""motion_model = 'neo-hookean': the extension air follows the curled beam to 200 kA/m where the
linear mesh motion folds; the tip at moderate fields does not depend on the mesh motion."""
import pytest

from maepetsc.solve import quantities
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.problem import Cantilever
from tests.solve.helpers import PETSc, assembled_taylor_orders, cfg, solved_case
from tests.helpers import assert_partitioned

# sample 4 fitted on a coarse mesh, model.md's box (docs/saturation.md: the same stop at 1 mm)
BASE = dict(sample=4, params="fitted", h_beam=2.5, box=[60.0, 60.0, 90.0], path_h_beam=0.0)


def test_linear_motion_folds_neo_hookean_reaches_200_kA_per_m():
    """Measured on this mesh: the linear mesh motion stops at 94.6 kA/m (air cells between the
    curled beam and the holder fold), the neo-Hookean one reaches 200 kA/m with min J2 0.18 in
    the air; at 40 kA/m the two tips agree to 1.5e-4 (measured 5.0e-5: the air's discretisation)."""
    with pytest.raises(ContinuationError) as e:
        solved_case(cfg(**BASE, H0=200e3))
    assert 60e3 < e.value.last_t < 120e3, e.value.last_t
    nh = solved_case(cfg(**BASE, H0=200e3, motion_model="neo-hookean"))
    s = quantities.state_summary(nh, nh.X)
    assert s.tip_uz_mm > 45.0 and s.min_J2 > 0.1, (s.tip_uz_mm, s.min_J2)
    tips = [quantities.state_summary(k, k.X).tip_uz_mm
            for k in (solved_case(cfg(**BASE, H0=40e3, motion_model=m), mesh=nh.mesh) for m in ("linear", "neo-hookean"))]
    assert abs(tips[1] / tips[0] - 1) < 1.5e-4, tips


@pytest.mark.slow   # 4 s: the full suite runs it on 1 and 2 ranks (docs/testing.md, Tiers)
@pytest.mark.mpi
def test_neo_hookean_motion_one_and_two_ranks_agree(comm):
    """P1 and P2 displacement at 120 kA/m (beyond the linear motion's reach on this mesh)."""
    for u_degree in (1, 2):
        c = cfg(**BASE, H0=120e3, motion_model="neo-hookean", u_degree=u_degree)
        world = solved_case(c)
        assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
        self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
        a = quantities.state_summary(world, world.X).as_dict()
        b = quantities.state_summary(self_, self_.X).as_dict()
        for k in ("tip_ux_mm", "tip_uz_mm"):
            assert abs(a[k] / b[k] - 1) < 1e-8, (u_degree, k, a[k], b[k], comm.size)
        world.destroy()
        self_.destroy()


@pytest.mark.mpi
@pytest.mark.parametrize("u_degree", [1, 2])
def test_assembled_jacobian_with_neo_hookean_motion_and_saturation(u_degree, comm):
    """Extension air with the neo-Hookean motion rows and the Froehlich cells at 150 kA/m: the
    assembled Jacobian is the derivative of the residual (order 2) at a strongly deformed state,
    on 1 and 2 ranks (state and direction functions of the raw dof)."""
    c = cfg(sample=4, params="fitted", h_beam=2.5, box=[10.0, 10.0, 10.0], motion_model="neo-hookean",
            ms_law="froehlich", u_degree=u_degree)
    case = Cantilever(c, PETSc)
    case.set_load(1.0, 150e3)
    orders, errs = assembled_taylor_orders(case, amplitude=0.02 / u_degree ** 2,      # every cell admissible (else NaN)
                                           eps=(5e-4, 2.5e-4, 1.25e-4))
    assert min(orders) > 1.9, (orders, errs)
