"""General cantilevers: other lengths and thicknesses, a field at any angle, programmed remanence.

Validation against the Kirchhoff elastica (``tests/solve/elastica.py``): chi0 = 0, no gravity,
P2 displacement at h_beam = a/2 and a/4, Richardson-extrapolated (order 2), default air box.
"""
import math

import numpy as np
import pytest

from maepetsc.model import config
from maepetsc.solve import quantities
from maepetsc.solve.problem import Cantilever
from tests.solve import elastica
from tests.solve.helpers import PETSc, solved_case
from tests.helpers import assert_partitioned

# relative tip error after extrapolation, measured: 0.08 % (L40-a2 vertical), 0.14 % (L30-a2.5 at
# 315 deg), 0.10 % (L36-a3 across the thickness), 0.10 % (reversed at mid-length); the issue asks 1 %
TIP_TOL = 0.004


def _cfg(length, thickness, H0, H0_angle, Mr_angle=0.0, h=None, **kw):
    return config.validate(dict(sample=1, chi0=0.0, gravity=False, length=length, thickness=thickness, H0=H0,
                                H0_angle=H0_angle, Mr_angle=Mr_angle, u_degree=2, path_h_beam=0.0,
                                h_beam=thickness / 2 if h is None else h, **kw))


def _tip_mm(c, **kw):
    case = solved_case(c, **kw)
    s = quantities.state_summary(case, case.X)
    case.destroy()
    return np.array([s.tip_ux_mm, s.tip_uz_mm])


def _extrapolated_tip_mm(c):
    """Tip at h_beam = a/2 and a/4, Richardson with order 2: (extrapolated, coarse, fine)."""
    t1 = _tip_mm(c)
    t2 = _tip_mm(config.validate(dict(c, h_beam=c["h_beam"] / 2)))
    return t2 + (t2 - t1) / 3.0, t1, t2


def _elastica_tip_mm(c, phi_M):
    """Tip displacement (mm) of the elastica of the case; ``phi_M`` a number or function of s/L (deg)."""
    m = config.material(c)
    E = 9 * m["kappa"] * m["G"] / (3 * m["kappa"] + 1)      # plane-stress E of the condensed law
    L, a = c["length"] * 1e-3, c["thickness"] * 1e-3
    q = elastica.q_number(m["Mr"], c["H0"], E, L, a)
    x, z, _ = elastica.solve(q, c["H0_angle"], phi_M, n=400)
    return np.array([(x - 1.0) * c["length"], z * c["length"]])


ELASTICA_CASES = {
    # L, a (mm), H0 (A/m), H0_angle, Mr_angle: q = 1.93, -0.87 (a negative H0), 1.39
    "L40-a2-vertical": (40.0, 2.0, 20e3, 90.0, 0.0),
    "L30-a2.5-field-at-315-negative": (30.0, 2.5, -25e3, 315.0, 0.0),
    "L36-a3-across-thickness-45": (36.0, 3.0, 40e3, 45.0, 90.0),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(ELASTICA_CASES))
def test_tip_matches_the_elastica(name):
    """Tip within 0.4 % of the elastica's (relative to the tip displacement) after extrapolation.
    Negative control: the elastica of a field 5 degrees off is further away."""
    L, a, H0, ang, m_ang = ELASTICA_CASES[name]
    c = _cfg(L, a, H0, ang, m_ang)
    fe, t1, t2 = _extrapolated_tip_mm(c)
    ref = _elastica_tip_mm(c, m_ang)
    err = np.linalg.norm(fe - ref) / np.linalg.norm(ref)
    print(f"{name}: elastica {ref}, FE {t1} -> {t2} -> {fe}, error {err:.2e}")
    assert err < TIP_TOL, (name, ref, fe, t1, t2)
    off = _elastica_tip_mm(dict(c, H0_angle=ang + 5.0), m_ang)
    assert np.linalg.norm(fe - off) / np.linalg.norm(off) > TIP_TOL


@pytest.mark.slow
def test_remanence_reversed_at_mid_length_matches_the_piecewise_elastica():
    """[[remanence]] 0 deg on [0, L/2], 180 deg on [L/2, L]: the elastica with the piecewise couple."""
    segs = [{"x_mm": [0.0, 20.0], "angle_deg": 0.0}, {"x_mm": [20.0, 40.0], "angle_deg": 180.0}]
    c = _cfg(40.0, 2.0, 20e3, 90.0, remanence=segs)
    fe, t1, t2 = _extrapolated_tip_mm(c)
    ref = _elastica_tip_mm(c, lambda s: 0.0 if s < 0.5 else 180.0)
    err = np.linalg.norm(fe - ref) / np.linalg.norm(ref)
    print(f"reversed at mid-length: elastica {ref}, FE {t1} -> {t2} -> {fe}, error {err:.2e}")
    assert err < TIP_TOL, (ref, fe, t1, t2)
    uniform = _elastica_tip_mm(c, 0.0)
    assert np.linalg.norm(fe - uniform) > 0.5 * np.linalg.norm(ref)     # not the uniform beam's


def test_vertical_field_is_exact_at_the_default_angle():
    """H0_angle = 90 gives H0 = (0, h) exactly, and (270, -H0) the same vector bit for bit."""
    c = config.validate(dict(h_beam=2.5, box=[20.0, 20.0, 30.0]))
    case = Cantilever(c, PETSc)
    case.set_load(1.0, -30e3)
    h = float(case.scales.field(-30e3))
    assert case.asm.H0.tolist() == [0.0, h]
    case.H0_angle = 270.0
    case.set_load(1.0, 30e3)
    assert case.asm.H0.tolist() == [0.0, h]
    case.H0_angle = 45.0
    case.set_load(1.0, 30e3)
    assert np.allclose(case.asm.H0, -h * np.array([1.0, 1.0]) / math.sqrt(2), rtol=1e-15)
    case.destroy()


def test_reversed_remanence_and_field_give_the_same_shape():
    """(Mr_angle + 180, -H0) is (m0, H0) -> (-m0, -H0) with psi -> -psi: the same displacement
    to round-off, at a field at 60 degrees to a beam magnetised at 30 degrees (chi0 != 0)."""
    base = dict(sample=4, params="fitted", h_beam=1.25, box=[20.0, 20.0, 30.0], H0_angle=60.0, path_h_beam=0.0)
    a = _tip_mm(config.validate(dict(base, Mr_angle=30.0, H0=20e3)))
    b = _tip_mm(config.validate(dict(base, Mr_angle=210.0, H0=-20e3)))
    c = _tip_mm(config.validate(dict(base, Mr_angle=0.0, H0=20e3)))
    assert np.abs(a - b).max() < 1e-9 * np.abs(a).max(), (a, b)
    assert np.abs(a - c).max() > 1e-2, (a, c)              # the angle matters


def test_remanence_function_equals_the_segments():
    """The Python API's remanence function of the reference position gives what the same
    [[remanence]] segments give (two segments, 0 and 120 degrees, Mr 30 kA/m on the second), and
    neither is the uniform beam's (negative control: the tips differ by 0.1 of the tip or more)."""
    segs = [{"x_mm": [0.0, 35.0], "angle_deg": 0.0}, {"x_mm": [35.0, 60.0], "angle_deg": 120.0, "Mr": 30e3}]
    c = config.validate(dict(sample=1, h_beam=2.5, box=[20.0, 20.0, 30.0], H0=20e3, path_h_beam=0.0,
                             remanence=segs))
    Mr = config.material(c)["Mr"]

    def fn(x, z):
        second = x > 0.035
        ang = np.where(second, math.radians(120.0), 0.0)
        m = np.where(second, 30e3, Mr)
        return m * np.cos(ang), m * np.sin(ang)

    tips = []
    mesh = None
    uniform = config.validate(dict(c, remanence=None))
    for cc, f in ((c, None), (uniform, fn), (uniform, None)):
        case = Cantilever(cc, PETSc, mesh=mesh, remanence=f)
        mesh = case.mesh
        case.solve_gravity()
        case.follow_H0([20e3])
        s = quantities.state_summary(case, case.X)
        case.destroy()
        tips.append(np.array([s.tip_ux_mm, s.tip_uz_mm]))
    a, b, u = tips
    assert np.abs(a - b).max() < 1e-7 * np.abs(a).max(), (a, b)
    assert np.abs(a - u).max() > 0.1 * np.abs(a).max(), (a, u)


@pytest.mark.mpi
def test_programmed_beam_one_and_two_ranks_agree(comm):
    segs = [{"x_mm": [0.0, 20.0], "angle_deg": 0.0}, {"x_mm": [20.0, 40.0], "angle_deg": 180.0}]
    c = _cfg(40.0, 2.0, 15e3, 80.0, h=1.0, remanence=segs, box=[40.0, 40.0, 60.0])
    world = solved_case(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a = quantities.state_summary(world, world.X).as_dict()
    b = quantities.state_summary(self_, self_.X).as_dict()
    for k in ("tip_ux_mm", "tip_uz_mm"):
        assert abs(a[k] / b[k] - 1) < 1e-8, (k, a[k], b[k], comm.size)
    world.destroy()
    self_.destroy()
