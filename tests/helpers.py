"""Helpers shared by the test packages: the repository root and the CLI as a subprocess."""
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from mpi4py import MPI

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data")
serial_only = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="1-rank driver of its own subprocesses")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")


def one_line(err: str) -> str:
    """The single ``maepetsc:`` line of an error output (fails if there is not exactly one)."""
    lines = [ln for ln in err.strip().splitlines() if ln.strip() and ln.startswith("maepetsc:")]
    assert len(lines) == 1, err
    return lines[0]


def run_cli(args, timeout=180, env=None, n=None):
    """``python -m maepetsc ARGS`` (under ``mpirun -n N`` if given): (CompletedProcess, seconds)."""
    cmd = [sys.executable, "-m", "maepetsc", *args]
    if n:
        cmd = ["mpirun", "-n", str(n)] + cmd
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env or ENV)
    return p, time.perf_counter() - t0


def assert_partitioned(cell_part, comm, beam=None):
    """On more than one rank: the cells (and the beam's cells, ``beam`` a mask) are split over
    every rank, none holding less than a third of its share; nothing to check on one rank."""
    if comm.size == 1:
        return
    part = np.asarray(cell_part)
    for sel in ([slice(None)] + ([np.asarray(beam, dtype=bool)] if beam is not None else [])):
        counts = np.bincount(part[sel], minlength=comm.size)
        assert len(counts) == comm.size and counts.min() > counts.sum() / comm.size / 3, counts
