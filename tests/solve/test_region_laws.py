"""Per-region elastic laws (``[[region]] law = ..., C20 = ...``; docs/material-laws.md): the
tables' checks, the study hash, a region of the run's law against the global solve, two laws
against the uniform beams, 1 vs 2 ranks and the assembled Taylor test with mixed laws."""
import subprocess
import sys

import pytest

from kernels.constants import LAW_NAMES, N_PARAMS_FULL, P_L1, P_L2, P_LAW
from maepetsc.model import config
from maepetsc.solve.problem import Cantilever
from maepetsc.study import spec
from tests.helpers import ROOT, assert_partitioned
from tests.solve.helpers import PETSc, assembled_taylor_orders, cfg, solved_case, tip_uz_mm

LOWER, UPPER = [-2.5, 0.0], [0.0, 2.5]
YEOH = dict(law="yeoh", C20=1.7e6, C30=0.0)        # C20/G = 1 for sample 4 fitted (G = 1.7 MPa)
GENT = dict(law="gent", Jm=0.5)


@pytest.mark.parametrize("region, message", [
    ({"law": "yeo"}, "region[0].law = 'yeo': did you mean 'yeoh'?"),
    ({"law": "hooke"}, "region[0].law = 'hooke': allowed are peng-landel, mooney-rivlin, yeoh, gent"),
    ({"law": "yeoh", "C20": 1e5}, "region[0].law = 'yeoh' needs C20 and C30 (Pa): region[0].C30 is not given"),
    ({"C20": 1e5}, "region[0].C20 = 100000.0: a region's shape parameter needs its own law"),
    ({"law": "gent", "Jm": 2.0, "C01": 1e4}, "region[0].C01 = 10000.0 is a parameter of law = 'mooney-rivlin'"),
    ({"law": "gent", "Jm": -1.0}, "region[0]: gent: Jm = -1.0 must be > 0 (at G = 1.7e+06 Pa)"),
    ({"law": "gent", "Jm": "2kPa"}, "region[0].Jm = '2kPa': expected a finite number (dimensionless)"),
    ({"law": "yeoh", "C20": "1 furlong", "C30": 0.0}, "region[0].C20 = '1 furlong'"),
    ({"law": "yeoh", "C20": -1e5, "C30": 0.0}, "region[0]: yeoh: C20/G = -0.0588"),
    ({"law": "mooney-rivlin", "C01": 0.1}, "region[0]: C01 = 0.1 Pa is below 0.0001 G"),
    ({"law": "mooney-rivlin", "C01": 6e5, "G": 1e6}, "C01/G = 0.6 must be in [0, 0.5]"),   # its own G
    ({"law": "mooney-rivlin", "C01": 6e5, "sample": 1}, "(at G = 438"),                        # its sample's G
])
def test_bad_region_law_keys_are_refused_in_one_line(region, message):
    with pytest.raises(config.ConfigError) as e:
        config.validate(dict(sample=4, params="fitted", region=[dict(region, z_mm=LOWER)]))
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_bad_region_law_from_the_command_line_is_one_line_exit_2(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('sample = 4\n[[region]]\nz_mm = [-2.5, 0.0]\nlaw = "gent"\n')
    r = subprocess.run([sys.executable, "-m", "maepetsc", "solve", str(f), "-o", str(tmp_path / "out")], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "region[0].law = 'gent' needs Jm" in lines[0], r.stderr


def test_region_laws_are_in_the_study_hash_and_only_when_given():
    base = dict(sample=4, params="fitted", h_beam=1.0)
    plain = config.validate(dict(base, region=[{"z_mm": LOWER, "G": 1e6}]))
    assert set(plain.region[0]) == {"sample", "params", "G", "x_mm", "z_mm"}        # no law keys added
    hashes = {spec.settings_hash(config.validate(dict(base, region=[{"z_mm": LOWER, "G": 1e6, **law}])).to_dict(),
                                 [0.0]) for law in ({}, {"law": "peng-landel"}, YEOH, dict(YEOH, C20=1.6e6), GENT)}
    assert len(hashes) == 5


def _tip(c, mesh):
    case = solved_case(c, mesh=mesh)
    t = tip_uz_mm(case)
    case.destroy()
    return t


def test_a_region_of_the_runs_law_is_the_global_solve():
    """Yeoh in both halves as [[region]] tables = Yeoh as the run's law (same mesh): tips to 1e-10;
    and a Peng-Landel region in a Yeoh run = a Yeoh region in a Peng-Landel run's other half."""
    base = dict(sample=4, params="fitted", h_beam=1.25, u_degree=2, H0=-40e3)
    regions = cfg(**base, region=[dict(z_mm=LOWER, **YEOH), dict(z_mm=UPPER, **YEOH)])
    case = solved_case(regions)
    assert set(case.asm.params[:, P_LAW]) == {0.0, LAW_NAMES.index("yeoh")}      # the air: the run's row
    t_regions, mesh = tip_uz_mm(case), case.mesh
    t_global = _tip(cfg(**base, **YEOH), mesh)
    assert t_regions == pytest.approx(t_global, rel=1e-10, abs=0), (t_regions, t_global)
    a = _tip(cfg(**base, **YEOH, region=[dict(z_mm=UPPER, law="peng-landel")]), mesh)
    b = _tip(cfg(**base, region=[dict(z_mm=LOWER, **YEOH)]), mesh)
    assert a == pytest.approx(b, rel=1e-10, abs=0), (a, b)
    assert abs(a / t_global - 1) > 1e-3                      # and differs from the uniform beam
    case.destroy()


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
def test_two_laws_lie_between_the_uniform_beams():
    """Sample 4 fitted at -40 kA/m, on one mesh (P2, h_beam 1.25 mm): Yeoh C20 = G and Gent
    Jm = 0.5 both stiffen the beam (measured tips: Peng-Landel -22.541 mm, Yeoh -22.258, Gent
    -22.395); a beam of Yeoh below and Gent above (-22.331) and the layers swapped (-22.321) lie
    strictly between the two uniform beams (asserted: not within 5 % of the gap of either)."""
    base = dict(sample=4, params="fitted", h_beam=1.25, u_degree=2, H0=-40e3)
    mixed_cfg = cfg(**base, region=[dict(z_mm=LOWER, **YEOH), dict(z_mm=UPPER, **GENT)])
    case = solved_case(mixed_cfg)
    mixed, mesh = tip_uz_mm(case), case.mesh
    codes = sorted(set(case.asm.params[:, P_LAW]))
    assert codes == [0, LAW_NAMES.index("yeoh"), LAW_NAMES.index("gent")]
    tips = {name: _tip(cfg(**base, **kw), mesh) for name, kw in (("pl", {}), ("yeoh", YEOH), ("gent", GENT))}
    swapped = _tip(cfg(**base, region=[dict(z_mm=LOWER, **GENT), dict(z_mm=UPPER, **YEOH)]), mesh)
    print({**tips, "mixed": mixed, "swapped": swapped})
    assert abs(tips["yeoh"]) < abs(tips["pl"]) and abs(tips["gent"]) < abs(tips["pl"]), tips
    lo, hi = sorted((abs(tips["yeoh"]), abs(tips["gent"])))
    gap = hi - lo
    assert gap > 1e-3 * hi, tips                                     # the two laws are told apart
    for t in (mixed, swapped):
        assert lo + 0.05 * gap < abs(t) < hi - 0.05 * gap, (t, tips)
    case.destroy()


@pytest.mark.mpi
def test_mixed_laws_one_and_two_ranks_agree(comm):
    c = cfg(sample=4, params="fitted", h_beam=1.25, H0=-20e3, region=[dict(z_mm=LOWER, **YEOH),
                                                                      dict(z_mm=UPPER, **GENT)])
    world = solved_case(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a, b = tip_uz_mm(world), tip_uz_mm(self_)
    assert abs(a / b - 1) < 1e-8, (a, b, comm.size)


@pytest.mark.mpi
@pytest.mark.parametrize("u_degree", [1, 2])
def test_assembled_jacobian_with_mixed_laws_is_the_derivative_of_the_residual(u_degree, comm):
    """Four x-segments with the four laws (shape moduli of each relative to its own G) and a
    Mooney-Rivlin run law elsewhere: every law's code and parameters are in the table, and the
    assembled Jacobian is the residual's derivative (second-order Taylor remainders)."""
    segs = [dict(x_mm=[0.0, 15.0], law="peng-landel"), dict(x_mm=[15.0, 30.0], G=1e6, **dict(YEOH, C20=-2e4, C30=2e4)),
            dict(x_mm=[30.0, 45.0], **GENT), dict(x_mm=[45.0, 60.0], z_mm=LOWER, law="mooney-rivlin", C01=3e5)]
    c = cfg(sample=4, params="fitted", h_beam=2.5, box=[10.0, 10.0, 10.0], u_degree=u_degree,
            law="mooney-rivlin", C01=2e5, region=segs)
    case = Cantilever(c, PETSc)
    assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
    case.set_load(1.0, -30e3)
    p = case.asm.params
    assert p.shape[1] == N_PARAMS_FULL
    G = config.material(c)["G"]
    rows = {(int(r[P_LAW]), round(r[P_L1], 12), round(r[P_L2], 12)) for r in p}
    expect = {(0, 0.0, 0.0), (2, round(-2e4 / 1e6, 12), round(2e4 / 1e6, 12)), (3, 0.5, 0.0),
              (1, round(3e5 / G, 12), 0.0), (1, round(2e5 / G, 12), 0.0)}
    assert rows == expect, rows
    orders, errs = assembled_taylor_orders(case, False)
    assert min(orders) > 1.9, (orders, errs)
    case.destroy()
