"""The set-up, the CLI and PETSc/MPI basics."""
import os
import subprocess
import sys

import numpy as np
import pytest

from maepetsc import __version__
from maepetsc.solve import petsc
from maepetsc.cli.parser import split_petsc_args
from tests.helpers import ROOT



def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "maepetsc", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def test_version_and_help():
    r = _cli("--version")
    assert r.returncode == 0 and __version__ in r.stdout
    r = _cli("--help")
    assert r.returncode == 0
    for sub in ("info",):
        assert sub in r.stdout


def test_petsc_has_mumps_and_dir_found():
    assert os.path.isdir(petsc.find_petsc_dir())
    assert petsc.has_mumps()


def test_split_petsc_args():
    ours, pets = split_petsc_args(["solve", "-snes_monitor", "--H0", "-40000", "-snes_linesearch_type", "bt",
                                   "-o", "out", "-ksp_rtol", "-1e-3", "--air", "paper"])
    assert ours == ["solve", "--H0", "-40000", "-o", "out", "--air", "paper"]
    assert pets == ["-snes_monitor", "-snes_linesearch_type", "bt", "-ksp_rtol", "-1e-3"]


def test_petsc_options_reach_the_database():
    code = ("import sys; from maepetsc.solve import petsc; P = petsc.init(['-foo_bar', '7']);"
            "print(P.Options().getInt('foo_bar', 0))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "7", r.stderr


@pytest.mark.mpi
def test_vector_assembled_in_parallel_equals_serial(comm):
    """A 1D P1 load vector assembled with off-process contributions equals the serial one."""
    PETSc = petsc.init()
    n_el = 37
    x = np.linspace(0.0, 1.0, n_el + 1) ** 2
    f = lambda s: np.sin(3 * s) + s  # noqa: E731

    def local_vectors(elements):
        h = x[elements + 1] - x[elements]
        mid = 0.5 * (x[elements] + x[elements + 1])
        return np.stack([0.5 * h * f(mid), 0.5 * h * f(mid)], axis=1)

    v = PETSc.Vec().createMPI(n_el + 1, comm=PETSc.COMM_WORLD)
    mine = np.arange(n_el)[comm.rank::comm.size]  # elements split round-robin across ranks
    rows = np.stack([mine, mine + 1], axis=1).astype(PETSc.IntType)
    v.setValues(rows.ravel(), local_vectors(mine).ravel(), addv=PETSc.InsertMode.ADD_VALUES)
    v.assemblyBegin()
    v.assemblyEnd()
    full = comm.allgather(v.getArray().copy())
    full = np.concatenate(full)
    serial = np.zeros(n_el + 1)
    all_el = np.arange(n_el)
    np.add.at(serial, np.stack([all_el, all_el + 1], axis=1).ravel(), local_vectors(all_el).ravel())
    np.testing.assert_allclose(full, serial, rtol=1e-14, atol=1e-15)
    assert comm.allreduce(len(v.getArray()), op=__import__("mpi4py").MPI.SUM) == n_el + 1


def test_negative_exponent_values_reach_the_option():
    from maepetsc.cli.parser import _attach_negative_values, build_parser

    args = build_parser().parse_args(_attach_negative_values(["solve", "--H0", "-40e3", "--box", "-1", "2", "3"]))
    assert args.H0 == -40e3 and args.box == [-1.0, 2.0, 3.0]
