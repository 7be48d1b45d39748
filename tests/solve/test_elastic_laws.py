"""The elastic law of a run (``law``, ``C01``, ``C20``, ``C30``, ``Jm``; docs/material-laws.md):
the keys' checks, the law's columns reaching the assembled residual and Jacobian, and solves
against Peng-Landel's where the laws must agree (small strain, a law that reduces to it)."""
import numpy as np
import pytest

from kernels.constants import N_PARAMS_FULL, P_L1, P_LAW
from maepetsc.model import config
from maepetsc.solve.problem import Cantilever
from tests.helpers import assert_partitioned
from tests.solve.helpers import PETSc, assembled_taylor_orders, cfg, solved_case, tip_uz_mm


@pytest.mark.parametrize("keys, message", [
    ({"law": "yeoh", "C20": 1e4}, "law = 'yeoh' needs C20 and C30 (Pa): C30 is not given"),
    ({"law": "gent"}, "needs Jm"),
    ({"C01": 1e4}, "C01 = 10000.0 is a parameter of law = 'mooney-rivlin', not of law = 'peng-landel'"),
    ({"law": "yeoh", "C20": 1e4, "C30": 1e3, "Jm": 30}, "Jm = 30.0 is a parameter of law = 'gent'"),
    ({"law": "mooney-rivlin", "C01": 2e6}, "must be in [0, 0.5]"),
    ({"law": "mooney-rivlin", "C01": 1e5, "region": [{"z_mm": [-2.5, 0.0], "G": 1e5}]}, "at G = 100000 Pa"),
    ({"law": "gent", "Jm": 0.0}, "Jm = 0.0 must be > 0"),
    ({"law": "hooke"}, "hooke"),
])
def test_bad_law_keys_are_refused_in_one_line(keys, message):
    with pytest.raises(config.ConfigError) as e:
        config.validate(keys)
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_the_law_columns_reach_the_parameter_table():
    """C01 relative to each row's own G: a region with G/2 has twice the ratio; Peng-Landel rows
    stay 7 columns (the default run's table is the same array as before)."""
    c = cfg(sample=4, params="fitted", h_beam=2.5, law="mooney-rivlin", C01=1e4,
            region=[{"z_mm": [-2.5, 0.0], "G": 0.5 * config.material(cfg(sample=4, params="fitted"))["G"]}])
    case = Cantilever(c, PETSc)
    case.set_load(1.0, -30e3)
    p = case.asm.params
    G = config.material(c)["G"]
    assert p.shape[1] == N_PARAMS_FULL and set(p[:, P_LAW]) == {1.0}
    assert sorted(p[:, P_L1]) == pytest.approx(sorted([1e4 / G, 2e4 / G]), rel=1e-14)
    plain = Cantilever(cfg(sample=4, params="fitted", h_beam=2.5), PETSc)
    plain.set_load(1.0, -30e3)
    assert plain.asm.params.shape[1] == 7


@pytest.mark.mpi
@pytest.mark.parametrize("law", [dict(law="mooney-rivlin", C01=2e5), dict(law="yeoh", C20=-2e4, C30=2e4),
                                 dict(law="gent", Jm=3.0)], ids=["mooney-rivlin", "yeoh", "gent"])
def test_assembled_jacobian_with_a_law_is_the_derivative_of_the_residual(law, comm):
    c = cfg(sample=4, params="fitted", h_beam=2.5, box=[10.0, 10.0, 10.0], u_degree=2, **law)
    case = Cantilever(c, PETSc)
    assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
    case.set_load(1.0, -30e3)
    orders, errs = assembled_taylor_orders(case, False)
    assert min(orders) > 1.9, (orders, errs)


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
def test_laws_agree_at_small_strain_and_differ_at_large():
    """Under gravity alone (a 5.4 mm sag of sample 4, fitted, bending strains of a few percent)
    every law has the small-strain modulus G: tips within 0.1 % of Peng-Landel's (measured: Yeoh
    C20 = 100 kPa -5e-5, Gent Jm = 2 -1e-4); at -40 kA/m (22.5 mm) Yeoh with C20 > 0 stiffens and
    Gent with a small Jm more (-0.07 %, -0.63 % at Jm = 0.5): their tips are smaller, in that
    order. Mooney-Rivlin with C01 = 0 is Peng-Landel through the general code path: same tip to 1e-9."""
    base = dict(sample=4, params="fitted", h_beam=1.0, u_degree=2)
    sag = {name: tip_uz_mm(solved_case(cfg(**base, H0=0.0, **kw))) for name, kw in
           (("pl", {}), ("yeoh", dict(law="yeoh", C20=1e5, C30=0.0)), ("gent", dict(law="gent", Jm=2.0)))}
    for name in ("yeoh", "gent"):
        assert sag[name] == pytest.approx(sag["pl"], rel=1e-3), sag
    big = {name: tip_uz_mm(solved_case(cfg(**base, H0=-40e3, **kw))) for name, kw in
           (("pl", {}), ("mr0", dict(law="mooney-rivlin", C01=0.0)), ("yeoh", dict(law="yeoh", C20=1e5, C30=0.0)),
            ("gent", dict(law="gent", Jm=0.5)))}
    assert big["mr0"] == pytest.approx(big["pl"], rel=1e-9, abs=0), big
    assert abs(big["gent"]) < abs(big["yeoh"]) < abs(big["pl"]), big
    assert np.isfinite(list(big.values())).all()
