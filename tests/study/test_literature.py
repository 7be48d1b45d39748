"""runs/literature.toml (docs/literature.md): the elastica reference of a study's rows (maepetsc.study.
reference), its figure, and the study reduced (two fields, 90 degrees, P2 at 0.42 mm, single level)
against direct solves and the elastica."""
import csv
import math
import os

import pytest

from maepetsc.model import config as cfgmod
from maepetsc.model.beam import plane_stress_E
from maepetsc.model.config import ConfigError
from maepetsc.model.elastica import MU0, elastica_at_loads
from maepetsc.solve import petsc
from maepetsc.study import reference, runner as study_runner, spec as study_spec
from maepetsc.study.elastica_figure import normalised_tips
from tests.helpers import ROOT, serial_only
from tests.solve.helpers import driver_tip_mm


def _row(H0, angle=90.0, fm="applied", ux=None, uz=None, **kw):
    r = {"family": "b", "field_model": fm, "dim": 2, "length_mm": 17.2, "thickness_mm": 0.84, "width_mm": None,
         "G_Pa": 303e3, "kappa": 1000.0, "Mr_A_per_m": 114e3, "H0_angle_deg": angle, "H0_A_per_m": H0,
         "tip_ux_mm": ux, "tip_uz_mm": uz, "converged": ux is not None, "tip_angle_deg": None}
    return dict(r, **kw)


def test_rows_get_the_elastica_of_their_beam():
    """The load mu0 Mr H0 A L^2 / EI = 12 mu0 Mr H0 L^2 / (E t^2); the reference is the elastica there,
    mirrored for a field below the axis; zero field is the straight beam; a field along the axis has
    none; the distance |d|/L of the FE tip; the self-field pairs."""
    H = 2e-3 / MU0
    E = plane_stress_E(303e3, 1000.0)
    lam = 12 * MU0 * 114e3 * H * 0.0172 ** 2 / (E * 0.00084 ** 2)
    th, x, z = elastica_at_loads([lam], 90.0)
    assert z[0] == pytest.approx(0.3628, abs=5e-5)                  # the value at 2 mT
    rows = reference.with_elastica([
        _row(H, ux=17.2 * (x[0] - 1) + 0.0172, uz=17.2 * z[0]), _row(-H), _row(0.0, ux=0.0, uz=0.0),
        _row(H, angle=0.0), _row(H, fm="full", ux=-1.0, uz=6.5), _row(H, Mr_A_per_m=-114e3)])
    a, neg, zero, axial, full, rev = rows
    assert a["load"] == pytest.approx(lam, rel=1e-12)
    assert (a["elastica_x_over_L"], a["elastica_z_over_L"]) == pytest.approx((x[0], z[0]), abs=1e-12)
    assert a["elastica_angle_deg"] == pytest.approx(math.degrees(th[0]))
    assert a["elastica_error_over_L"] == pytest.approx(1e-3, rel=1e-9)
    assert (neg["elastica_z_over_L"], neg["elastica_angle_deg"]) == (-a["elastica_z_over_L"], -a["elastica_angle_deg"])
    assert (rev["elastica_z_over_L"], rev["load"]) == (neg["elastica_z_over_L"], a["load"])
    assert (zero["load"], zero["elastica_x_over_L"], zero["elastica_z_over_L"], zero["elastica_error_over_L"]) == \
        (0.0, 1.0, 0.0, 0.0)
    assert axial["elastica_z_over_L"] is None and neg["elastica_error_over_L"] is None
    assert set(reference.ELASTICA_COLUMNS) <= set(neg)               # every column, for results.csv
    assert reference.self_field_pairs(rows) == [(a, full)]
    text = "\n".join(reference.section(rows))
    assert "## Against the hard-magnetic elastica" in text and "not converged" in text
    assert f"{6.5 / 17.2:.4f}" in text                              # the full row's z/L in the pair table


def test_the_figure_draws_fe_points_over_the_curves(tmp_path):
    H = [0.0, 1e3, 5e3]
    rows = []
    for ang in (90.0, 135.0):
        ref = reference.with_elastica([_row(h, angle=ang) for h in H])
        for fm in ("applied", "full"):
            rows += [dict(r, field_model=fm, converged=True, tip_x_over_L=r["elastica_x_over_L"],
                          tip_z_over_L=r["elastica_z_over_L"] * (1.05 if fm == "full" else 1.0)) for r in ref]
    p = normalised_tips(rows + [_row(1e3, angle=0.0)], str(tmp_path / "e.png"))
    assert os.path.getsize(p) > 10_000 and os.path.isfile(tmp_path / "e.pdf")


def test_elastica_study_refuses_other_beams():
    spec = cfgmod.load_toml(os.path.join(ROOT, "runs", "literature.toml"))
    st = study_spec.parse(spec)
    assert st.elastica and len(st.cases) == 8
    for bad, msg in (({"gravity": True}, "gravity"), ({"Mr_angle": 30.0}, "remanence"),
                     ({"dim": 3, "width": 5.0, "corner_radius": 0.2}, "corner_radius")):
        s = dict(spec, cases=[dict(spec["cases"][0], **bad)])
        with pytest.raises(ConfigError, match=f"not an elastica beam: .*{msg}"):
            study_spec.parse(s)
    plain = study_spec.parse(dict(spec, elastica=False, cases=[dict(spec["cases"][0], gravity=True)]))
    assert not plain.elastica


# |FE - elastica| / L of the reduced study's applied rows (P2, h_beam 0.42 mm, 2 cells through the thickness,
# kappa 1000), measured: 0.00091 at 2 mT, 0.00082 at 10 mT (0.0003, 0.0007 with 4 cells: the mesh, then the
# beam's thickness, docs/literature.md). 0.2 % allows 2x that and still fails a 1 % error of the load
# (dz/L = 0.0032 at 2 mT)
ELASTICA_TOL = 2e-3


@serial_only
@pytest.mark.slow
def test_literature_study_reduced(tmp_path):
    spec = cfgmod.load_toml(os.path.join(ROOT, "runs", "literature.toml"))
    cases = [dict(c, h_beam=0.42, path_h_beam=0.0) for c in spec["cases"][:2]]
    spec.update(H0=["0", "2mT", "10mT"], H0_angle=[90.0], cases=cases)
    st = study_spec.parse(spec, source="runs/literature.toml (reduced)")
    info = study_runner.run(st, petsc.init(), output=str(tmp_path))
    assert not info.get("failures")
    with open(tmp_path / "results.csv") as f:
        rows = {(r["case"], round(float(r["H0_A_per_m"]))): r for r in csv.DictReader(f)}
    cases = {c.name: c for c in st.cases}
    H2, H10 = round(2e-3 / MU0), round(1e-2 / MU0)
    for name in cases:
        for h in (H2, H10):
            r = rows[name, h]
            got = [float(r["tip_ux_mm"]), float(r["tip_uz_mm"])]
            assert got == pytest.approx(driver_tip_mm(cases[name].cfg, float(r["H0_A_per_m"])), rel=2e-6, abs=1e-9)
            assert float(r["tip_z_over_L"]) == pytest.approx(got[1] / 17.2, rel=1e-8)
            assert float(r["load"]) == pytest.approx(reference.load_number(114e3, float(r["H0_A_per_m"]), 303e3, 1000.0,
                                                                          17.2, 0.84), rel=1e-8)
    err = {h: float(rows["zhao-applied-a90-extension", h]["elastica_error_over_L"]) for h in (H2, H10)}
    assert max(err.values()) < ELASTICA_TOL, err
    assert float(rows["zhao-applied-a90-extension", 0]["elastica_error_over_L"]) == 0.0
    # the self-field raises the tip at 2 mT: +3.9 % converged (h_beam 0.105 and 0.0525 mm), +5.7 % at 0.21,
    # +9.6 % on this mesh (docs/literature.md); a full case solved as applied gives 0
    za, zf = (float(rows[f"zhao-{m}-a90-extension", H2]["tip_z_over_L"]) for m in ("applied", "full"))
    assert 0.03 < zf / za - 1 < 0.12
    text = (tmp_path / "summary.md").read_text()
    assert "## Against the hard-magnetic elastica" in text and "The self-field effect" in text
    assert os.path.isfile(tmp_path / "figures" / "elastica.png")
