"""--ms-law froehlich/langevin: a rigid disc of saturating material in a uniform field (exact far
field), and the cantilever with the laws."""
import numpy as np
import pytest

from kernels.saturation import FROEHLICH, LANGEVIN, magnetisation
from maepetsc.fem import kelvin
from maepetsc.fem import generate2d, mesh as meshmod
from maepetsc.solve import quantities
from tests.helpers import one_line, run_cli, serial_only
from tests.solve.helpers import PETSc, cfg, solved_case
from tests.helpers import assert_partitioned

R0 = 0.01
CHI0 = 3.27
MS = 0.3 * 1.71e6       # sample 4's phi_MS x iron, A/m


@pytest.fixture(scope="module")
def disc():
    return kelvin.kelvin_mesh(generate2d.disc_mesh(R=R0, outer_radius=2 * R0, h_disc=R0 / 8, h_far=R0 / 5))


def H_inside(law, H0):
    """Root of H + M(H)/2 = H0 (circular cylinder, demagnetising factor 1/2), by bisection (A/m)."""
    lo, hi = 0.0, H0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid + 0.5 * MS * magnetisation(law, CHI0, 1.0, mid / MS) > H0:   # M is homogeneous of degree 1 in (h, Ms)
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@pytest.mark.mpi
@pytest.mark.parametrize("u_degree", [1, 2])
@pytest.mark.parametrize("law", ["froehlich", "langevin"])
def test_rigid_saturating_disc(disc, law, u_degree, comm):
    """Interior field within 0.5 % of the root of H + M(H)/2 = H0 for H0 = 10 ... 500 kA/m (measured
    2.9e-5 ... 5.3e-5, P1 and P2 displacement cells alike); the linear law's 2 H0 / (2 + chi0) is
    24-42 % (Froehlich) and 8-35 % (Langevin) off at 200-500 kA/m."""
    code = {"froehlich": FROEHLICH, "langevin": LANGEVIN}[law]
    for H0 in (10e3, 50e3, 200e3, 500e3):
        c = cfg(rigid=True, Mr=0.0, chi0=CHI0, H0=H0, gravity=False, far_field="kelvin", ms_law=law, Ms=MS,
                u_degree=u_degree)
        case = solved_case(c, mesh=disc)
        means = quantities.body_means(case, quantities.gather_raw(case, case.X))
        Hx, Hz = means["H_mean_body_A_per_m"]
        ex = H_inside(code, H0)
        assert abs(Hz - ex) < 5e-3 * ex and abs(Hx) < 1e-3 * H0, (H0, Hz, ex)
        # B = mu0 (H + M(H)) inside, and by the demagnetisation H + M/2 = H0: B = mu0 (2 H0 - H)
        assert means["B_mean_body_T"][1] == pytest.approx(4e-7 * np.pi * (2 * H0 - ex), rel=5e-3)
        lin = 2 * H0 / (2 + CHI0)
        if H0 >= 500e3:
            assert abs(lin - ex) > 0.1 * ex          # the test can tell the laws apart


@pytest.mark.parametrize("u_degree", [1, 2])
@pytest.mark.parametrize("law", ["froehlich", "langevin"])
def test_assembled_residual_and_jacobian_are_exact(law, u_degree):
    """With the saturation cells in the assembly (P1 or P2 displacement): residual = gradient of the
    energy and Jacobian = gradient of the residual (Taylor remainders of order 2) at a deformed,
    magnetised state."""
    from tests.kernels.helpers import taylor_orders

    # the paper air model: every row is an energy gradient (the extension model's motion rows are not)
    c = cfg(ms_law=law, h_beam=2.5, box=[20.0, 20.0, 30.0], H0=150e3, air="paper", u_degree=u_degree)
    case = solved_case(cfg(h_beam=2.5, box=[20.0, 20.0, 30.0], H0=0.0, gravity=False))   # its mesh only
    from maepetsc.solve.problem import Cantilever

    k = Cantilever(c, case.PETSc, mesh=case.mesh)
    k.set_load(1.0, 150e3)
    asm = k.asm
    rng = np.random.default_rng(3)
    X = asm.create_vec()
    X.setArray(0.02 / u_degree ** 2 * rng.standard_normal(asm.n_own))     # every cell admissible
    D = asm.create_vec()
    D.setArray(rng.standard_normal(asm.n_own))
    J = asm.create_mat()
    F = asm.create_vec()
    asm.residual(X, F)
    asm.jacobian(X, J)
    e0, r0 = asm.energy(X), F.copy()
    JD = asm.create_vec()
    J.mult(D, JD)
    Y, FY = asm.create_vec(), asm.create_vec()

    def rem_e(_, eps):
        X.copy(Y)
        Y.axpy(eps, D)
        return abs(asm.energy(Y) - e0 - eps * r0.dot(D))

    def rem_r(_, eps):
        X.copy(Y)
        Y.axpy(eps, D)
        asm.residual(Y, FY)
        FY.axpy(-1.0, r0)
        FY.axpy(-eps, JD)
        return FY.norm()

    for rem in (rem_e, rem_r):
        o, r = taylor_orders(rem, None, None, eps0=1e-3)
        assert min(o[-3:]) > 1.9, (o, r)        # the first halving is pre-asymptotic


@pytest.mark.mpi
def test_p2_saturating_cantilever_one_and_two_ranks_agree(comm):
    """Sample 4 (fitted), Froehlich, P2 displacement at 50 kA/m: the tip on all ranks and on one
    agree to 1e-8; the law lowers the tip below the linear law's (same mesh)."""
    base = dict(sample=4, params="fitted", h_beam=2.5, box=[30.0, 30.0, 45.0], H0=50e3, u_degree=2,
                path_h_beam=0.0)
    world = solved_case(cfg(**base, ms_law="froehlich"))
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(cfg(**base, ms_law="froehlich"), comm=PETSc.COMM_SELF, mesh=world.mesh)
    a = quantities.state_summary(world, world.X).as_dict()
    b = quantities.state_summary(self_, self_.X).as_dict()
    for k in ("tip_ux_mm", "tip_uz_mm", "energy_J_per_m"):
        assert abs(a[k] / b[k] - 1) < 1e-8, (k, a[k], b[k], comm.size)
    lin = solved_case(cfg(**base), comm=PETSc.COMM_SELF, mesh=world.mesh)
    t_lin = quantities.state_summary(lin, lin.X).tip_uz_mm
    assert a["tip_uz_mm"] < 0.97 * t_lin, (a["tip_uz_mm"], t_lin)
    for k in (world, self_, lin):
        k.destroy()


@serial_only
def test_langevin_cantilever_from_the_command_line_with_the_default_Ms(tmp_path):
    """``solve --ms-law langevin`` without --Ms: sample 4's Ms = phi_MS x 1.71 MA/m = 0.513 MA/m (the
    JSON's params), the same tip as the API with that Ms given (1e-10) and not the tip of another Ms
    (2 Ms: measured 0.19 % apart, asserted 0.1 %); at 50 kA/m (chi0 H0 / Ms = 0.32) the law lowers the
    tip below the linear law's, less than Froehlich's (measured -0.25 % and -4.4 %); at 2 kA/m, far
    below saturation, it is the linear law's (measured 3.4e-6, asserted 1e-4)."""
    import json

    import maepetsc

    base = dict(sample=4, params="fitted", h_beam=2.5, box=[30.0, 30.0, 45.0], path_h_beam=0.0)
    p, _ = run_cli(["solve", "--sample", "4", "--params", "fitted", "--h-beam", "2.5", "--box", "30", "30", "45",
                    "--path-h-beam", "0", "--H0", "50000", "--ms-law", "langevin", "--json", str(tmp_path / "r.json")])
    assert p.returncode == 0, p.stderr
    res = json.load(open(tmp_path / "r.json"))
    assert res["params"]["ms_law"] == "langevin"
    assert res["params"]["Ms_A_per_m"] == pytest.approx(0.3 * 1.71e6, rel=1e-12)
    tip = {law: maepetsc.solve_case(H0=50e3, ms_law=law, Ms=MS, **base).tip_uz_mm
           for law in ("linear", "langevin", "froehlich")}
    assert res["tip_uz_mm"] == pytest.approx(tip["langevin"], rel=1e-10), (res["tip_uz_mm"], tip)
    other = maepetsc.solve_case(H0=50e3, ms_law="langevin", Ms=2 * MS, **base).tip_uz_mm
    assert abs(other / tip["langevin"] - 1) > 1e-3, (other, tip)
    print("tips at 50 kA/m", tip, "2 Ms", other)
    assert tip["linear"] > tip["langevin"] > tip["froehlich"], tip
    small = {law: maepetsc.solve_case(H0=2e3, ms_law=law, **base).tip_uz_mm for law in ("linear", "langevin")}
    print("tips at 2 kA/m", small, small["langevin"] / small["linear"] - 1)
    assert abs(small["langevin"] / small["linear"] - 1) < 1e-4, small


def test_bad_saturation_input():
    for args, msg in ((["--Ms", "-1"], "Ms = -1"), (["--ms-law", "froehlich", "--sample", "1"], "soft filler"),
                      (["--motion-model", "elastic"], "motion_model = 'elastic'")):
        p, _ = run_cli(["solve", *args])
        assert p.returncode == 2 and msg in one_line(p.stderr), p.stderr
