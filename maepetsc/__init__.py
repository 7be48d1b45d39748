"""maepetsc: field-programmed equilibrium shapes of magnetoactive-elastomer cantilevers.

Finite-strain, plane-stress, 2D magnetoelasticity (see ``docs``/model.md), solved with
PETSc SNES + MUMPS on MPI-partitioned gmsh meshes; element kernels in ``kernels``.
"""
__version__ = "0.1.0"
