"""Cell partitioning across MPI ranks with PETSc's MatPartitioning (PTScotch by default).

The mesh is replicated on every rank (2D meshes of 1e6 dofs take tens of MB); the
partition decides which rank owns which cells and, through them, which dofs and rows.
``-mat_partitioning_type`` overrides the partitioner.
"""
from __future__ import annotations

import numpy as np


def dual_graph(cell_edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """CSR (indptr, indices) of the cell-to-cell graph through shared edges (triangles,
    ``(nc, 3)``) or faces (tetrahedra: ``cell_faces`` ``(nc, 4)``); each shared by two cells."""
    nc = len(cell_edges)
    e = cell_edges.ravel()
    c = np.repeat(np.arange(nc), cell_edges.shape[1])
    order = np.argsort(e, kind="stable")
    e, c = e[order], c[order]
    shared = np.flatnonzero(e[1:] == e[:-1])
    a, b = c[shared], c[shared + 1]
    rows = np.concatenate([a, b])
    cols = np.concatenate([b, a])
    order = np.lexsort((cols, rows))
    rows, cols = rows[order], cols[order]
    indptr = np.zeros(nc + 1, dtype=np.int64)
    np.add.at(indptr, rows + 1, 1)
    return np.cumsum(indptr), cols


def partition_cells(cell_edges: np.ndarray, comm, PETSc) -> np.ndarray:
    """Part number (rank) of every cell; identical on all ranks. ``cell_edges``: the cells'
    edges (2D) or faces (3D), see :func:`dual_graph`."""
    nc = len(cell_edges)
    if comm.size == 1:
        return np.zeros(nc, dtype=np.int32)
    indptr, cols = dual_graph(cell_edges)
    lo = nc * comm.rank // comm.size
    hi = nc * (comm.rank + 1) // comm.size
    it = PETSc.IntType
    ip = (indptr[lo:hi + 1] - indptr[lo]).astype(it)
    jj = cols[indptr[lo]:indptr[hi]].astype(it)
    adj = PETSc.Mat().createAIJ(size=((hi - lo, nc), (hi - lo, nc)), csr=(ip, jj, np.ones(len(jj))),
                                comm=comm)
    adj.assemble()
    _reset_scotch_random()
    part = PETSc.MatPartitioning().create(comm=comm)
    part.setAdjacency(adj)
    part.setType(PETSc.MatPartitioning.Type.PARTITIONINGPTSCOTCH)
    part.setFromOptions()
    is_ = PETSc.IS()
    part.apply(is_)
    mine = is_.getIndices().astype(np.int32)
    parts = np.concatenate(comm.tompi4py().allgather(mine))
    is_.destroy()
    part.destroy()
    adj.destroy()
    if len(parts) != nc or parts.min() < 0 or parts.max() >= comm.size:
        raise RuntimeError("the partitioner returned an invalid partition")
    if np.bincount(parts, minlength=comm.size).min() == 0:
        raise RuntimeError(f"the partitioner left a rank without cells ({nc} cells, {comm.size} ranks)")
    return parts


def _reset_scotch_random() -> None:
    """Same seed for every partition: Scotch's generator otherwise runs on from call to call, so
    the same graph would be split differently by the first and a later call of one process.

    Scotch keeps its generator in the loaded library (libptscotch/libscotch, found through
    /proc/self/maps); without it (other systems, other partitioners) this does nothing. With
    one Scotch thread per rank (``SCOTCH_PTHREAD_NUMBER=1``, see :mod:`maepetsc`) the
    partition is then the same in every run.
    """
    import ctypes

    try:
        with open("/proc/self/maps") as f:
            libs = sorted({line.split()[-1] for line in f if "scotch-" in line and ".so" in line})
        for path in libs:
            lib = ctypes.CDLL(path)
            if hasattr(lib, "SCOTCH_randomSeed") and hasattr(lib, "SCOTCH_randomReset"):
                lib.SCOTCH_randomSeed(ctypes.c_int64(1))
                lib.SCOTCH_randomReset()
    except (OSError, AttributeError):
        pass
