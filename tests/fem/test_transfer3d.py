"""States across 3D meshes (maepetsc.fem.transfer.interpolate_raw3d, locate_tet): a field linear
in (x, y, z) moves exactly from one tetrahedral mesh to another, P1 or P2 on either side."""
import numpy as np
import pytest

from maepetsc.fem import generate3d
from maepetsc.fem.spaces import build_spaces
from maepetsc.fem.transfer import interpolate_raw3d, locate_tet

BOX = dict(d_left=0.02, d_right=0.02, d_z=0.02, corner_radius=0.0)


@pytest.fixture(scope="module")
def meshes():
    return (generate3d.cantilever_mesh3d(h_beam=5e-3, h_far=0.02, **BOX),
            generate3d.cantilever_mesh3d(h_beam=2.5e-3, h_far=0.015, **BOX))


def linear(X):
    """u (3 components) and psi, each linear in (x, y, z)."""
    x, y, z = X.T
    return np.column_stack([1 + 2 * x - y, 3 * z + x, 0.5 - y, 2 * x + y + z])


def raw_of(spaces, mesh, f):
    nv = spaces.n_vertices
    raw = np.zeros(spaces.fixed.size)
    v = f(mesh.points[:nv])
    for c in range(3):
        raw[c:3 * nv:3] = v[:, c]
    raw[spaces.psi_offset:spaces.psi_offset + nv] = v[:, 3]
    return raw


@pytest.mark.parametrize("src_degree, dst_degree", [(1, 2), (2, 2), (2, 1)])
def test_linear_field_moves_exactly(meshes, src_degree, dst_degree):
    a, b = meshes
    sa, sb = build_spaces(a, air="extension", u_degree=src_degree), build_spaces(b, air="extension",
                                                                                  u_degree=dst_degree)
    out = interpolate_raw3d(a, raw_of(sa, a, linear), sa.n_vertices, b, sb)
    nv, ne = sb.n_vertices, sb.n_edges
    want = linear(b.points[:nv])
    u = np.column_stack([out[c:3 * nv:3] for c in range(3)])
    free_u = ~sb.fixed[:3 * nv].reshape(nv, 3)
    po = sb.psi_offset
    free_psi = ~sb.fixed[po:po + nv]
    assert free_u.sum() > 100 and free_psi.sum() > 100
    assert np.abs(u - want[:, :3])[free_u].max() < 1e-12
    assert np.abs(out[po:po + nv] - want[:, 3])[free_psi].max() < 1e-12
    # edge nodes: the mean of their edge's vertices (exact for a linear field)
    mid = linear(0.5 * (b.points[sb.edges[:, 0]] + b.points[sb.edges[:, 1]]))
    free_e = ~sb.fixed[po + nv:po + nv + ne]
    assert np.abs(out[po + nv:po + nv + ne] - mid[:, 3])[free_e].max() < 1e-12
    assert np.all(out[sb.fixed] == 0.0)


def test_locate_outside_and_inside(meshes):
    a, _ = meshes
    P = a.points[:a.n_vertices]
    centroids = P[a.cells].mean(axis=1)[:50]
    cell, lam = locate_tet(P, a.cells, np.vstack([centroids, [[1.0, 1.0, 1.0]]]))
    assert cell[-1] == -1 and np.all(lam[-1] == 0.0)
    assert np.all(cell[:-1] == np.arange(50))
    assert np.allclose(lam[:-1], 0.25)
