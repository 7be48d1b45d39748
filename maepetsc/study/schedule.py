"""How the ranks share a study: whole cases per rank balanced by their estimated cost, rank-0
work re-raised on every rank, one error on any rank raised on all.
"""
from __future__ import annotations

from maepetsc.solve import loadpath, petsc
from maepetsc.study.spec import MESH_KEYS, Case


class CaseError(RuntimeError):
    """A case failed on some rank of a study with distributed cases; raised on every rank alike."""


class Root:
    """Run a function on rank 0 and re-raise its error on every rank (no deadlock; CaseError,
    so that every rank ends with the same exit code instead of aborting the MPI job)."""

    def __init__(self, comm):
        self.comm = comm

    def __call__(self, fn, *a, **kw):
        res, err = None, None
        if self.comm.rank == 0:
            try:
                res = fn(*a, **kw)
            except Exception as e:  # noqa: BLE001 - re-raised below on all ranks
                err = f"{type(e).__name__}: {e}"
        err = self.comm.bcast(err, root=0)
        if err:
            raise CaseError(err)
        return self.comm.bcast(res, root=0)


def raise_any(comm, err) -> None:
    """Collective: CaseError on every rank if any rank's ``err`` is set."""
    errs = [e for e in comm.allgather(err) if e]
    if errs:
        raise CaseError("; ".join(errs))


def init_slepc_everywhere() -> None:
    """slepc4py on every rank before the cases are shared out. Initialised only on the ranks whose
    cases compute modes (a rank may get none: fewer cases to compute than ranks), it leaves those
    ranks a collective step in PETSc's clean-up at the exit that the others never join, and the
    process hangs there. Without slepc4py the modes are skipped, as in the cases."""
    try:
        petsc.init_slepc()
    except RuntimeError:
        pass


def mesh_key(case: Case) -> tuple:
    return tuple(str(case.cfg[k]) for k in MESH_KEYS)


# a 3D case's cost relative to a 2D one (P2 at h_beam 2 mm against the paper study's 2D cases: 20-40x)
COST_3D = 30.0


def cost_estimate(case: Case) -> float:
    """Relative cost of a case, for balancing whole cases over ranks (measured on the paper study:
    a two-level extension case about 1.3x a paper-model case on the coarse mesh)."""
    return len(case.branches) * (1.3 if loadpath.two_level(case.cfg) else 1.0) * (COST_3D if case.cfg.dim == 3
                                                                                   else 1.0)


def balance(costs: list, size: int) -> list:
    """Indices per rank: longest first onto the least loaded rank; ascending within a rank."""
    load, parts = [0.0] * size, [[] for _ in range(size)]
    for i in sorted(range(len(costs)), key=lambda i: -costs[i]):
        r = min(range(size), key=lambda k: (load[k], k))
        load[r] += costs[i]
        parts[r].append(i)
    return [sorted(p) for p in parts]


def assign(cases: list, size: int) -> list:
    """Cases per rank by their estimated cost; study order kept per rank."""
    return [[cases[i] for i in p] for p in balance([cost_estimate(c) for c in cases], size)]
