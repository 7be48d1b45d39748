"""maepetsc: field-programmed equilibrium shapes of magnetoactive-elastomer cantilevers.

Finite-strain magnetoelasticity of cantilevers in 2D (plane stress) and 3D (see ``docs``/model.md),
solved with PETSc SNES + MUMPS on MPI-partitioned gmsh meshes; element kernels in ``kernels``.
Python API (:mod:`maepetsc.api`): :func:`maepetsc.solve_case`, :class:`maepetsc.Model`,
:class:`maepetsc.Result`.
"""
import os as _os

from maepetsc.version import __version__  # noqa: F401

# One BLAS/OpenMP/Numba/Scotch thread per process unless the user sets these variables: the MPI
# ranks are the parallelism (2 ranks x 2 BLAS threads on 2 cores would oversubscribe). Set here,
# before numpy loads its BLAS, so that a plain `mpirun -n 2 python -m maepetsc` is safe too.
# Scotch 7 (PTScotch, the partitioner) otherwise starts one thread per core in every rank, and
# its partitions then differ from run to run (thread timing).
for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
           "SCOTCH_PTHREAD_NUMBER"):
    _os.environ.setdefault(_v, "1")
del _v

__all__ = ["Model", "Result", "solve_case", "__version__"]


def __getattr__(name):
    # the API on first use: importing maepetsc must not start PETSc (the CLI sets its options first)
    if name in ("Model", "Result", "solve_case"):
        from maepetsc import api

        return getattr(api, name)
    raise AttributeError(f"module 'maepetsc' has no attribute {name!r}")
