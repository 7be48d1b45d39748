"""PETSc set-up, the Newton solver (SNES + MUMPS), continuation, faults, the cantilever problem."""
