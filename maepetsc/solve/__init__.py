"""The solve layer: PETSc set-up, the cantilever case, the Newton solver (SNES + MUMPS), load
paths and continuation, the solve driver and its results, modes, ring-down, run records."""
