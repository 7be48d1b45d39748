"""MUMPS, the direct solver of the Newton steps: the project's options (fill-reducing ordering,
scaling) and MUMPS' error codes as one readable line.

Fill-reducing ordering (ICNTL(7) = ``ORDERING``, AMF) in 2D on any number of ranks and in 3D on
more than one; in 3D on one rank MUMPS' own choice (ICNTL(7) = 7, which picks PORD: Debian's MUMPS
has no sequential METIS/SCOTCH, and no PT-SCOTCH/ParMETIS for ICNTL(28) = 2), whose factor of the
tetrahedra has less fill. The choice is measured by ``python -m maepetsc bench orderings``
(docs/performance.md, orderings). ``-mat_mumps_icntl_7 N`` overrides it.
"""
from __future__ import annotations

ORDERING = 2                   # MUMPS ICNTL(7), AMF: in 2D, and in 3D on more than one rank (the docstring)
# MUMPS ICNTL(8), the extension model's LU and the paper model's LDL^T: no scaling. The unknowns are
# dimensionless and the motion rows scaled (maepetsc/fem/assembly.py), so MUMPS' automatic scaling,
# recomputed at every numeric factorization, only costs time (docs/numerics.md, linear solver).
SCALING = 0


def mumps_defaults(n_ranks: int, symmetric: bool, dim: int = 2) -> dict:
    """The project's MUMPS options (without prefix): the ordering ``ORDERING`` (ICNTL(7)) in 2D
    and on more than one rank (3D on one rank: MUMPS' choice); no scaling (ICNTL(8) =
    ``SCALING``), LU or LDL^T (``symmetric``)."""
    want = {}
    if dim == 2 or n_ranks > 1:
        want["mat_mumps_icntl_7"] = ORDERING
    want["mat_mumps_icntl_8"] = SCALING
    return want


# MUMPS error codes (INFOG(1) < 0, MUMPS users' guide, "Error diagnostics") -> readable text
OOM = "out of memory"
_MUMPS_ERRORS = {
    -5: (OOM, "allocation failed in the analysis"),
    -6: ("singular matrix", "structurally singular, found in the analysis"),
    -7: (OOM, "integer allocation failed in the analysis"),
    -8: (OOM, "integer work array too small, see -mat_mumps_icntl_14"),
    -9: (OOM, "real work array too small, see -mat_mumps_icntl_14"),
    -10: ("singular matrix", "zero pivot in the numeric factorization"),
    -11: (OOM, "work array too small for the solve"),
    -13: (OOM, "allocation failed"),
    -14: (OOM, "integer work array too small for the solve"),
    -17: (OOM, "send buffer too small"),
    -19: (OOM, "above the working-memory limit -mat_mumps_icntl_23"),
    -20: (OOM, "receive buffer too small"),
    -40: ("matrix not positive definite", ""),
}


# what to do about it (a 3D mesh is where the factor outgrows the memory)
OOM_HINT = ("use the iterative solver (--linear-solver fieldsplit: no factor of the whole system, "
            "docs/3d-solve.md), a coarser mesh (a larger --h-beam) or more ranks (less memory per rank)")


def mumps_error(infog1: int) -> str:
    """``out of memory (INFOG(1) = -9: real work array too small, ...); use a coarser mesh ...``
    and the like."""
    what, detail = _MUMPS_ERRORS.get(int(infog1), ("error", "see the MUMPS users' guide"))
    hint = f"; {OOM_HINT}" if what == OOM else ""
    return f"{what} (INFOG(1) = {int(infog1)}{': ' + detail if detail else ''}){hint}"


def infog1(pc):
    """MUMPS' INFOG(1) of the PC's factor, or None (not MUMPS LU/Cholesky, or not factored)."""
    try:
        if pc.getType() not in ("lu", "cholesky") or pc.getFactorSolverType() != "mumps":
            return None
        return int(pc.getFactorMatrix().getMumpsInfog(1))
    except Exception:          # noqa: BLE001 - no factor yet
        return None
