"""The size estimate of a run before its mesh is built (maepetsc.solve.estimate): the dofs from the
mesh sizes against the meshes the generators build, the line printed for a large run."""
import subprocess
import sys
import time

import numpy as np
import pytest
from mpi4py import MPI

from maepetsc.fem.meshing import make_mesh
from maepetsc.fem.spaces import build_spaces
from maepetsc.fem import kelvin
from maepetsc.model import config
from maepetsc.model.options import FarField
from maepetsc.solve import estimate
from tests.helpers import ENV, ROOT, serial_only


def _free_dofs(c) -> int:
    m = make_mesh(c.mesh_spec, MPI.COMM_SELF)
    sp = build_spaces(m, air=c.air, u_degree=c.u_degree)
    if c.far_field == FarField.KELVIN:
        kelvin.add_image_dofs(m, sp)
    return int(np.count_nonzero(~sp.fixed))


@pytest.mark.parametrize("keys", [
    {"h_beam": 1.25, "box": [20, 20, 30], "far_field": "box"},
    {"h_beam": 0.5, "box": [60, 60, 90], "far_field": "box"},
    {"h_beam": 0.5},                                              # the Kelvin disc
    {"h_beam": 1.0, "u_degree": 2},
    {"dim": 3, "h_beam": 2.5, "box": [20, 20, 30], "h_far": 10, "u_degree": 1},
    {"dim": 3, "h_beam": 2.5, "box": [20, 20, 30], "h_far": 10, "symmetry": "none"},
], ids=["2D-box", "2D-box-fine", "2D-kelvin", "2D-P2", "3D-P1", "3D-whole-P2"])
def test_dofs_from_the_mesh_sizes(keys):
    """The estimate from h_beam, h_far, the box and the degree is within 35 % of the mesh's free
    dofs (the size field integrated, one fitted factor per dimension and degree)."""
    c = config.validate(keys)
    est, real = estimate.dofs_estimate(c), _free_dofs(c)
    assert abs(est / real - 1) < 0.35, (est, real)


def test_estimate_grows_with_the_mesh_and_names_memory_and_time():
    """Halving h_beam in 3D: dofs x2.5-4.5 (the meshes: x3.6 from 1 to 0.5 mm), memory and time up with them."""
    e1, e2 = (estimate.estimate(config.validate({"dim": 3, "h_beam": h}), 1) for h in (1.0, 0.5))
    assert 2.5 < e2.dofs / e1.dofs < 4.5 and e2.memory_GB > e1.memory_GB and e2.time_s > e1.time_s
    line = e2.line(1, machine_GB=1.0)
    for word in (f"{e2.dofs:,} dofs", "GB of memory", "more than this machine's 1 GB", "an estimate"):
        assert word in line, line
    assert estimate.estimate(config.validate({"h_beam": 1.0}), 2, dofs=10) is not None
    lines = []
    assert estimate.announce(config.validate({"h_beam": 1.25, "box": [20, 20, 30]}), 1, lines.append) is None
    assert not lines                                             # small: silent


@serial_only
def test_a_large_3d_solve_prints_the_estimate_before_meshing():
    """``solve --dim 3 --h-beam 0.5`` (about 6e5 dofs): the first line is the estimate, within
    seconds, before the mesh is built (the process is stopped then)."""
    p = subprocess.Popen([sys.executable, "-m", "maepetsc", "solve", "--dim", "3", "--h-beam", "0.5"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    t0 = time.perf_counter()
    try:
        first = p.stdout.readline()
        took = time.perf_counter() - t0
    finally:
        p.kill()
        p.wait(timeout=60)
    assert first.startswith("estimate: about ") and " dofs, " in first and "an estimate" in first, first
    dofs = int(first.split("about ")[1].split(" dofs")[0].replace(",", ""))
    assert 4e5 < dofs < 9e5 and took < 30
