"""The 2D meshes (maepetsc.fem.generate2d, a Mesh of dim 2): geometry of the built meshes, file
round trips (maepetsc.fem.meshio_io), validation (maepetsc.fem.validate)."""
import math

import numpy as np
import pytest

from maepetsc.fem.generate2d import cantilever_mesh, disc_mesh
from maepetsc.fem.mesh import AIR, BEAM, OUTER, Mesh, boundary_vertices, clamped_vertices
from maepetsc.fem.meshio_io import read_mesh, write_mesh
from maepetsc.fem.validate import validate

L, A, DL, DR, DZ = 0.06, 0.005, 0.06, 0.06, 0.09
H = 1e-3


@pytest.fixture(scope="module")
def cmesh():
    return cantilever_mesh(h_beam=H)


@pytest.fixture(scope="module")
def umesh():
    return cantilever_mesh(h_beam=H, structured_beam=False)


def _arrays(m):
    return m.points, m.cells, m.region, m.facets[OUTER]


def _same(m1, m2):
    return all(np.array_equal(x, y) and x.dtype == y.dtype for x, y in zip(_arrays(m1), _arrays(m2)))


def _canonical(m):
    """Mesh content independent of the vertex and cell numbering."""
    order = np.lexsort(np.rint(m.points / 1e-11).T[::-1])  # robust to 1-ulp differences
    inv = np.empty_like(order)
    inv[order] = np.arange(len(order))
    cells = np.sort(inv[m.cells], axis=1)
    key = np.lexsort(cells.T[::-1])
    edges = np.sort(inv[m.facets[OUTER]], axis=1)
    return m.points[order], cells[key], m.region[key], edges[np.lexsort(edges.T[::-1])]


def _has_vertex(m, x, z, tol=1e-15):
    return np.any(np.hypot(m.points[:, 0] - x, m.points[:, 1] - z) <= tol)


# ------------------------------------------------------------------ cantilever_mesh

@pytest.mark.parametrize("which", ["cmesh", "umesh"])
def test_cantilever_areas_orientation(which, request):
    m = request.getfixturevalue(which)
    validate(m)
    ar = m.cell_measures()
    assert ar.min() > 0
    box = (L + DL + DR) * 2 * DZ
    assert ar[m.region == BEAM].sum() == pytest.approx(L * A, rel=1e-12)
    assert ar[m.region == AIR].sum() == pytest.approx(box - L * A, rel=1e-12)
    # every beam cell lies inside the beam rectangle, every air cell outside it
    c = m.points[m.cells].mean(axis=1)
    inside = (c[:, 0] > 0) & (c[:, 0] < L) & (np.abs(c[:, 1]) < A / 2)
    assert np.array_equal(inside, m.region == BEAM)


@pytest.mark.parametrize("which", ["cmesh", "umesh"])
def test_cantilever_key_vertices(which, request):
    m = request.getfixturevalue(which)
    for x, z in [(L, 0), (0, A / 2), (0, -A / 2), (L, A / 2), (L, -A / 2), (0, 0)]:
        assert _has_vertex(m, x, z), (x, z)
    # mid line z = 0 is a mesh line: no beam cell straddles it
    zc = m.points[m.cells[m.region == BEAM], 1]
    assert np.all((zc.max(axis=1) <= 0) | (zc.min(axis=1) >= 0))


@pytest.mark.parametrize("h", [1e-3, 0.7e-3])
def test_top_surface_vertices(h):
    m = cantilever_mesh(h_beam=h)
    P = m.points
    top = (P[:, 1] == A / 2) & (P[:, 0] >= 0) & (P[:, 0] <= L)
    nx = round(L / h)
    assert top.sum() == nx + 1
    assert np.allclose(np.sort(P[top, 0]), np.linspace(0, L, nx + 1), rtol=0, atol=1e-15)
    # clamped face x = 0 of the beam: nz + 1 vertices, nz even and >= a/h
    face = (P[:, 0] == 0) & (np.abs(P[:, 1]) <= A / 2)
    nz = face.sum() - 1
    assert nz % 2 == 0 and nz >= A / h - 1e-9
    # beam cell size
    assert m.edge_lengths(np.flatnonzero(m.region == BEAM)).max() <= 1.5 * h


def test_outer_edges_on_box(cmesh, umesh):
    for m in (cmesh, umesh):
        x0, x1, z0, z1 = -DL, L + DR, -DZ, DZ
        p = m.points[m.facets[OUTER]]  # (nb, 2, 2)
        on = lambda v, c: np.all(np.abs(p[:, :, c] - v) < 1e-15, axis=1)
        assert np.all(on(x0, 0) | on(x1, 0) | on(z0, 1) | on(z1, 1))
        length = np.linalg.norm(p[:, 1] - p[:, 0], axis=1).sum()
        assert length == pytest.approx(2 * (x1 - x0) + 2 * (z1 - z0), rel=1e-12)
        bv = boundary_vertices(m)
        P = m.points[bv]
        assert np.all((np.abs(P[:, 0] - x0) < 1e-15) | (np.abs(P[:, 0] - x1) < 1e-15)
                      | (np.abs(P[:, 1] - z0) < 1e-15) | (np.abs(P[:, 1] - z1) < 1e-15))
        assert len(bv) == len(m.facets[OUTER])  # closed polygon


def test_beam_edge_lengths_unstructured(umesh):
    assert umesh.edge_lengths(np.flatnonzero(umesh.region == BEAM)).max() <= 1.5 * H


def test_clamped_vertices(cmesh):
    idx = clamped_vertices(cmesh)
    assert np.all(cmesh.points[idx, 0] <= 1e-9)
    assert np.all(cmesh.points[np.setdiff1d(np.arange(cmesh.n_vertices), idx), 0] > 1e-9)
    assert _has_vertex(cmesh, -DL, DZ) and np.any(cmesh.points[idx, 0] == -DL)
    face = idx[np.abs(cmesh.points[idx, 1]) <= A / 2 + 1e-15]
    assert np.any(cmesh.points[face, 0] == 0)


def test_deterministic(cmesh, umesh):
    assert _same(cmesh, cantilever_mesh(h_beam=H))
    assert _same(umesh, cantilever_mesh(h_beam=H, structured_beam=False))


def test_quiet_and_gmsh_session_kept(capfd):
    import gmsh

    cantilever_mesh(h_beam=2e-3)
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert not gmsh.isInitialized()
    gmsh.initialize(readConfigFiles=False, interruptible=False)  # a caller's own session
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("callers")
        m = cantilever_mesh(h_beam=2e-3)
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "callers"
        assert gmsh.option.getNumber("Mesh.MeshSizeFromPoints") == 1
    finally:
        gmsh.finalize()
    validate(m)


@pytest.mark.parametrize("kw, word", [(dict(h_beam=-1e-3), "h_beam"), (dict(d_z=0.002), "d_z"),
                                      (dict(h_far=1e-4), "h_far"), (dict(L=float("nan")), "L")])
def test_cantilever_bad_parameters(kw, word):
    with pytest.raises(ValueError, match=word):
        cantilever_mesh(**kw)


# ------------------------------------------------------------------ disc_mesh

def test_disc_mesh():
    R, s = 0.01, 0.05
    m = disc_mesh(R=R, half_box=s, h_disc=R / 6)
    validate(m)
    ar = m.cell_measures()
    c = m.points[m.cells].mean(axis=1)
    assert np.array_equal(np.hypot(c[:, 0], c[:, 1]) < R, m.region == BEAM)
    # interface vertices lie on the circle; the disc is the inscribed polygon
    iface = np.intersect1d(m.cells[m.region == BEAM], m.cells[m.region == AIR])
    r = np.hypot(*m.points[iface].T)
    assert np.allclose(r, R, rtol=1e-14)
    th = np.sort(np.arctan2(m.points[iface, 1], m.points[iface, 0]))
    poly = 0.5 * R**2 * np.sin(np.diff(np.r_[th, th[0] + 2 * np.pi])).sum()
    assert ar[m.region == BEAM].sum() == pytest.approx(poly, rel=1e-12)
    n = len(iface)
    assert 0 < math.pi * R**2 - poly <= math.pi * R**2 * (2 * math.pi / n) ** 2 / 6 * 1.5
    assert ar.sum() == pytest.approx(4 * s * s, rel=1e-12)
    assert m.edge_lengths(np.flatnonzero(m.region == BEAM)).max() <= 1.5 * R / 6


# ------------------------------------------------------------------ files

def test_round_trip_exact(cmesh, tmp_path):
    p = tmp_path / "c.msh"
    write_mesh(cmesh, p)
    assert _same(read_mesh(p), cmesh)


def test_read_reorients_clockwise_cells(cmesh, tmp_path):
    cells = cmesh.cells.copy()
    cells[::3] = cells[::3, ::-1]
    write_mesh(Mesh(cmesh.points, cells, cmesh.region, cmesh.facets), tmp_path / "cw.msh")
    m = read_mesh(tmp_path / "cw.msh")  # validates: all cells counter-clockwise again
    assert m.cell_measures().min() > 0
    assert np.array_equal(np.sort(m.cells, axis=1), np.sort(cmesh.cells, axis=1))


@pytest.mark.parametrize("version, binary", [(4.1, 0), (4.1, 1), (2.2, 0)])
def test_gmsh_reads_and_rewrites(cmesh, tmp_path, version, binary):
    """gmsh opens write_mesh's file; read_mesh reads what gmsh saves (v4.1 / v2.2)."""
    import gmsh

    write_mesh(cmesh, tmp_path / "a.msh")
    out = tmp_path / "b.msh"
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(tmp_path / "a.msh"))
        names = {gmsh.model.getPhysicalName(d, t) for d, t in gmsh.model.getPhysicalGroups()}
        assert names == {"beam", "air", "outer"}
        gmsh.option.setNumber("Mesh.MshFileVersion", version)
        gmsh.option.setNumber("Mesh.Binary", binary)
        gmsh.write(str(out))
    finally:
        gmsh.finalize()
    m = read_mesh(out)
    validate(m)
    (p1, *rest1), (p2, *rest2) = _canonical(m), _canonical(cmesh)
    assert np.allclose(p1, p2, rtol=0, atol=1e-16)  # gmsh writes 16 digits
    for x, y in zip(rest1, rest2):
        assert np.array_equal(x, y)


def _native_gmsh_file(path, version, order):
    """A mesh made and saved by gmsh itself: tags chosen to collide across dimensions
    ('beam' and 'outer' both 1), plus a physical point and an extra physical curve."""
    import gmsh

    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        geo = gmsh.model.geo
        b = [geo.addPoint(x, z, 0, 0.03) for x, z in [(-DL, -DZ), (L + DR, -DZ), (L + DR, DZ), (-DL, DZ)]]
        box = [geo.addLine(b[i], b[(i + 1) % 4]) for i in range(4)]
        q = [geo.addPoint(x, z, 0, 2e-3) for x, z in [(0, -A / 2), (L, -A / 2), (L, A / 2), (0, A / 2)]]
        ring = [geo.addLine(q[i], q[(i + 1) % 4]) for i in range(4)]
        loop = geo.addCurveLoop(ring)
        beam = geo.addPlaneSurface([loop])
        air = geo.addPlaneSurface([geo.addCurveLoop(box), loop])
        geo.synchronize()
        gmsh.model.addPhysicalGroup(2, [air], tag=7, name="air")
        gmsh.model.addPhysicalGroup(2, [beam], tag=1, name="beam")
        gmsh.model.addPhysicalGroup(1, box, tag=1, name="outer")
        gmsh.model.addPhysicalGroup(1, ring, tag=5, name="interface")
        gmsh.model.addPhysicalGroup(0, [q[2]], tag=3, name="tip")
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        gmsh.option.setNumber("Mesh.MshFileVersion", version)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


@pytest.mark.parametrize("version", [2.2, 4.1])
def test_read_native_gmsh_file(tmp_path, version):
    _native_gmsh_file(tmp_path / "n.msh", version, 1)
    m = read_mesh(tmp_path / "n.msh")
    validate(m)
    assert m.cell_measures()[m.region == BEAM].sum() == pytest.approx(L * A, rel=1e-12)
    assert m.cell_measures().sum() == pytest.approx((L + DL + DR) * 2 * DZ, rel=1e-12)
    _native_gmsh_file(tmp_path / "q.msh", version, 2)
    with pytest.raises(ValueError, match="2nd-order cells 'triangle6'"):
        read_mesh(tmp_path / "q.msh")


def test_read_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        read_mesh(tmp_path / "nope.msh")


def test_read_without_outer(cmesh, tmp_path):
    p = tmp_path / "c.msh"
    write_mesh(cmesh, p)
    txt = p.read_text().replace('$PhysicalNames\n3\n1 1 "outer"\n', "$PhysicalNames\n2\n")
    p.write_text(txt)
    with pytest.raises(ValueError, match="missing physical group.*outer"):
        read_mesh(p)


@pytest.mark.parametrize("frac", [0.05, 0.6, 0.999])
def test_read_truncated(cmesh, tmp_path, frac):
    p = tmp_path / "c.msh"
    write_mesh(cmesh, p)
    txt = p.read_text()
    p.write_text(txt[: int(len(txt) * frac)])
    with pytest.raises(ValueError, match="truncated"):
        read_mesh(p)


def test_read_validates(cmesh, tmp_path):
    i = int(np.flatnonzero(cmesh.region == BEAM)[5])  # a hole in the beam
    write_mesh(_copy(cmesh, cells=np.delete(cmesh.cells, i, 0), region=np.delete(cmesh.region, i)),
               tmp_path / "h.msh")
    with pytest.raises(ValueError, match="h.msh: mesh: .*not in 'outer'"):
        read_mesh(tmp_path / "h.msh")
    assert read_mesh(tmp_path / "h.msh", check=False).n_cells == cmesh.n_cells - 1


def test_read_garbage(tmp_path):
    p = tmp_path / "g.msh"
    p.write_text("hello\n")
    with pytest.raises(ValueError, match="cannot read"):
        read_mesh(p)


_SECOND_ORDER = """$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
3
1 1 "outer"
2 2 "beam"
2 3 "air"
$EndPhysicalNames
$Nodes
6
1 0 0 0
2 1 0 0
3 0 1 0
4 0.5 0 0
5 0.5 0.5 0
6 0 0.5 0
$EndNodes
$Elements
4
1 8 2 1 1 1 2 4
2 8 2 1 1 2 3 5
3 8 2 1 1 3 1 6
4 9 2 2 2 1 2 3 4 5 6
$EndElements
"""


def test_read_refuses_second_order(tmp_path):
    p = tmp_path / "q.msh"
    p.write_text(_SECOND_ORDER)
    with pytest.raises(ValueError, match="2nd-order"):
        read_mesh(p)


# ------------------------------------------------------------------ validate

def _copy(m, **kw):
    d = dict(points=m.points.copy(), cells=m.cells.copy(), region=m.region.copy(),
             facets={OUTER: m.facets[OUTER].copy()})
    d.update(kw)
    return Mesh(**d)


def _broken(m, what):
    if what == "inverted":
        c = m.cells.copy()
        c[7] = c[7, [0, 2, 1]]
        return _copy(m, cells=c)
    if what == "repeated vertex":
        c = m.cells.copy()
        c[7, 2] = c[7, 1]
        return _copy(m, cells=c)
    if what == "degenerate":  # move a vertex onto the opposite edge's midpoint
        p = m.points.copy()
        i, j, k = m.cells[7]
        p[k] = 0.5 * (p[i] + p[j])
        return _copy(m, points=p)
    if what == "NaN":
        p = m.points.copy()
        p[3, 1] = np.nan
        return _copy(m, points=p)
    if what == "unused":
        return _copy(m, points=np.vstack([m.points, [[1.0, 1.0]]]))
    if what == "no beam":
        return _copy(m, region=np.full(m.n_cells, AIR, np.int8))
    if what == "no air":
        return _copy(m, region=np.full(m.n_cells, BEAM, np.int8))
    if what == "no outer":
        return _copy(m, facets={OUTER: np.zeros((0, 2), np.int64)})
    if what == "not in 'outer'":  # remove an interior cell: a hole
        i = int(np.flatnonzero(m.region == BEAM)[5])
        return _copy(m, cells=np.delete(m.cells, i, 0), region=np.delete(m.region, i))
    if what == "region flags":
        r = m.region.copy()
        r[0] = 2
        return _copy(m, region=r)
    raise AssertionError(what)


@pytest.mark.parametrize("what", ["inverted", "degenerate", "repeated vertex", "NaN", "unused", "no beam", "no air",
                                  "no outer", "not in 'outer'", "region flags"])
def test_validate_catches(cmesh, what):
    validate(cmesh)
    bad = _broken(cmesh, what)
    with pytest.raises(ValueError, match=what) as e:
        validate(bad)
    assert "\n" not in str(e.value)
