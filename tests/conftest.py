"""pytest set-up shared by the 1-rank and the 2-rank runs.

Tests marked ``@pytest.mark.mpi`` must pass on any number of ranks.  The ordinary
(1-rank) run executes them too, and ``tests/test_mpi_launcher.py`` re-runs exactly those
under ``mpirun -n 2``.  Under mpirun only the ``mpi`` tests are collected, and each test's
outcome is combined over the ranks, so a failure on one rank fails the test on all.
"""
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from maepetsc.solve import petsc as _petsc  # noqa: E402

_petsc.init([])
from mpi4py import MPI  # noqa: E402

COMM = MPI.COMM_WORLD


def pytest_collection_modifyitems(config, items):
    if COMM.size == 1:
        return
    keep = [it for it in items if it.get_closest_marker("mpi") is not None]
    drop = [it for it in items if it.get_closest_marker("mpi") is None]
    if drop:
        config.hook.pytest_deselected(items=drop)
    items[:] = keep


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    if COMM.size == 1 or call.when != "call":
        return
    rep = outcome.get_result()
    failed_here = 1 if rep.failed else 0
    failed_anywhere = COMM.allreduce(failed_here, op=MPI.MAX)
    if failed_anywhere and not rep.failed:
        rep.outcome = "failed"
        rep.longrepr = f"failed on another rank (this is rank {COMM.rank} of {COMM.size})"


@pytest.fixture
def comm():
    """The world communicator (mpi4py)."""
    return COMM


@pytest.fixture
def shared_tmp(tmp_path_factory):
    """A temporary directory that is the same on every rank."""
    path = str(tmp_path_factory.mktemp("shared")) if COMM.rank == 0 else None
    return COMM.bcast(path, root=0)
