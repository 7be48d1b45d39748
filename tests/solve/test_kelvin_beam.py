"""The default far field (kelvin, R = 2L) on deforming beams: a bilayer of two materials
([[region]]) under the remanence couple against the transformed section, and the paper's
permeable, remanent beam against a converged reference of the far field."""
import numpy as np
import pytest

from maepetsc.model import config, materials
from maepetsc.model.materials import MU0
from maepetsc.solve import quantities
from tests.solve.helpers import L, solved_case

A = 5e-3                                   # beam thickness, m
SILICONE = {"G": materials.G0_Pa, "kappa": materials.KAPPA, "chi0": 0.0, "Mr": 0.0, "rho": 1000.0}   # kg/m^3; no gravity here


def _tip_mm(c, mesh=None):
    case = solved_case(c, mesh=mesh)
    s = quantities.state_summary(case, case.X)
    out = np.array([s.tip_ux_mm, s.tip_uz_mm]), case.materials, case.mesh
    case.destroy()
    return out


def _couple_tip_mm(mats, layers):
    """Small-field tip of a cantilever under the distributed remanence couple of its layers:
    w = m L^3 / (3 EI), m = sum mu0 Mr_i H0 t_i (per unit width, H0 = 1 A/m here) and EI of the
    transformed section (E_i = 9 kappa_i G_i / (3 kappa_i + 1) about the neutral axis); no shear
    deflection (a couple has no force resultant). ``layers``: (z0, z1 in m, material index)."""
    E = [9 * mats[i]["kappa"] * mats[i]["G"] / (3 * mats[i]["kappa"] + 1) for _, _, i in layers]
    t = [z1 - z0 for z0, z1, _ in layers]
    zc = [(z0 + z1) / 2 for z0, z1, _ in layers]
    zn = sum(e * ti * z for e, ti, z in zip(E, t, zc)) / sum(e * ti for e, ti in zip(E, t))
    EI = sum(e * (ti ** 3 / 12 + ti * (z - zn) ** 2) for e, ti, z in zip(E, t, zc))
    m = sum(MU0 * mats[i]["Mr"] * ti for (_, _, i), ti in zip(layers, t))
    return 1e3 * m * L ** 3 / (3 * EI)


def test_bilayer_regions_under_kelvin_match_the_transformed_section():
    """Sample 4 (fitted, chi0 = 0: the remanence couple alone) on a silicone layer ([[region]] z < 0:
    G0, no filler), no gravity, the default far field: the odd part of the tip at +-1 kA/m,
    (w(+H0) - w(-H0)) / 2, against m L^3 / (3 EI) of the transformed section, m the top layer's
    couple. P2 at h_beam 1.25 mm; measured -0.075 %, asserted 0.2 %. Negative control: with the
    region ignored (the one-material beam) the formula's tip is 24 % smaller."""
    H0 = 1e3
    base = dict(sample=4, params="fitted", chi0=0.0, gravity=False, h_beam=1.25, u_degree=2, path_h_beam=0.0)
    region = [dict(SILICONE, z_mm=[-2.5, 0.0])]
    tips, mesh = {}, None
    for sign in (1, -1):
        c = config.validate(dict(base, H0=sign * H0, region=region))
        assert c.far_field == "kelvin" and c.radius == pytest.approx(2 * L * 1e3)
        t, mats, mesh = _tip_mm(c, mesh)
        tips[sign] = t[1]
    # material 0: the beam's (sample 4), 1: the region's (silicone)
    assert len(mats) == 2 and mats[1]["Mr"] == 0.0 and mats[0]["Mr"] == 35e3 and mats[0]["G"] > 4 * mats[1]["G"]
    ref = H0 * _couple_tip_mm(mats, [(-A / 2, 0.0, 1), (0.0, A / 2, 0)])
    assert tips[1] > 0 > tips[-1]
    w = 0.5 * (tips[1] - tips[-1])
    print(f"bilayer under kelvin: {w:.6g} mm, transformed section {ref:.6g} mm, error {w / ref - 1:.2e}")
    assert abs(w / ref - 1) < 2e-3, (w, ref, tips)
    one = H0 * _couple_tip_mm([mats[0]], [(-A / 2, A / 2, 0)])       # the region ignored
    assert abs(one / ref - 1) > 0.15, (one, ref)


def _circle_tips_mm(radius_mm, tmp_path):
    """Sample 4 (fitted: permeable and remanent) at +40 kA/m with gravity, P1 at h_beam 1.25 mm, in the
    air disc of ``radius_mm`` (the default far field's mesh, written and read back as a user mesh):
    (tip of the generated default-far-field case, tip on the same physical mesh with the Kelvin image
    disc, tip with psi = 0 and u = 0 on the circle: a circular box)."""
    base = dict(sample=4, params="fitted", H0=40e3, h_beam=1.25, path_h_beam=0.0)
    gen = config.validate(dict(base, far_field="kelvin", radius=radius_mm))
    case = solved_case(gen)
    s = quantities.state_summary(case, case.X)
    tip = np.array([s.tip_ux_mm, s.tip_uz_mm])
    from maepetsc.fem import meshio_io

    path = tmp_path / f"disc{radius_mm:g}.msh"
    meshio_io.write_mesh(case.mesh, path)
    case.destroy()
    user = {k: v for k, v in base.items() if k != "h_beam"}
    out = [tip]
    for ff in ("kelvin", "box"):
        c = config.validate(dict(user, mesh=str(path), mesh_unit="m", far_field=ff))
        out.append(_tip_mm(c)[0])
    return out


def test_default_kelvin_is_the_limit_of_circular_boxes(tmp_path):
    """The paper's beam (sample 4 fitted, +40 kA/m, gravity: 5.5 mm tip, permeable and remanent) in
    the default far field (kelvin, R = 2L) against psi = 0 on the same circle (a circular box). On
    the identical mesh the circular box's tip differs from kelvin's by its truncation, which falls
    like R^-2 (psi = 0 on the circle adds to a dipole's field a uniform one, p / R^2): at R = 2L and
    4L the differences (measured 0.1448 and 0.0357 mm, 2.6 % and 0.65 % of the tip) must be in the
    ratio 4 if kelvin is the infinite exterior; the higher multipoles add R^-4 terms (R = L, 2L, 4L:
    ratios 4.34 and 4.06). Measured 4.06, asserted 3.75 - 4.4: a kelvin tip off the limit by 0.07 %
    of the tip (0.004 mm) moves the ratio out. The two radii's kelvin tips differ by their air
    meshes (measured 0.09 %; 0.44 % between R = L and 2L at this coarse beam mesh), asserted 0.5 %.
    The generated default case and its mesh read back with kelvin are the same solve (1e-9)."""
    tips = {R: _circle_tips_mm(R, tmp_path) for R in (120.0, 240.0)}
    for R, (gen, kel, box) in tips.items():
        assert np.abs(gen - kel).max() < 1e-9 * abs(kel[1]), (R, gen, kel)
        print(f"R = {R:g} mm: kelvin {kel}, circular box {box}, difference {box[1] - kel[1]:.5g} mm")
    d = {R: tips[R][2][1] - tips[R][1][1] for R in tips}
    ratio = d[120.0] / d[240.0]
    print(f"truncation ratio R = 2L / R = 4L: {ratio:.4f}")
    assert 3.75 < ratio < 4.4, (ratio, d)
    k120, k240 = tips[120.0][1][1], tips[240.0][1][1]
    assert abs(k120 / k240 - 1) < 5e-3, (k120, k240)
    assert d[120.0] > 0.01 * abs(k120), d
