"""Several materials: [[region]] boxes (layers, segments) and user mesh groups."""
import numpy as np
import pytest

from maepetsc.fem import meshio_io, mesh as meshmod
from maepetsc.model import config, materials
from maepetsc.solve import quantities
from tests.solve.helpers import PETSc, solved_case
from tests.helpers import assert_partitioned

# the common actuator: MAE (sample 4 formula) on pure silicone (the matrix: G0, no filler), no field;
# densities scaled down to keep the sag in the linear range
SILICONE = {"G": materials.G0_Pa, "kappa": materials.KAPPA, "chi0": 0.0, "Mr": 0.0, "rho": "1kg/m3"}
BILAYER = [{"z_mm": [0.0, 2.5], "sample": 4, "params": "formula", "Mr": 0.0, "rho": "3kg/m3"}]


def _summary(c, **kw):
    case = solved_case(c, **kw)
    return case, quantities.state_summary(case, case.X).as_dict()


def _layered_formula_mm(c, layers):
    """Small-load sag of a layered cantilever: w L^4 / (8 EI) with the transformed-section EI
    (E_i = 9 kappa_i G_i / (3 kappa_i + 1) about the neutral axis) plus the Timoshenko shear
    term w L^2 / (2 k sum G_i t_i), k = 5/6; layers: (z0, z1 in m, SI material)."""
    L = c["length"] * 1e-3
    E = [9 * m["kappa"] * m["G"] / (3 * m["kappa"] + 1) for _, _, m in layers]
    t = [z1 - z0 for z0, z1, _ in layers]
    zc = [(z0 + z1) / 2 for z0, z1, _ in layers]
    zn = sum(e * ti * z for e, ti, z in zip(E, t, zc)) / sum(e * ti for e, ti in zip(E, t))
    EI = sum(e * (ti ** 3 / 12 + ti * (z - zn) ** 2) for e, ti, z in zip(E, t, zc))
    w = 9.81 * sum(m["rho"] * ti for (_, _, m), ti in zip(layers, t))
    GA = 5 / 6 * sum(m["G"] * ti for (_, _, m), ti in zip(layers, t))
    return -1e3 * (w * L ** 4 / (8 * EI) + w * L ** 2 / (2 * GA))


def _bilayer_cfg(h):
    return config.validate(dict(SILICONE, sample=1, H0=0.0, h_beam=h, u_degree=2, path_h_beam=0.0,
                                box=[30.0, 30.0, 45.0], region=BILAYER))


def test_bilayer_sag_matches_the_transformed_section():
    """Silicone (bottom) under MAE (top), gravity only: the sag against the transformed-section
    rigidity with the shear term. Measured (P2): -0.54 % at h_beam 1.25 mm, -0.44 % at 0.625 mm
    (beam theory's own error remains: the homogeneous beam is 0.56 % off at 1 mm)."""
    c = _bilayer_cfg(1.25)
    case, s = _summary(c)
    mats = case.materials
    assert len(mats) == 2 and mats[1]["G"] > 4 * mats[0]["G"]
    layers = [(-2.5e-3, 0.0, mats[0]), (0.0, 2.5e-3, mats[1])]
    ref = _layered_formula_mm(c, layers)
    err = s["tip_uz_mm"] / ref - 1
    print(f"bilayer sag {s['tip_uz_mm']:.6g} mm, transformed section {ref:.6g} mm, error {err:.2e}")
    assert abs(err) < 0.01, (s["tip_uz_mm"], ref)
    # negative control: the mean modulus over the thickness (no neutral-axis shift) is 40 % stiffer
    mean = dict(mats[1], G=(mats[0]["G"] + mats[1]["G"]) / 2, rho=(mats[0]["rho"] + mats[1]["rho"]) / 2)
    wrong = _layered_formula_mm(c, [(-2.5e-3, 2.5e-3, mean)])
    assert abs(s["tip_uz_mm"] / wrong - 1) > 0.2
    case.destroy()


def test_equal_materials_equal_one_material():
    """Two regions of the same material on the same mesh = the one-material beam, to 1e-10."""
    base = dict(sample=4, params="fitted", H0=-20e3, h_beam=1.25, box=[20.0, 20.0, 30.0], Mr_angle=20.0,
                path_h_beam=0.0)
    two = config.validate(dict(base, region=[{"x_mm": [0.0, 30.0], "z_mm": [0.0, 2.5], "sample": 4,
                                              "params": "fitted"}]))
    ca, a = _summary(two)
    assert ca.rows.n_rows == 2
    cb, b = _summary(config.validate(base), mesh=ca.mesh)
    for k in ("tip_ux_mm", "tip_uz_mm", "energy_J_per_m"):
        assert abs(a[k] - b[k]) <= 1e-10 * abs(b[k]), (k, a[k], b[k])
    ca.destroy()
    cb.destroy()


def test_regions_with_the_kelvin_far_field():
    """[[region]] lines with far_field = 'kelvin': the patched beam inside the air disc (its outer
    boundary the circle), and two regions of one material = the one-material beam on that mesh."""
    base = dict(sample=4, params="fitted", H0=-20e3, h_beam=1.25, far_field="kelvin", radius=40.0,
                path_h_beam=0.0)
    two = config.validate(dict(base, region=[{"x_mm": [0.0, 30.0], "z_mm": [0.0, 2.5], "sample": 4,
                                              "params": "fitted"}]))
    ca, a = _summary(two)
    m = ca.mesh
    r = np.hypot(m.points[m.facets["outer"].ravel(), 0] - 30e-3, m.points[m.facets["outer"].ravel(), 1])
    assert np.allclose(r, 40e-3, rtol=1e-9), (r.min(), r.max())
    cb, b = _summary(config.validate(base), mesh=ca.mesh)
    for k in ("tip_ux_mm", "tip_uz_mm", "energy_J_per_m"):
        assert abs(a[k] - b[k]) <= 1e-10 * abs(b[k]), (k, a[k], b[k])
    ca.destroy()
    cb.destroy()


def test_region_boundaries_are_mesh_lines():
    c = config.validate(dict(h_beam=1.25, box=[20.0, 20.0, 30.0],
                             region=[{"x_mm": [12.3, 40.0], "z_mm": [-1.1, 2.5], "G": 1e6}]))
    from maepetsc.fem.meshing import make_mesh

    m = make_mesh(c.mesh_spec, PETSc.COMM_WORLD.tompi4py())
    p = m.points[m.cells[m.region == meshmod.BEAM]]
    for k, v in ((0, 12.3e-3), (0, 40e-3), (1, -1.1e-3)):
        assert not ((p[:, :, k].min(axis=1) < v - 1e-12) & (p[:, :, k].max(axis=1) > v + 1e-12)).any()


def test_user_mesh_groups_map_to_materials(tmp_path):
    """A user mesh with groups beam, beam_2 and [[region]] group = 'beam_2': the same solution
    as the generated mesh with the region's box (the same points and cells)."""
    box_cfg = config.validate(dict(SILICONE, sample=1, H0=0.0, h_beam=1.25, path_h_beam=0.0,
                                   box=[20.0, 20.0, 30.0], region=BILAYER))
    ca, a = _summary(box_cfg)
    m = ca.mesh
    top = (m.region == meshmod.BEAM) & (m.points[m.cells].mean(axis=1)[:, 1] > 0)
    grouped = meshmod.Mesh(m.points, m.cells, m.region, m.facets, top.astype(np.int8), ("beam", "beam_2"))
    path = tmp_path / "bilayer.msh"
    meshio_io.write_mesh(grouped, path)
    back = meshio_io.read_mesh(path)
    assert back.group_names == ("beam", "beam_2") and np.array_equal(back.beam_group, grouped.beam_group)
    reg = [dict(BILAYER[0], group="beam_2")]
    reg[0].pop("z_mm")
    c = config.validate(dict(SILICONE, sample=1, H0=0.0, mesh=str(path), region=reg))
    cb, b = _summary(c)
    assert abs(a["tip_uz_mm"] / b["tip_uz_mm"] - 1) < 1e-10, (a["tip_uz_mm"], b["tip_uz_mm"])
    ca.destroy()
    cb.destroy()
    # a group without a material is refused, and a region naming a group the mesh lacks
    from maepetsc.fem.meshing import make_mesh

    with pytest.raises(config.ConfigError, match="mesh group 'beam_2' has no material"):
        make_mesh(config.validate(dict(mesh=str(path))).mesh_spec, PETSc.COMM_WORLD.tompi4py())
    bad = config.validate(dict(mesh=str(path), region=reg + [{"group": "beam_3", "G": 1e6}]))
    with pytest.raises(config.ConfigError, match="'beam_3'"):
        make_mesh(bad.mesh_spec, PETSc.COMM_WORLD.tompi4py())


@pytest.mark.mpi
def test_layered_beam_one_and_two_ranks_agree(comm):
    c = config.validate(dict(sample=4, H0=20e3, h_beam=1.25, box=[20.0, 20.0, 30.0], path_h_beam=0.0,
                             region=[{"z_mm": [-2.5, 0.0], "G": 4e5, "Mr": 0.0, "chi0": 0.0, "rho": 1100.0}]))
    world, a = _summary(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_, b = _summary(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    for k in ("tip_ux_mm", "tip_uz_mm"):
        assert abs(a[k] / b[k] - 1) < 1e-8, (k, a[k], b[k], comm.size)
    world.destroy()
    self_.destroy()
