"""A magnetised, non-susceptible beam (chi0 = 0, no gravity) against beam theory: the remanence couple.

With chi0 = 0 the field acts on the beam only through the remanence term of model.md's energy,
-mu0 (R Mr0) . H: per unit reference length (and unit width) the beam of thickness a stores
-m sin(theta), m = mu0 Mr H0 a, theta the section's rotation; the self-field of the remanence does
not depend on the sign of H0. Stationarity of int EI/2 theta'^2 - m sin(theta) ds gives the
elastica EI theta'' = -m cos(theta), theta(0) = 0, theta'(L) = 0: a distributed couple
m cos(theta) per length, no force resultant anywhere (so no shear deflection). Since
int m sin(theta) ds = m z_tip, it is the elastica of a dead vertical tip force m; for small theta
(theta = w') w_tip = m L^3 / (3 EI), EI = E a^3 / 12, E = 9 kappa G / (3 kappa + 1) the small-strain
modulus of the condensed plane-stress law (as in beam_formula_mm).
"""
import numpy as np

from maepetsc.model.config import material
from maepetsc.model.materials import MU0
from maepetsc.solve import quantities
from tests.solve.helpers import A, L, cfg, solved_case

# model.md's reference box: the remanence's self-field depends on the box (measured, sample 1,
# +-1 kA/m: +0.55% on the linear tip in the box 20 20 30, +0.07% here, nil at Mr/10)
BOX = [60.0, 60.0, 90.0]


def beam_case(H0, h_beam, **kw):
    return cfg(sample=1, chi0=0.0, gravity=False, H0=H0, h_beam=h_beam, u_degree=2, box=BOX, **kw)


def couple_per_length(c, H0):
    """(m = mu0 Mr H0 a in N/m per unit width, EI = E a^3 / 12 in N m per unit width)."""
    mat = material(c)
    E = 9 * mat["kappa"] * mat["G"] / (3 * mat["kappa"] + 1)
    return MU0 * mat["Mr"] * H0 * A, E * A ** 3 / 12


def _shoot(q, slope, n):
    """RK4 of theta'' = -q cos(theta) on s in [0, 1] from theta = 0, theta' = slope:
    (theta'(1), z(1), x(1)) with x' = cos(theta), z' = sin(theta)."""
    def f(y):
        return np.array([y[1], -q * np.cos(y[0]), np.sin(y[0]), np.cos(y[0])])

    h = 1.0 / n
    y = np.array([0.0, slope, 0.0, 0.0])
    for _ in range(n):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y[1], y[2], y[3]


def elastica_tip(q, n=400):
    """(z_tip / L, x_tip / L - 1) of the elastica theta'' = -q cos(theta), theta(0) = 0, theta'(1) = 0,
    by shooting on theta'(0) in [0, q] (bisection: theta'(1) grows with theta'(0)); RK4 with n = 400
    steps agrees with n = 1600 to 1e-13."""
    lo, hi = 0.0, q
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _shoot(q, mid, n)[0] < 0:
            lo = mid
        else:
            hi = mid
    _, z, x = _shoot(q, 0.5 * (lo + hi), n)
    return z, x - 1.0


def test_small_field_tip_matches_the_cantilever_under_a_distributed_couple():
    """+-1 kA/m, sample 1 (Mr = 21 kA/m), P2 at h_beam 1.25 mm: the odd part of the tip,
    (w(+H0) - w(-H0)) / 2, against m L^3 / (3 EI) = 0.6954 mm. Measured -0.054% (2.5 mm: -0.04%,
    the mesh error is below 2e-4); with Mr / 10 at 10 kA/m (the same couple, no self-field)
    -0.12% in any box, the elastica's own -0.014% at this q included. Asserted: 0.15%.
    P1 at the same mesh is 12% too stiff."""
    H0 = 1e3
    tips = {}
    for sign in (1, -1):
        c = beam_case(sign * H0, 1.25)
        case = solved_case(c)
        tips[sign] = quantities.state_summary(case, case.X).tip_uz_mm
        case.destroy()
    m, EI = couple_per_length(c, H0)
    ref_mm = 1e3 * m * L ** 3 / (3 * EI)
    assert tips[1] > 0 > tips[-1]                 # remanence along +x, H0 up: the couple lifts the tip
    w = 0.5 * (tips[1] - tips[-1])
    assert abs(w / ref_mm - 1) < 1.5e-3, (w, ref_mm, tips)


def test_large_field_tip_matches_the_elastica():
    """40 kA/m, sample 1: q = 12 mu0 Mr H0 L^2 / (E a^2) = 1.39, the tip 16% below the linear
    formula. P2 at h_beam 2.5 and 1.25 mm, Richardson with order 2 (observed 1.9 from 2.5 / 1.25 /
    0.625 mm: u_z 23.360 / 23.403 / 23.414 mm), against the elastica's 23.377 mm: measured
    +0.17% in u_z and -0.19% in u_x (-5.770 against -5.781 mm). Asserted: 0.5% for both."""
    H0 = 40e3
    tips = []
    for h in (2.5, 1.25):
        c = beam_case(H0, h, dH0=10e3, dH0_max=20e3)
        case = solved_case(c)
        s = quantities.state_summary(case, case.X)
        tips.append(np.array([s.tip_ux_mm, s.tip_uz_mm]))
        assert s.min_J2 > 0.3
        case.destroy()
    ux, uz = tips[1] + (tips[1] - tips[0]) / 3
    m, EI = couple_per_length(c, H0)
    q = m * L ** 2 / EI
    assert 1.3 < q < 1.5
    z, dx = elastica_tip(q)
    ref_uz, ref_ux = 1e3 * L * z, 1e3 * L * dx
    assert abs(uz / ref_uz - 1) < 5e-3, (uz, ref_uz, tips)
    assert abs(ux / ref_ux - 1) < 5e-3, (ux, ref_ux, tips)
    assert uz < 0.9 * 1e3 * q * L / 3             # far from the linear formula
