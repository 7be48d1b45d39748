"""Finite elements: mesh (gmsh), dof spaces, partition, sparsity, assembly of the kernels, transfer."""
