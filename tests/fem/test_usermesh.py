"""maepetsc.fem.usermesh.generated_equivalent: a mesh file of the generator's box is recognised
(its box and beam cell size), any other domain is not."""
import pytest

from maepetsc.fem import usermesh
from maepetsc.fem.generate2d import cantilever_mesh
from maepetsc.fem.meshio_io import write_mesh

L, A = 0.06, 0.005


@pytest.mark.parametrize("h, box, structured", [(1e-3, (0.06, 0.06, 0.09), True),
                                                 (1.25e-3, (0.02, 0.03, 0.045), True),
                                                 (1.25e-3, (0.02, 0.02, 0.03), False)])
def test_a_generated_box_mesh_is_recognised(tmp_path, h, box, structured):
    m = cantilever_mesh(h_beam=h, d_left=box[0], d_right=box[1], d_z=box[2], structured_beam=structured)
    write_mesh(m, tmp_path / "m.msh")
    src = usermesh.read(str(tmp_path / "m.msh"), None, L, A).source
    assert src["box_mm"] == pytest.approx([b * 1e3 for b in box], rel=1e-12)
    assert src["h_beam_mm"] == pytest.approx(h * 1e3, rel=1e-12)


def test_other_domains_are_not(tmp_path):
    disc = cantilever_mesh(h_beam=2.5e-3, outer_radius=0.12)
    assert usermesh.generated_equivalent(disc, L, A) is None
    magnet = cantilever_mesh(h_beam=2.5e-3, magnets=[(0.065, -0.005, 0.075, 0.005)])
    assert usermesh.generated_equivalent(magnet, L, A) is None
    box = cantilever_mesh(h_beam=2.5e-3)
    assert usermesh.generated_equivalent(box, L, A) is not None
    cut = type(box)(box.points, box.cells[1:], box.region[1:], box.facets)   # a hole in the air
    assert usermesh.generated_equivalent(cut, L, A) is None
