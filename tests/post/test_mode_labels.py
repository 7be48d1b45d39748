"""Mode labels (maepetsc.solve.modes.motion, label): the dominant motion by kinetic energy about
the deformed centre line, in 2D and 3D, on synthetic mode shapes of real meshes."""
from types import SimpleNamespace

import numpy as np
import pytest

from maepetsc.fem import generate2d, generate3d
from maepetsc.solve import modes

L, A, B = 0.06, 0.005, 0.01


def _case(mesh):
    nv = mesh.n_vertices
    beam = np.zeros(nv, dtype=bool)
    beam[np.unique(mesh.cells[mesh.region == 0])] = True
    return SimpleNamespace(mesh=mesh, spaces=SimpleNamespace(n_vertices=nv, dim=mesh.dim,
                                                             beam_vertex=beam),
                           scales=SimpleNamespace(ell_m=2 * A))


@pytest.fixture(scope="module", params=[2, 3], ids=["2D", "3D"])
def case(request):
    if request.param == 2:
        m = generate2d.cantilever_mesh(L=L, a=A, d_left=0.02, d_right=0.02, d_z=0.03, h_beam=1.25e-3)
    else:
        m = generate3d.cantilever_mesh3d(L=L, a=A, b=B, d_left=0.02, d_right=0.02, d_z=0.03, h_beam=2.5e-3, h_far=0.01)
    return _case(m)


def _raw(case, u):
    """A raw vector whose vertex displacements are ``u`` ((nv, dim)); the rest (air, psi) zero."""
    nv, d = case.spaces.n_vertices, case.spaces.dim
    raw = np.zeros(d * nv + nv)
    raw[:d * nv] = u.ravel()
    return raw


def _shape(case, axial=None, transverse=None, lateral=None):
    """Vertex displacements about the straight beam: functions of x/L for u_x, u_z (and u_y)."""
    P = case.mesh.points[:case.spaces.n_vertices]
    s = P[:, 0] / L
    u = np.zeros((len(P), case.spaces.dim))
    if axial:
        u[:, 0] = axial(s)
    if transverse:
        u[:, -1] = transverse(s)
    if lateral:
        u[:, 1] = lateral(s)
    return u


def test_bending_orders_and_the_axial_mode(case):
    """Clamped-free shapes at rest: w = s^2 is 'bending 1', sin(2 pi s) 'bending 2', sin(3 pi s)
    'bending 3'; u_x = s 'axial 1', sin(3 pi s / 2) 'axial 2'; the transverse share of each bending
    shape is near 1, the axial share of the axial ones too."""
    eq = _raw(case, np.zeros((case.spaces.n_vertices, case.spaces.dim)))
    for f, want in [(lambda s: s ** 2, "bending 1"), (lambda s: np.sin(2 * np.pi * s), "bending 2"),
                    (lambda s: np.sin(3 * np.pi * s), "bending 3")]:
        m = modes.motion(case, eq, _raw(case, _shape(case, transverse=f)))
        assert modes.label(m) == want and m.transverse > 0.99 and m.axial + m.transverse + m.lateral == pytest.approx(1)
    for f, want in [(lambda s: s, "axial 1"), (lambda s: np.sin(1.5 * np.pi * s), "axial 2")]:
        m = modes.motion(case, eq, _raw(case, _shape(case, axial=f)))
        assert modes.label(m) == want and m.axial > 0.99


def test_the_larger_energy_share_names_a_coupled_mode(case):
    """A mode with both motions is named after the larger kinetic-energy share: transverse motion
    of amplitude 1 against axial of 0.5 is bending, of 0.5 against 1 axial (each ~ 4:1)."""
    eq = _raw(case, np.zeros((case.spaces.n_vertices, case.spaces.dim)))
    w, u = (lambda s: np.sin(2 * np.pi * s)), (lambda s: s)
    big_w = modes.motion(case, eq, _raw(case, _shape(case, axial=lambda s: 0.5 * u(s), transverse=w)))
    big_u = modes.motion(case, eq, _raw(case, _shape(case, axial=u, transverse=lambda s: 0.5 * w(s))))
    assert modes.label(big_w) == "bending 2" and 0.6 < big_w.transverse < 0.95
    assert modes.label(big_u) == "axial 1" and 0.6 < big_u.axial < 0.95


def test_axes_follow_the_deformed_centre_line(case):
    """About an equilibrium rotated by 30 degrees (rigidly, about the clamp), a motion along the
    rotated beam is axial and one normal to it bending: the projection is on the deformed line."""
    P = case.mesh.points[:case.spaces.n_vertices]
    c, s_ = np.cos(np.radians(30)), np.sin(np.radians(30))
    x, z = P[:, 0], P[:, -1]
    ueq = np.zeros((len(P), case.spaces.dim))
    ueq[:, 0], ueq[:, -1] = c * x - s_ * z - x, s_ * x + c * z - z
    eq = _raw(case, ueq / case.scales.ell_m)          # raw dofs are in units of ell
    t = np.array([c, s_])
    n = np.array([-s_, c])
    s = x / L
    for vec, f, want in [(t, s, "axial 1"), (n, s ** 2, "bending 1")]:
        u = np.zeros_like(ueq)
        u[:, 0], u[:, -1] = vec[0] * f, vec[1] * f
        m = modes.motion(case, eq, _raw(case, u))
        assert modes.label(m) == want and max(m.axial, m.transverse) > 0.99


def test_3d_sideways_motion_is_lateral():
    """3D (whole model): motion along y is 'lateral', not bending or axial."""
    m3 = generate3d.cantilever_mesh3d(L=L, a=A, b=B, d_left=0.02, d_right=0.02, d_z=0.03, h_beam=2.5e-3, h_far=0.01,
                                  symmetry="none")
    case = _case(m3)
    eq = _raw(case, np.zeros((case.spaces.n_vertices, 3)))
    m = modes.motion(case, eq, _raw(case, _shape(case, lateral=lambda s: s ** 2)))
    assert m.lateral > 0.99 and modes.label(m).startswith("lateral ")
