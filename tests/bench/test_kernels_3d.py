"""The 3D kernel throughput benchmark: the function and ``bench kernels3d``."""
import json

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
