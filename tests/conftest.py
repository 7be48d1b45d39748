"""pytest set-up shared by the 1-rank and the 2-rank runs.

Tests marked ``@pytest.mark.mpi`` must pass on any number of ranks.  The ordinary
(1-rank) run executes them too, and ``tests/test_mpi_launcher.py`` re-runs exactly those
under ``mpirun -n 2``.  Under mpirun only the ``mpi`` tests are collected, and the outcome
of each phase (setup, call, teardown) is combined over the ranks: a failure or an error on
one rank fails that phase on all, so every rank skips the test body alike and no rank is
left waiting in a collective the others never enter.

A test marked ``mpi`` takes the ``comm`` fixture, and only such a test may take it: a test
that loses its marker, or a 2-rank test that does not say so, errors in its set-up instead
of silently dropping out of the 2-rank run.
"""
import inspect
import os
import re
import sys
import types

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from maepetsc.solve import petsc as _petsc  # noqa: E402

_petsc.init([])
from mpi4py import MPI  # noqa: E402

COMM = MPI.COMM_WORLD
_RANK_OF_OUTCOME = {"passed": 0, "skipped": 1, "failed": 2}


# names whose call starts a child process (the CLI, mpirun, an example script)
SPAWNERS = {"run_cli", "subprocess", "Popen", "run_pytest_on_two_ranks", "collected_mpi_tests", "check_output"}
DIM3 = re.compile(r"3d|_tet|tet_|dim3", re.IGNORECASE)


def _names(code):
    """Global names a code object and its nested code (lambdas, comprehensions, closures) load."""
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names |= _names(c)
    return names


def spawns(fn, depth=4, seen=None):
    """Whether ``fn`` starts a child process: it names a spawner, or a function of its module
    (or of tests/) that does, up to ``depth`` calls down."""
    seen = set() if seen is None else seen
    fn = inspect.unwrap(fn)
    code = getattr(fn, "__code__", None)
    if code is None or fn in seen:
        return False
    seen.add(fn)
    names = _names(code)
    if names & SPAWNERS:
        return True
    if depth == 0:
        return False
    g = getattr(fn, "__globals__", {})
    return any(spawns(g[n], depth - 1, seen) for n in names
               if inspect.isfunction(g.get(n)) and g[n].__module__.startswith("tests"))


def _tier_markers(item):
    """The tier markers a test gets from what it does (docs/testing.md, "Tiers"): ``subprocess``
    if it or one of its fixtures starts a child process, ``dim3`` if its module or name is 3D."""
    fns = [getattr(item, "function", None)]
    info = getattr(item, "_fixtureinfo", None)
    if info is not None:
        fns += [d.func for defs in info.name2fixturedefs.values() for d in defs]
    if any(f is not None and spawns(f) for f in fns):
        item.add_marker(pytest.mark.subprocess)
    if DIM3.search(item.nodeid):
        item.add_marker(pytest.mark.dim3)


def pytest_collection_modifyitems(config, items):
    for it in items:
        _tier_markers(it)
    if COMM.size == 1:
        return
    keep = [it for it in items if it.get_closest_marker("mpi") is not None]
    drop = [it for it in items if it.get_closest_marker("mpi") is None]
    if drop:
        config.hook.pytest_deselected(items=drop)
    items[:] = keep


def pytest_runtest_setup(item):
    if item.get_closest_marker("mpi") is not None and "comm" not in item.fixturenames:
        pytest.fail("marked mpi but does not take the comm fixture (tests/conftest.py)", pytrace=False)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    if COMM.size == 1:
        return
    rep = outcome.get_result()
    here = _RANK_OF_OUTCOME[rep.outcome]
    worst = COMM.allreduce(here, op=MPI.MAX)
    if worst > here:
        # a skip on some ranks only is a failure too: the ranks would part ways
        what = "failed" if worst == 2 else "was skipped"
        rep.outcome = "failed"
        rep.longrepr = f"{call.when} {what} on another rank (this is rank {COMM.rank} of {COMM.size})"


@pytest.fixture
def comm(request):
    """The world communicator (mpi4py); for tests marked ``mpi`` only."""
    if request.node.get_closest_marker("mpi") is None:
        pytest.fail("takes the comm fixture but is not marked @pytest.mark.mpi: it would not run on 2 ranks",
                    pytrace=False)
    return COMM


@pytest.fixture
def shared_tmp(tmp_path_factory):
    """A temporary directory that is the same on every rank."""
    path = str(tmp_path_factory.mktemp("shared")) if COMM.rank == 0 else None
    return COMM.bcast(path, root=0)
