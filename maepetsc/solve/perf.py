"""The record of a run: PETSc log events, MUMPS statistics, peak memory per rank, versions.

``begin(PETSc)`` switches PETSc's default logging on (cheap: a counter and two clock reads
per event). :func:`stage` runs a block in a named PETSc log stage (the two-level solve puts
its coarse load path in one, so the events of the real mesh stay in the main stage, and
``-log_view`` shows them apart). :func:`events` reads the counts and times of the events
that matter for a Newton solve with a direct factorization: ``MatLUFactorSym`` or
``MatCholFctrSym`` (MUMPS analysis: ordering and symbolic factorization, once per matrix when
the pattern is reused), ``MatLUFactorNum`` or ``MatCholFctrNum`` (numeric factorization: LU for
the extension air model, LDL^T for the paper's), ``MatSolve`` (triangular solves), each summed
over its events and the maximum over the ranks.
:func:`mumps_info` reads MUMPS' own statistics (ordering used, entries in the factors,
memory) from the factored matrix, :func:`peak_rss_MB` the peak resident set of every rank,
:func:`versions` the versions of maepetsc and the libraries that determine its results.
"""
from __future__ import annotations

import contextlib
import platform
import resource
import sys

from maepetsc.solve import petsc
from maepetsc.version import __version__

# phase name -> PETSc events (summed): LU and Cholesky (LDL^T) factorizations alike
EVENTS = {
    "symbolic_factorization": ("MatLUFactorSym", "MatCholFctrSym"),
    "numeric_factorization": ("MatLUFactorNum", "MatCholFctrNum"),
    "triangular_solve": ("MatSolve",),
    "pc_setup": ("PCSetUp",),
    "ksp_solve": ("KSPSolve",),
    "snes_function": ("SNESFunctionEval",),
    "snes_jacobian": ("SNESJacobianEval",),
}
# the PETSc log stage of every modal analysis (maepetsc.solve.modes): its events counted apart
MODAL_STAGE = "modal analysis"
# MUMPS ICNTL(7) / INFOG(7) ordering codes
ORDERINGS = {0: "AMD", 1: "user", 2: "AMF", 3: "SCOTCH", 4: "PORD", 5: "METIS", 6: "QAMD", 7: "auto"}
PARALLEL_ORDERINGS = {1: "PT-SCOTCH", 2: "ParMETIS"}


def begin(PETSc) -> None:
    """Start PETSc's default event log (idempotent; -log_view starts it too)."""
    PETSc.Log.begin()


@contextlib.contextmanager
def stage(PETSc, name: str):
    """Run the block in the PETSc log stage ``name``."""
    st = PETSc.Log.Stage(name)
    st.push()
    try:
        yield st
    finally:
        st.pop()


def events(PETSc, comm, stage_id: int = 0) -> dict:
    """``{phase: {"count", "time_s"}}`` of :data:`EVENTS` in one log stage (0: the main stage).

    Collective on ``comm`` (mpi4py): counts and times are the maxima over the ranks.
    """
    out = {}
    for phase, names in EVENTS.items():
        infos = [PETSc.Log.Event(name).getPerfInfo(stage_id) for name in names]
        out[phase] = {"event": "+".join(names), "count": sum(int(i["count"]) for i in infos),
                      "time_s": sum(float(i["time"]) for i in infos)}
    per_rank = comm.allgather([(d["count"], d["time_s"]) for d in out.values()])
    for k, d in enumerate(out.values()):
        d["count"] = int(max(r[k][0] for r in per_rank))
        d["time_s"] = float(max(r[k][1] for r in per_rank))
    return out


def events_since(before: dict, after: dict) -> dict:
    """The events of :func:`events` between two readings (counts and times subtracted)."""
    return {p: dict(d, count=d["count"] - before[p]["count"], time_s=d["time_s"] - before[p]["time_s"])
            for p, d in after.items()}


def stage_id(PETSc, name: str) -> int:
    """The id of the PETSc log stage ``name`` (registered now if it is not yet)."""
    return PETSc.Log.Stage(name).id


def work_counts(PETSc, comm, solver) -> dict:
    """The solver work of this process so far, for differences (:func:`work_since`; collective
    on the mpi4py ``comm``, PETSc's counts the maxima over its ranks): the Newton ``solver``'s
    counters, PETSc's numeric factorizations and triangular solves in the main log stage (Newton
    steps, tangents, GMRES on a reused factor, a coarse load path) and in the modal analyses'
    stage (``modal``). The keys are those of ``solve --json``'s ``counts``. Needs :func:`begin`."""
    ev = events(PETSc, comm)
    md = events(PETSc, comm, stage_id(PETSc, MODAL_STAGE))
    return {"jacobian_evaluations": solver.n_jacobian, "residual_evaluations": solver.n_residual,
            "tangent_solves": solver.n_tangent, "krylov_iterations": solver.n_krylov,
            "numeric_factorization": ev["numeric_factorization"]["count"],
            "triangular_solve": ev["triangular_solve"]["count"],
            "modal": {p: md[p]["count"] for p in ("numeric_factorization", "triangular_solve")}}


def work_since(before: dict, after: dict) -> dict:
    """``after - before`` of two :func:`work_counts` (entry by entry)."""
    return {k: work_since(before[k], v) if isinstance(v, dict) else v - before[k] for k, v in after.items()}


def _entries(v: int) -> int:
    """MUMPS entry counts: negative values are millions."""
    return int(-v * 1_000_000 if v < 0 else v)


def mumps_info(snes) -> dict | None:
    """MUMPS' statistics of the last factorization of the SNES's LU (None if not MUMPS / not factored).

    ``ordering``: INFOG(7) (the ordering MUMPS used); ``factor_entries``: INFOG(29) (after
    the numeric factorization, summed over the ranks); ``factor_entries_estimate``: INFOG(20);
    ``memory_MB_max_rank`` / ``memory_MB_total``: INFOG(21) / INFOG(22), the memory MUMPS
    used in the factorization (most loaded rank / sum); ``estimated_memory_MB_max_rank``:
    INFOG(16); ``flops``: RINFOG(3), the operations of the elimination; ``parallel_ordering``:
    INFOG(32) (2 when ICNTL(28) = 2 selected a parallel ordering).
    """
    try:
        pc = snes.getKSP().getPC()
        if pc.getType() != "lu" or pc.getFactorSolverType() != "mumps":
            return None
        F = pc.getFactorMatrix()
        g = F.getMumpsInfog
        return {
            "ordering": ORDERINGS.get(int(g(7)), str(g(7))),
            "ordering_code": int(g(7)),
            "parallel_analysis": int(g(32)) == 2,
            "factor_entries": _entries(g(29)),
            "factor_entries_estimate": _entries(g(20)),
            "memory_MB_max_rank": int(g(21)),
            "memory_MB_total": int(g(22)),
            "estimated_memory_MB_max_rank": int(g(16)),
            "flops": float(F.getMumpsRinfog(3)),
            "icntl": {str(i): int(F.getMumpsIcntl(i)) for i in (7, 14, 28, 29)},
        }
    except Exception:      # noqa: BLE001 - statistics are optional (other factorizations, old PETSc)
        return None


def rss_MB() -> float:
    """Peak resident set of this process so far, MB (ru_maxrss: kB on Linux, bytes on macOS)."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / (1024.0 * 1024.0) if sys.platform == "darwin" else r / 1024.0


def peak_rss_MB(comm) -> list:
    """Peak resident set of every rank, MB (collective on the mpi4py ``comm``)."""
    return [round(float(v), 1) for v in comm.allgather(rss_MB())]


def thread_count() -> int | None:
    """Threads of this process (Linux /proc), to check that no BLAS/OpenMP pool oversubscribes."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Threads:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def versions() -> dict:
    """Versions of maepetsc and the libraries that determine its results (SLEPc and gmsh: None
    when not installed)."""
    import numba
    import numpy

    return {"maepetsc": __version__, "PETSc": petsc.version_string(), "SLEPc": petsc.slepc_version(),
            "gmsh": petsc.gmsh_version(), "BLAS": petsc.blas_library(),
            "numpy": numpy.__version__, "numba": numba.__version__, "Python": platform.python_version()}
