"""The 3D kernel throughput benchmark: the function and ``bench kernels3d``."""
import json

import numpy as np

import pytest
from tests.helpers import run_cli

from maepetsc.bench.kernels_3d import bench_kernels_3d


def test_bench_kernels_3d():
    for d in (1, 2):
        r = bench_kernels_3d(u_degree=d, n_elements=300, repeats=1)
        assert r["elements_per_second"] > 0 and r["dofs_per_cell"] == (22 if d == 1 else 40)
        assert r["quadrature_points"] == (4 if d == 1 else 14)
    with pytest.raises(ValueError):
        bench_kernels_3d(u_degree=3)


def test_cli_bench_kernels3d():
    p, _ = run_cli(["bench", "kernels3d", "--n-elements", "200"])
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert sorted(out) == ["P1", "P2"] and out["P2"]["n_elements"] == 200 and out["P1"]["u_degree"] == 1


def test_quadrature_degree_effect_3d():
    """Beam energy of a curved P2 state (pure bending, radius 3 and 1 in units of 2a): the
    degree-5 error against a composite reference falls like h^6 and is far below both the
    degree-2 error and the P2 discretisation change. Measured (levels=1): rho=3: 1.6e-10
    (h=0.5), 2.9e-12 (h=0.25); rho=1: 6.9e-8, 1.2e-9; degree 2: 5.7e-4 ... 3.2e-4."""
    from maepetsc.bench.kernels_3d import quadrature_sensitivity_3d

    rows = quadrature_sensitivity_3d(h_values=(0.5, 0.25), radii=(3.0, 1.0), levels=1)
    by = {(r["rho"], r["h"]): r for r in rows}
    for rho, bound in ((3.0, 5e-10), (1.0, 2e-7)):
        a, b = by[rho, 0.5], by[rho, 0.25]
        assert a["rel_err_deg5"] < bound
        assert a["rel_err_deg5"] < 1e-3 * a["rel_err_deg2"]
        order = np.log2(a["rel_err_deg5"] / b["rel_err_deg5"])
        assert 5.0 < order < 7.0, order
        d = abs(a["energy_ref"] - b["energy_ref"]) / abs(b["energy_ref"])
        assert d > 1e3 * a["rel_err_deg5"]
