"""The 3D mesh's parts for the physics options: interior planes x = const, z = const of the beam
(remanence segments, material regions) and magnet boxes in the air (maepetsc.fem.generate3d)."""
import numpy as np
import pytest

from maepetsc.fem.generate3d import cantilever_mesh3d
from maepetsc.fem.mesh import AIR, BEAM, MAGNET
from maepetsc.fem.meshio_io import write_mesh
from maepetsc.fem.spaces import build_spaces
from maepetsc.fem.validate import validate

KW = dict(L=0.02, a=0.004, b=0.006, d_left=0.01, d_right=0.01, d_z=0.012, h_beam=2e-3, h_far=5e-3)


def _straddling(m, axis, value):
    """Beam cells with vertices strictly on both sides of the plane x_axis = value."""
    P = m.points[m.cells[m.region == BEAM]][:, :, axis] - value
    return int(np.sum((P.max(axis=1) > 1e-12) & (P.min(axis=1) < -1e-12)))


@pytest.mark.parametrize("symmetry, r", [("y0", 0.0), ("none", 1e-3)])
def test_interior_planes_are_mesh_faces(symmetry, r):
    """No beam cell crosses a segment or region plane (nor the mid plane z = 0 added with them);
    the beam's volume is that of the unsplit beam (sharp edges); without planes (negative control) cells cross."""
    planes = [(0, 0.007), (0, 0.012), (2, 0.001), (2, 0.0)]
    m = cantilever_mesh3d(**KW, corner_radius=r, symmetry=symmetry, x_lines=[0.007, 0.012], z_lines=[0.001])
    validate(m)
    assert all(_straddling(m, ax, v) == 0 for ax, v in planes)
    plain = cantilever_mesh3d(**KW, corner_radius=r, symmetry=symmetry)
    vol = lambda mm: mm.cell_measures()[mm.region == BEAM].sum()
    # sharp: the same box; rounded: the arcs' polygons differ (the planes add vertices on them)
    assert vol(m) == pytest.approx(vol(plain), rel=1e-9 if r == 0 else 1e-2)
    assert sum(_straddling(plain, ax, v) for ax, v in planes) > 0


def test_magnet_boxes_in_the_air():
    """Two boxes (x0, z0, x1, z1, width): their cells fill exactly the box (a half model: y >= 0), they
    are region MAGNET with their index, the mesh validates, their nodes' u is fixed; write_mesh
    refuses the mesh (a 3D file has no magnet groups)."""
    boxes = [(0.012, -0.009, 0.018, -0.005, 0.008), (0.002, 0.004, 0.006, 0.007, 0.004)]
    m = cantilever_mesh3d(**KW, corner_radius=0.0, magnets=boxes)
    validate(m)
    assert m.magnet_names == ("magnet_0", "magnet_1")
    assert np.array_equal(m.region == MAGNET, m.magnet >= 0)
    for k, (x0, z0, x1, z1, w) in enumerate(boxes):
        sel = m.magnet == k
        P = m.points[m.cells[sel]]
        assert m.cell_measures()[sel].sum() == pytest.approx((x1 - x0) * (z1 - z0) * w / 2, rel=1e-9)
        assert np.allclose([P[..., 0].min(), P[..., 0].max(), P[..., 1].max(), P[..., 2].min(), P[..., 2].max()],
                           [x0, x1, w / 2, z0, z1])
    sp = build_spaces(m)
    assert sp.fixed[sp.u_dofs(np.unique(m.cells[m.region == MAGNET]))].all()
    free_air = np.unique(m.cells[m.region == AIR])
    assert not sp.fixed[sp.u_dofs(free_air)].all()
    with pytest.raises(ValueError, match="no magnet groups"):
        write_mesh(m, "unused.msh")
    with pytest.raises(ValueError, match="not inside the air box"):
        cantilever_mesh3d(**KW, magnets=[(0.012, -0.02, 0.018, -0.005, 0.008)])
