"""Output writers of maepetsc.post: ParaView collections, the beam-only VTU of animations, the
beam outline and the shape figure (shape.png)."""
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from maepetsc.fem import generate2d, generate3d
from maepetsc.post import output, shapes

L, A = 0.06, 0.005


@pytest.fixture(scope="module")
def m2():
    return generate2d.cantilever_mesh(L=L, a=A, d_left=0.02, d_right=0.02, d_z=0.03, h_beam=1.25e-3)


@pytest.fixture(scope="module")
def m3():
    return generate3d.cantilever_mesh3d(L=L, a=A, b=0.01, d_left=0.02, d_right=0.02, d_z=0.03, h_beam=2.5e-3, h_far=0.01)


def read_pvd(path):
    """[(timestep, file)] of a ParaView collection."""
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(e.get("timestep")), e.get("file")) for e in root.iter("DataSet")]


def test_pvd_round_trip(tmp_path):
    entries = [(0.0, "a/f_0.vtu"), (0.5, "a/f 1.vtu"), (-2e4, 'q"uote.vtu')]
    output.write_pvd(str(tmp_path / "c.pvd"), entries)
    assert read_pvd(tmp_path / "c.pvd") == entries
    assert os.listdir(tmp_path) == ["c.pvd"]                      # atomic: no temporary left


@pytest.mark.parametrize("which", ["2D", "3D"])
def test_beam_vtu_holds_the_beam_alone(which, m2, m3, tmp_path):
    import meshio

    m = m2 if which == "2D" else m3
    d = 2 if which == "2D" else 3
    u = np.random.default_rng(0).normal(size=(m.n_vertices, d))
    output.write_beam_vtu(str(tmp_path / "b.vtu"), m, {"u_mm": u})
    r = meshio.read(tmp_path / "b.vtu")
    beam = m.cells[m.region == 0]
    used = np.unique(beam)
    assert len(r.cells[0].data) == len(beam) and len(r.points) == len(used)
    np.testing.assert_allclose(r.points[:, :d] if d == 3 else r.points[:, :2], m.points[used, :d] * 1e3)
    np.testing.assert_allclose(r.point_data["u_mm"][:, :d], u[used])
    if d == 2:
        assert np.all(r.point_data["u_mm"][:, 2] == 0)              # 2-vectors stored as (x, z, 0)
    # the renumbered cells are the same triangles / tetrahedra
    np.testing.assert_allclose(r.points[r.cells[0].data][..., :d], m.points[beam][..., :d] * 1e3)


def _closed_loops(edges):
    deg = np.bincount(edges.ravel())
    return np.all(deg[np.unique(edges)] == 2)


def test_outline_2d_is_the_closed_beam_boundary(m2):
    e, what = shapes.outline_edges(m2)
    P = m2.points[e]
    assert what == "outline" and _closed_loops(e)
    assert P[..., 0].min() == pytest.approx(0) and P[..., 0].max() == pytest.approx(L)
    assert P[..., 1].min() == pytest.approx(-A / 2) and P[..., 1].max() == pytest.approx(A / 2)


def test_outline_3d_is_the_mid_plane(m3):
    """Half model: the outline of the beam's faces on y = 0, closed, spanning the beam in (x, z)."""
    e, what = shapes.outline_edges(m3)
    P = m3.points[e]
    assert what == "mid-plane y = 0" and _closed_loops(e)
    assert np.abs(P[..., 1]).max() <= shapes.MID_PLANE_TOL
    xz = shapes.xz_mm(m3)[e]
    assert xz[..., 0].max() == pytest.approx(60.0) and xz[..., 1].min() == pytest.approx(-2.5)
    assert xz[..., 1].max() == pytest.approx(2.5)


@pytest.mark.parametrize("which", ["2D", "3D"])
def test_shape_figure(which, m2, m3, tmp_path):
    """shape.png (and .pdf), 200 dpi, wider than high for the beam; the drawn deformed outline is
    the reference moved by u."""
    m = m2 if which == "2D" else m3
    d = 2 if which == "2D" else 3
    u = np.zeros((m.n_vertices, d))
    u[:, -1] = -0.1 * (m.points[:m.n_vertices, 0] / L) ** 2 * 0.06
    p = shapes.plot_shape(str(tmp_path / "shape.png"), m, u, title="t", tip_mm=(60.0, -6.0))
    assert p.endswith("shape.png") and os.path.getsize(p) > 10_000 and os.path.isfile(tmp_path / "shape.pdf")
    with open(p, "rb") as f:
        head = f.read(24)
    w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and w > 2 * h
    moved = shapes.xz_mm(m, u) - shapes.xz_mm(m)
    np.testing.assert_allclose(moved, u[:, [0, -1]] * 1e3, atol=1e-12)
