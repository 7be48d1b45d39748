"""The ideal-magnet field model (``field_model = "applied"``, docs/field-model.md): psi = 0, H = H0;
the hard-magnetic elastica as its reference (the benchmark of Zhao et al. 2019: L = 17.2 mm,
t = 0.84 mm, G = 303 kPa, Mr = 114 kA/m along the axis, the field across the beam)."""
import math

import numpy as np
import pytest

from maepetsc.model import config
from maepetsc.model.beam import plane_stress_E
from maepetsc.model.elastica import MU0, elastica_tip, elastica_tips
from maepetsc.solve import quantities
from maepetsc.solve.problem import Cantilever
from tests.helpers import assert_partitioned
from tests.solve.helpers import PETSc, assembled_taylor_orders, solved_case

ZHAO = dict(G=303e3, Mr=114e3, chi0=0.0, rho=1000.0, gravity=False, length=17.2, thickness=0.84,
            field_model="applied", u_degree=2, h_beam=0.42)


def test_elastica_limits():
    """Small load: theta_L = c L^2 / (2 EI), z_L = c L^3 / (3 EI); a large load turns the tip
    towards the field (theta_L -> phi) and keeps the length (x^2 + z^2 <= L^2)."""
    L, EI, c = 0.02, 1e-4, 1e-6
    t = elastica_tip(L, EI, c, 90.0)
    assert t.theta_rad == pytest.approx(c * L ** 2 / (2 * EI), rel=1e-6)
    assert t.uz_m == pytest.approx(c * L ** 3 / (3 * EI), rel=1e-5)
    big = elastica_tip(L, EI, 100 * EI / L ** 2, 60.0)
    assert math.radians(59.9) < big.theta_rad < math.radians(60.0)
    assert (L + big.ux_m) ** 2 + big.uz_m ** 2 < L ** 2
    # the first integral EI theta'^2 / 2 = c (cos(phi - theta_L) - cos(phi - theta)) gives the length
    # as a quadrature, L = int_0^theta_L dtheta / theta' (theta = theta_L - t^2): independent of the shooting
    mid = elastica_tip(L, EI, 5 * EI / L ** 2, 90.0)
    k, phi, thL = 5 / L ** 2, math.pi / 2, mid.theta_rad
    t, w = np.polynomial.legendre.leggauss(200)
    t, w = 0.5 * math.sqrt(thL) * (t + 1), 0.5 * math.sqrt(thL) * w
    length = np.sum(w * 2 * t / np.sqrt(2 * k * (np.cos(phi - thL) - np.cos(phi - thL + t ** 2))))
    assert length == pytest.approx(L, rel=1e-6)
    with pytest.raises(ValueError, match="too large"):
        elastica_tip(L, EI, 1e4 * EI / L ** 2, 90.0)
    with pytest.raises(ValueError, match="phi_deg"):
        elastica_tip(L, EI, c, 0.0)


def test_applied_model_fixes_psi_and_turns_the_motion_large():
    c = config.validate(dict(ZHAO, H0=2000.0))
    assert c.motion_model == "neo-hookean"
    assert config.validate(dict(ZHAO, H0=2000.0, motion_model="linear")).motion_model == "linear"
    case = Cantilever(c, PETSc)
    s = case.spaces
    assert s.fixed[s.n_u:].all() and not s.fixed[:s.n_u].all()
    default = Cantilever(config.validate(dict(ZHAO, field_model="full", H0=2000.0)), PETSc)
    assert not default.spaces.fixed[default.spaces.n_u:].all()
    # the field model fixes dofs: a study's case of the other model on the same mesh needs its own case
    full = config.validate(dict(ZHAO, field_model="full", motion_model="neo-hookean", H0=2000.0))
    assert not case.can_retarget(full) and not Cantilever(full, PETSc).can_retarget(c)
    assert case.can_retarget(config.validate(dict(ZHAO, H0=2000.0, G=400e3)))


@pytest.mark.mpi
def test_vacuum_terms_cancel_and_the_jacobian_is_exact(comm):
    """No remanence, no filler: the beam's -mu0/2 J2 |H0|^2 is cancelled by the air's (their
    current areas add up to the fixed outer boundary's), so a 40 kA/m field moves nothing (a
    beam without the air's term would swell by ~ mu0 H0^2 / (2 K), 4e-4 mm at the tip); with
    remanence the assembled Jacobian is the residual's derivative (psi rows fixed)."""
    case = solved_case(config.validate(dict(ZHAO, Mr=0.0, H0=40e3, h_beam=0.84)))
    assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
    s = quantities.state_summary(case, case.X)
    assert abs(s.tip_ux_mm) < 1e-9 and abs(s.tip_uz_mm) < 1e-9, s
    case = Cantilever(config.validate(dict(ZHAO, H0=10e3, h_beam=0.84)), PETSc)
    case.set_load(1.0, 10e3)
    orders, errs = assembled_taylor_orders(case, False)
    assert min(orders) > 1.9, (orders, errs)


@pytest.mark.slow
def test_zhao_cantilever_follows_the_hard_magnetic_elastica():
    """The 2D plane-stress beam (P2, 2 cells through the thickness) against the elastica of the
    same E, A = t, EI = E t^3 / 12, at 2.5 / 12.6 / 50.3 mT (tip angles 38, 79, 89 degrees);
    measured |tip - elastica| / L = 0.10 %, 0.08 %, 0.22 % (docs/field-model.md)."""
    H0 = [2000.0, 10000.0, 40000.0]
    ref = elastica_tips(0.0172, 0.00084, plane_stress_E(303e3, 150.0), 114e3, H0)
    for h, r in zip(H0, ref):
        case = solved_case(config.validate(dict(ZHAO, H0=h)))
        s = quantities.state_summary(case, case.X)
        err = math.hypot(s.tip_ux_mm - 1e3 * r.ux_m, s.tip_uz_mm - 1e3 * r.uz_m) / 17.2
        assert err < 5e-3, (h, s.tip_ux_mm, s.tip_uz_mm, r)
    assert MU0 * 114e3 * 40e3 == pytest.approx(5.73e3, rel=1e-3)     # mu0 Mr H0 (Pa) at 50 mT
