"""Numba element kernels of the plane-stress magnetoelastic energy (no PETSc, no MPI)."""
