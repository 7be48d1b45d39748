"""A hard-magnetic beam in a field along its remanence: the linearised problem is a cantilever
under a dead axial tip load P = mu0 Mr a H0 (issue 17): EI w'''' - P w'' + rho a w_tt = 0,
w(0) = w'(0) = 0, EI w''(L) = 0, EI w'''(L) = P w'(L). Parallel fields stiffen, antiparallel
ones soften, f -> 0 at the buckling load pi^2 EI / (4 L^2)."""
import math

import numpy as np
import pytest

from maepetsc.model import beam
from maepetsc.model.materials import MU0
from maepetsc.solve import modes
from tests.solve.helpers import PETSc, cfg, solved_case

L, A = 0.06, 0.005
MR = 40e3


def _det(omega, EI, P, rho_a):
    """Determinant of the clamped-free conditions for w = C1 cosh(al x) + C2 sinh(al x) +
    C3 cos(be x) + C4 sin(be x), EI s^4 - P s^2 - rho a omega^2 = 0 (s = +-al, +-i be)."""
    d = math.sqrt(P * P + 4.0 * EI * rho_a * omega ** 2)
    al, be = math.sqrt((P + d) / (2 * EI)), math.sqrt((d - P) / (2 * EI))
    ch, sh, c, s = math.cosh(al * L), math.sinh(al * L), math.cos(be * L), math.sin(be * L)
    M = np.array([
        [1.0, 0.0, 1.0, 0.0],                                       # w(0)
        [0.0, al, 0.0, be],                                         # w'(0)
        [al * al * ch, al * al * sh, -be * be * c, -be * be * s],   # w''(L)
        [EI * al ** 3 * sh - P * al * sh, EI * al ** 3 * ch - P * al * ch,     # EI w'''(L) - P w'(L)
         EI * be ** 3 * s + P * be * s, -EI * be ** 3 * c - P * be * c],
    ])
    return np.linalg.det(M)


def first_frequency_Hz(EI, P, rho_a):
    """Lowest root of the determinant (bisection after a scan), Hz."""
    w_eb = 1.875104 ** 2 / L ** 2 * math.sqrt(EI / rho_a)     # the load-free value
    w = np.linspace(1e-6 * w_eb, 3.0 * w_eb, 6000)
    v = [_det(x, EI, P, rho_a) for x in w]
    k = next(i for i in range(len(w) - 1) if v[i] * v[i + 1] < 0)
    lo, hi = w[k], w[k + 1]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if _det(lo, EI, P, rho_a) * _det(mid, EI, P, rho_a) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi) / (2 * math.pi)


def test_reference_limits():
    """P = 0: the Euler-Bernoulli cantilever (1.8751^2); the frequency falls towards the buckling
    load and rises with tension."""
    EI, rho_a = 1.0, 1.0
    f0 = first_frequency_Hz(EI, 0.0, rho_a)
    assert abs(f0 * 2 * math.pi * L * L - 1.875104 ** 2) < 1e-5
    Pcr = math.pi ** 2 * EI / (4 * L * L)
    assert first_frequency_Hz(EI, -0.95 * Pcr, rho_a) < 0.3 * f0 < f0 < first_frequency_Hz(EI, 0.5 * Pcr, rho_a)


@pytest.mark.slow
def test_field_along_the_remanence_tunes_f1_as_an_axial_load():
    """chi0 = 0, no gravity, field along +x (H0_angle = 0, along Mr) or against it: f1(H0)/f1(0)
    against the axial-load cantilever at P = +-0.4 P_cr, P2 on h_beam 1 and 0.5 mm (the ratio
    converges fast: its change between the meshes is printed and bounded)."""
    base = dict(sample=1, chi0=0.0, Mr=MR, gravity=False, H0_angle=0.0, Mr_angle=0.0, u_degree=2)
    ratios = []
    for h in (1.0, 0.5):
        f = {}
        c0 = cfg(**base, H0=0.0, h_beam=h)
        case = solved_case(c0, comm=PETSc.COMM_SELF)
        m = case.material
        E = beam.plane_stress_E(m["G"], m["kappa"])
        EI, rho_a = E * A ** 3 / 12.0, m["rho"] * A
        Pcr = math.pi ** 2 * EI / (4 * L * L)
        H = 0.4 * Pcr / (MU0 * MR * A)
        f[0.0] = modes.modal_analysis(case, 1).modes[0].f_Hz
        case.destroy()
        for sign in (1.0, -1.0):
            case = solved_case(cfg(**base, H0=sign * H, h_beam=h), comm=PETSc.COMM_SELF)
            r = modes.modal_analysis(case, 1)
            assert r.modes[0].kind == "bending 1"
            f[sign] = r.modes[0].f_Hz
            case.destroy()
        ratios.append([f[1.0] / f[0.0], f[-1.0] / f[0.0]])
    ref = [first_frequency_Hz(EI, s * 0.4 * Pcr, rho_a) / first_frequency_Hz(EI, 0.0, rho_a) for s in (1.0, -1.0)]
    ratios = np.array(ratios)
    print("f(H)/f(0) FE (h 1, 0.5 mm):", ratios.tolist(), "axial-load beam:", ref)
    assert ref[0] > 1.05 and ref[1] < 0.9                      # the field really tunes f1
    assert np.all(np.abs(ratios[1] - ratios[0]) < 1.5e-3)     # mesh-converged ratios (measured 5e-4)
    assert np.all(np.abs(ratios[1] / np.array(ref) - 1.0) < 0.01), (ratios[1], ref)   # measured -0.31, -0.36 %
