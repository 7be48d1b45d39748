"""Runs every ``@pytest.mark.mpi`` test under ``mpirun -n 2``; fails when any rank fails."""
import os
import subprocess
import sys

import pytest
from mpi4py import MPI

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TIMEOUT_S = 1200

serial_only = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="the launcher itself runs on 1 rank")


def run_pytest_on_two_ranks(path, timeout=TIMEOUT_S, cwd=ROOT):
    """``mpirun -n 2 python -m pytest -m mpi PATH``: returns (exit code, combined output)."""
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1", OMP_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]))
    cmd = ["mpirun", "-n", "2", sys.executable, "-m", "pytest", "-m", "mpi", "-q", "--color=no",
           "-p", "no:cacheprovider", str(path)]
    try:
        proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"2-rank run hung for more than {timeout} s:\n{e.stdout}\n{e.stderr}")
    return proc.returncode, proc.stdout + proc.stderr


@serial_only
def test_mpi_marked_tests_pass_on_two_ranks():
    rc, out = run_pytest_on_two_ranks(HERE)
    assert rc == 0, f"2-rank pytest failed (exit {rc}):\n{out[-8000:]}"
    assert " passed" in out and "no tests ran" not in out, out[-4000:]
    print(out[-3000:])


@serial_only
def test_launcher_fails_when_only_rank_1_fails(tmp_path):
    (tmp_path / "conftest.py").write_text("from tests.conftest import *  # noqa\n")
    (tmp_path / "test_fail_rank1.py").write_text(
        "import pytest\nfrom mpi4py import MPI\n\n"
        "@pytest.mark.mpi\ndef test_rank1_fails():\n    MPI.COMM_WORLD.Barrier()\n"
        "    assert MPI.COMM_WORLD.rank != 1\n\n"
        "@pytest.mark.mpi\ndef test_after():\n    MPI.COMM_WORLD.Barrier()\n")
    rc, out = run_pytest_on_two_ranks(tmp_path, timeout=120, cwd=tmp_path)
    assert rc != 0, out
    assert "failed on another rank" in out and "1 failed, 1 passed" in out, out
