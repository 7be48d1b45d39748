"""Runs every ``@pytest.mark.mpi`` test under ``mpirun -n 2``: each must pass there, none may skip,
and the number that passed must be the number collected; the rank combination of tests/conftest.py
is checked on small test files of its own."""
import os
import re
import subprocess
import sys
import time

import pytest

from tests.helpers import ENV, ROOT, serial_only

HERE = os.path.dirname(os.path.abspath(__file__))
TIMEOUT_S = 1200


# the rank tag of OpenMPI's --tag-output, e.g. "[1,0]<stdout>:"
TAG = re.compile(r"\[\d+,(\d+)\]<std(?:out|err|diag)>:")


def by_rank(out):
    """``--tag-output`` text regrouped per rank, rank 0's first, the tags removed. OpenMPI tags every
    chunk it forwards, and one rank's line may arrive in several chunks between the other rank's
    (a summary line split by "[1,1]<stdout>:" halfway); mpirun's own messages stay with the chunk
    before them."""
    parts = TAG.split(out)
    streams = {}
    for rank, text in zip(parts[1::2], parts[2::2]):
        streams.setdefault(int(rank), []).append(text)
    return parts[0] + "\n".join("".join(streams[r]) for r in sorted(streams))


def run_pytest_on_two_ranks(path, timeout=TIMEOUT_S, cwd=ROOT):
    """``mpirun -n 2 python -m pytest -m mpi PATH``: returns (exit code, output per rank, see
    :func:`by_rank`). Untagged, the ranks' output could interleave within a line."""
    env = dict(ENV, OMP_NUM_THREADS="1", PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]))
    cmd = ["mpirun", "--tag-output", "-n", "2", sys.executable, "-m", "pytest", "-m", "mpi", "-q", "--color=no",
           "-p", "no:cacheprovider", str(path)]
    try:
        proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        pytest.fail(f"2-rank run hung for more than {timeout} s:\n{e.stdout}\n{e.stderr}")
    return proc.returncode, by_rank(proc.stdout + proc.stderr)


def collected_mpi_tests(path):
    """Node ids of the ``mpi`` tests under ``path`` (``pytest --collect-only -m mpi`` on one rank)."""
    p = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", "mpi", "-p", "no:cacheprovider",
                        str(path)], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-4000:] + p.stderr[-4000:]
    return [ln.strip() for ln in p.stdout.splitlines() if "::" in ln]


def summaries(out):
    """The final pytest line of every rank, as {outcome: count} (warnings left out)."""
    res = []
    for line in out.splitlines():
        if re.search(r"\d+ (passed|failed|error|errors|skipped|deselected)\b.* in [\d.]+s", line):
            res.append({w: int(n) for n, w in re.findall(r"(\d+) (\w+)", line) if not w.startswith("warning")})
    return res


def test_by_rank_regroups_split_lines():
    """A rank's summary line split by the other rank's chunks (as OpenMPI forwarded it) is whole again."""
    out = ("[1,0]<stdout>:E.[1,1]<stdout>:E.[1,0]<stdout>:2 passed, 2 errors[1,1]<stdout>:2 passed,"
           "[1,0]<stdout>: in 0.03s\n[1,1]<stdout>: 2 errors in 0.04s\n")
    assert summaries(by_rank(out)) == [{"passed": 2, "errors": 2}] * 2
    assert summaries(out) != [{"passed": 2, "errors": 2}] * 2      # the raw text garbles them


@serial_only
def test_mpi_marked_tests_pass_on_two_ranks():
    expected = collected_mpi_tests(HERE)
    assert len(expected) >= 20, expected
    rc, out = run_pytest_on_two_ranks(HERE)
    assert rc == 0, f"2-rank pytest failed (exit {rc}):\n{out[-8000:]}"
    lines = summaries(out)
    assert len(lines) == 2, out[-4000:]                     # one summary per rank
    for s in lines:
        assert s.get("passed") == len(expected), (s, len(expected), out[-4000:])
        assert not set(s) - {"passed", "deselected"}, (s, out[-4000:])
    print(out[-3000:])


def _conftest(tmp_path):
    (tmp_path / "conftest.py").write_text("from tests.conftest import *  # noqa\n")


@serial_only
def test_launcher_fails_when_only_rank_1_fails(tmp_path):
    _conftest(tmp_path)
    (tmp_path / "test_fail_rank1.py").write_text(
        "import pytest\nfrom mpi4py import MPI\n\n"
        "@pytest.mark.mpi\ndef test_rank1_fails(comm):\n    comm.Barrier()\n"
        "    assert comm.rank != 1\n\n"
        "@pytest.mark.mpi\ndef test_after(comm):\n    comm.Barrier()\n")
    rc, out = run_pytest_on_two_ranks(tmp_path, timeout=120, cwd=tmp_path)
    assert rc != 0, out
    assert "call failed on another rank" in out and "1 failed, 1 passed" in out, out


@serial_only
def test_fixture_error_on_one_rank_fails_fast_on_both(tmp_path):
    """A fixture that raises on rank 1 only (set-up) and one whose teardown raises on rank 0 only:
    both ranks report the error, skip the body alike and go on to the next test in step."""
    _conftest(tmp_path)
    (tmp_path / "test_fixture_rank1.py").write_text(
        "import pytest\n\n"
        "@pytest.fixture\ndef broken_on_rank1(comm):\n    if comm.rank == 1:\n        raise RuntimeError('set-up')\n"
        "    return 1\n\n"
        "@pytest.fixture\ndef teardown_broken_on_rank0(comm):\n    yield\n"
        "    if comm.rank == 0:\n        raise RuntimeError('teardown')\n\n"
        "@pytest.mark.mpi\ndef test_uses_it(broken_on_rank1, comm):\n    comm.Barrier()\n\n"
        "@pytest.mark.mpi\ndef test_teardown(teardown_broken_on_rank0, comm):\n    comm.Barrier()\n\n"
        "@pytest.mark.mpi\ndef test_after(comm):\n    comm.Barrier()\n")
    t0 = time.perf_counter()
    rc, out = run_pytest_on_two_ranks(tmp_path, timeout=120, cwd=tmp_path)
    wall = time.perf_counter() - t0
    assert rc != 0, out
    assert "setup failed on another rank" in out and "teardown failed on another rank" in out, out
    # per rank: test_uses_it errors in set-up, test_teardown passes then errors in teardown
    assert summaries(out) == [{"passed": 2, "errors": 2}] * 2, out
    assert wall < 60, wall


@serial_only
def test_marker_and_comm_fixture_go_together(tmp_path):
    """A test that takes ``comm`` without the mpi marker (a lost marker), or the reverse, errors."""
    _conftest(tmp_path)
    (tmp_path / "test_marks.py").write_text(
        "import pytest\n\n"
        "def test_lost_marker(comm):\n    pass\n\n"
        "@pytest.mark.mpi\ndef test_no_comm():\n    pass\n")
    p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)], cwd=tmp_path,
                       env=dict(ENV, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")])),
                       capture_output=True, text=True, timeout=120)
    assert p.returncode != 0
    assert "is not marked @pytest.mark.mpi" in p.stdout and "does not take the comm fixture" in p.stdout, p.stdout
    assert "2 errors" in p.stdout, p.stdout
