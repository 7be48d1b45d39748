"""The 3D meshes (maepetsc.fem.generate3d, a Mesh of dim 3): geometry, groups, orientation, second order, VTU."""
import dataclasses

import meshio
import numpy as np
import pytest

from maepetsc.fem import generate3d as gen3, mesh as M
from maepetsc.fem.meshio_io import write_vtu
from maepetsc.fem.validate import validate

COARSE = dict(h_beam=2.5e-3, h_far=0.06, d_left=0.06, d_right=0.06, d_z=0.09)


@pytest.fixture(scope="module")
def half():
    return gen3.cantilever_mesh3d(**COARSE)


def _section_area(a, b, r):
    return a * b - (4.0 - np.pi) * r * r


def _facet_area(P, f):
    return 0.5 * np.linalg.norm(np.cross(P[f[:, 1]] - P[f[:, 0]], P[f[:, 2]] - P[f[:, 0]]), axis=1).sum()


def test_groups_and_geometry_of_the_half_model(half):
    m = half
    validate(m)
    P = m.points
    g = m.geometry
    L, a, b, r = g["L"], g["a"], g["b"], g["corner_radius"]
    beam_v = np.unique(m.cells[m.region == M.BEAM])
    assert np.allclose(P[beam_v].min(0), [0, 0, -a / 2], atol=1e-12)
    assert np.allclose(P[beam_v].max(0), [L, b / 2, a / 2], atol=1e-12)
    assert P[:, 1].min() >= 0.0
    clamp = m.facets[M.CLAMP]
    assert np.all(P[clamp][..., 0] == 0.0)
    # the clamped face is the half section (rounded corners inscribed: a polygon, slightly less)
    area = _facet_area(P, clamp)
    exact = 0.5 * _section_area(a, b, r)
    assert -0.03 < area / exact - 1 <= 1e-12
    assert np.all(np.abs(P[m.facets[M.SYMMETRY]][..., 1]) == 0.0)
    o = P[m.facets[M.OUTER]]
    on_box = ((np.abs(o[..., 0] + g["d_left"]) < 1e-12) | (np.abs(o[..., 0] - L - g["d_right"]) < 1e-12)
              | (np.abs(o[..., 1] - g["d_y"]) < 1e-12) | (np.abs(np.abs(o[..., 2]) - g["d_z"]) < 1e-12))
    assert on_box.all(axis=1).all()
    # symmetry plane: beam and air faces, covering the box's half plane
    sym_area = _facet_area(P, m.facets[M.SYMMETRY])
    assert sym_area == pytest.approx((L + g["d_left"] + g["d_right"]) * 2 * g["d_z"], rel=1e-9)
    # the beam's volume: inscribed polygonal fillets, within the measured 2.7 % at h = 2.5 mm
    vol = m.cell_measures()[m.region == M.BEAM].sum()
    assert -0.06 < vol / (0.5 * L * _section_area(a, b, r)) - 1 < 0


def test_sizes_follow_h_beam_and_grow_in_the_air(half):
    h = half.edge_lengths()
    beam = half.region == M.BEAM
    assert h[beam].max() < 2.0 * COARSE["h_beam"]
    assert h[~beam].max() > 5 * COARSE["h_beam"]
    assert half.quality().min() > 0.05


def test_sharp_and_whole_beam():
    sharp = gen3.cantilever_mesh3d(corner_radius=0.0, **COARSE)
    validate(sharp)
    g = sharp.geometry
    vol = sharp.cell_measures()[sharp.region == M.BEAM].sum()
    assert vol == pytest.approx(0.5 * g["L"] * g["a"] * g["b"], rel=1e-12)
    whole = gen3.cantilever_mesh3d(symmetry="none", **COARSE)
    validate(whole)
    assert len(whole.facets[M.SYMMETRY]) == 0 and whole.points[:, 1].min() == pytest.approx(-g["d_z"])
    vol_w = whole.cell_measures()[whole.region == M.BEAM].sum()
    assert vol_w == pytest.approx(2 * gen3.cantilever_mesh3d(**COARSE).cell_measures()[
        gen3.cantilever_mesh3d(**COARSE).region == M.BEAM].sum(), rel=0.02)


def test_deterministic(half):
    again = gen3.cantilever_mesh3d(**COARSE)
    assert np.array_equal(again.points, half.points) and np.array_equal(again.cells, half.cells)


def test_second_order_nodes_lie_on_the_rounded_edges():
    m = gen3.cantilever_mesh3d(order=2, **COARSE)
    validate(m)
    g = m.geometry
    a, b, r = g["a"], g["b"], g["corner_radius"]
    assert m.order == 2 and m.edge_nodes.shape == (m.n_cells, 6)
    beam_nodes = np.unique(np.concatenate([m.cells[m.region == M.BEAM], m.edge_nodes[m.region == M.BEAM]], 1))
    y, z = m.points[beam_nodes, 1], m.points[beam_nodes, 2]
    dy, dz = y - (b / 2 - r), np.abs(z) - (a / 2 - r)
    corner = (dy > 0) & (dz > 0)
    rho = np.hypot(dy[corner], dz[corner])
    assert rho.max() == pytest.approx(r, rel=1e-6)      # on the arc, never outside
    edge_only = np.setdiff1d(beam_nodes, m.cells)
    ey, ez = m.points[edge_only, 1] - (b / 2 - r), np.abs(m.points[edge_only, 2]) - (a / 2 - r)
    on_arc = (ey > 0) & (ez > 0) & (np.abs(np.hypot(ey, ez) - r) < 1e-9 * r)
    assert on_arc.sum() > 10          # curved edge nodes, not straight midpoints (those lie inside)
    mid = 0.5 * (m.points[m.cells[:, M.TET_EDGES[:, 0]]] + m.points[m.cells[:, M.TET_EDGES[:, 1]]])
    straight = np.linalg.norm(m.points[m.edge_nodes] - mid, axis=2) < 1e-12
    assert straight.mean() > 0.9      # the interior and flat-face edges stay straight


def test_validate_negative_controls_3d(half):
    bad = dataclasses.replace(half, cells=half.cells.copy())
    bad.cells[3, [1, 2]] = bad.cells[3, [2, 1]]
    with pytest.raises(ValueError, match="inverted"):
        validate(bad)
    hole = dataclasses.replace(half, facets={**half.facets, M.OUTER: half.facets[M.OUTER][1:]})
    with pytest.raises(ValueError, match="in no group"):
        validate(hole)
    with pytest.raises(ValueError, match="corner_radius"):
        gen3.cantilever_mesh3d(corner_radius=2.6e-3, **COARSE)
    with pytest.raises(ValueError, match="symmetry"):
        gen3.cantilever_mesh3d(symmetry="half", **COARSE)


def test_full_corner_radius_meshes():
    m = gen3.cantilever_mesh3d(corner_radius=2.5e-3, **COARSE)      # r = a/2: round sides
    validate(m)


def test_sphere_mesh():
    s = gen3.sphere_mesh3d(R=1.0, half_box=4.0, h_sphere=0.4, h_far=1.5)
    validate(s)
    assert len(s.facets[M.CLAMP]) == 0
    v = s.cell_measures()[s.region == M.BEAM].sum()
    assert -0.08 < v / (2 * np.pi / 3) - 1 < 0


@pytest.mark.parametrize("order", [1, 2])
def test_vtu_round_trip(tmp_path, order):
    m = gen3.cantilever_mesh3d(order=order, **COARSE)
    f = tmp_path / "m.vtu"
    u = np.random.default_rng(0).normal(size=(len(m.points), 3))
    write_vtu(str(f), m, point_data={"u": u}, cell_data={"J": np.ones(m.n_cells)})
    r = meshio.read(f)
    assert np.allclose(r.points, m.points)
    typ = "tetra" if order == 1 else "tetra10"
    data = r.cells_dict[typ]
    assert np.array_equal(data[:, :4], m.cells)
    if order == 2:           # VTK's edge order: (0,1) (1,2) (2,0) (0,3) (1,3) (2,3)
        P = m.points
        assert np.allclose(P[data[:, 8]], P[m.edge_nodes[:, 5]])
        e13 = 0.5 * (P[data[:, 1]] + P[data[:, 3]])
        assert np.median(np.linalg.norm(P[data[:, 8]] - e13, axis=1)) < 1e-12
    assert np.allclose(r.point_data["u"], u) and np.array_equal(r.cell_data["region"][0], m.region)


@pytest.mark.parametrize("symmetry", ["y0", "none"])
def test_tip_vertex_and_top_centre_line(symmetry):
    m = gen3.cantilever_mesh3d(symmetry=symmetry, **COARSE)
    validate(m)
    L, a = m.geometry["L"], m.geometry["a"]
    P = m.vertices
    assert np.sum(np.all(P == [L, 0.0, 0.0], axis=1)) == 1
    line = np.flatnonzero((np.abs(P[:, 1]) < 1e-12) & (np.abs(P[:, 2] - a / 2) < 1e-12) & (P[:, 0] >= 0))
    x = np.sort(P[line, 0])
    assert x[0] == 0.0 and x[-1] == L and np.diff(x).max() < 2 * COARSE["h_beam"]
