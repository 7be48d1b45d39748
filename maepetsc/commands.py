"""Subcommand implementations (each returns a process exit code)."""
from __future__ import annotations

import platform


def info(args) -> int:
    from mpi4py import MPI

    from maepetsc import __version__, petsc

    PETSc = petsc.init()
    comm = PETSc.COMM_WORLD
    if comm.rank == 0:
        import numba
        import numpy

        print(f"maepetsc {__version__} (Python {platform.python_version()})")
        print(f"PETSc {petsc.version_string()} at {petsc.find_petsc_dir()}; MUMPS: {petsc.has_mumps()}")
        print(f"MPI: {MPI.Get_library_version().splitlines()[0]}; ranks: {comm.size}")
        print(f"numpy {numpy.__version__}, numba {numba.__version__}")
    return 0


def run(args) -> int:
    cmd = args.command or "info"
    return {"info": info}[cmd](args)
