"""Exact CSR sparsity of the owned rows and the element-to-CSR position maps (Numba)."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _count_and_fill(n_rows, rows_list, cols_list):
    # rows_list / cols_list: tuples of (ne, k) / (ne, m) int64 blocks (plain tuples, not
    # numba.typed.List, whose construction compiles at every run: 0.4 s)
    cnt = np.zeros(n_rows + 1, dtype=np.int64)
    for b in range(len(rows_list)):
        R = rows_list[b]
        C = cols_list[b]
        for e in range(R.shape[0]):
            nc = 0
            for j in range(C.shape[1]):
                if C[e, j] >= 0:
                    nc += 1
            for i in range(R.shape[1]):
                r = R[e, i]
                if r >= 0:
                    cnt[r + 1] += nc
    ptr = np.cumsum(cnt)
    buf = np.empty(ptr[-1], dtype=np.int64)
    fill = ptr[:-1].copy()
    for b in range(len(rows_list)):
        R = rows_list[b]
        C = cols_list[b]
        for e in range(R.shape[0]):
            for i in range(R.shape[1]):
                r = R[e, i]
                if r >= 0:
                    for j in range(C.shape[1]):
                        c = C[e, j]
                        if c >= 0:
                            buf[fill[r]] = c
                            fill[r] += 1
    # unique + sort per row, compacted in place (k <= ptr[r]: no second buffer of this size,
    # no allocation per row): a column marker drops repeats, insertion sort orders the few
    # (~20) distinct columns of a row
    n_cols = 0
    for i in range(ptr[-1]):
        if buf[i] >= n_cols:
            n_cols = buf[i] + 1
    mark = np.full(n_cols, -1, dtype=np.int64)
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    k = 0
    for r in range(n_rows):
        start = k
        for i in range(ptr[r], ptr[r + 1]):
            c = buf[i]
            if mark[c] != r:
                mark[c] = r
                j = k
                while j > start and buf[j - 1] > c:
                    buf[j] = buf[j - 1]
                    j -= 1
                buf[j] = c
                k += 1
        indptr[r + 1] = k
    return indptr, buf[:k].copy()


@numba.njit(cache=True)
def _positions(indptr, indices, R, C):
    ne, k = R.shape
    m = C.shape[1]
    pos = np.full((ne, k, m), -1, dtype=np.int64)
    for e in range(ne):
        for i in range(k):
            r = R[e, i]
            if r < 0:
                continue
            lo = indptr[r]
            hi = indptr[r + 1]
            for j in range(m):
                c = C[e, j]
                if c < 0:
                    continue
                a, b = lo, hi
                while a < b:  # binary search in the sorted row
                    mid = (a + b) // 2
                    if indices[mid] < c:
                        a = mid + 1
                    else:
                        b = mid
                pos[e, i, j] = a
    return pos


@numba.njit(cache=True)
def _split(indptr, indices, lo, hi):
    """Split CSR rows into the 'diagonal' block (columns lo..hi-1, renumbered from 0) and the rest.

    Returns ``(perm, n_diag, d_ptr, d_idx, o_ptr, o_idx)`` with ``perm[k]`` the position of CSR
    entry k in the buffer [diagonal-block values, off-diagonal-block values].
    """
    n = indptr.shape[0] - 1
    nnz = indices.shape[0]
    nd = 0
    for k in range(nnz):
        if indices[k] >= lo and indices[k] < hi:
            nd += 1
    perm = np.empty(nnz, dtype=np.int64)
    d_ptr = np.zeros(n + 1, dtype=np.int64)
    o_ptr = np.zeros(n + 1, dtype=np.int64)
    d_idx = np.empty(nd, dtype=np.int64)
    o_idx = np.empty(nnz - nd, dtype=np.int64)
    a = 0
    b = 0
    for r in range(n):
        for k in range(indptr[r], indptr[r + 1]):
            c = indices[k]
            if c >= lo and c < hi:
                d_idx[a] = c - lo
                perm[k] = a
                a += 1
            else:
                o_idx[b] = c
                perm[k] = nd + b
                b += 1
        d_ptr[r + 1] = a
        o_ptr[r + 1] = b
    return perm, nd, d_ptr, d_idx, o_ptr, o_idx


@numba.njit(cache=True)
def _remap(pos, perm):
    """pos[...] = perm[pos] where pos >= 0, in place (pos C-contiguous, any shape)."""
    flat = pos.reshape(-1)
    for i in range(flat.shape[0]):
        p = flat[i]
        if p >= 0:
            flat[i] = perm[p]


def split_blocks(indptr, indices, lo: int, hi: int, positions=()):
    """The CSR rows as PETSc's MPIAIJ 'diagonal' (columns lo..hi-1) and 'off-diagonal' blocks.

    Returns ``(n_diag, (d_ptr, d_idx), (o_ptr, o_idx))`` (d_idx renumbered from 0) and remaps
    every array of ``positions`` in place from CSR positions to positions in the buffer
    [diagonal values, off-diagonal values]. One pass in Numba, no temporaries of the size of
    the position arrays (which hold 144 entries per cell).
    """
    perm, nd, d_ptr, d_idx, o_ptr, o_idx = _split(np.asarray(indptr, dtype=np.int64),
                                                  np.asarray(indices, dtype=np.int64), int(lo), int(hi))
    if nd != len(indices):                       # else perm is the identity (one rank)
        for p in positions:
            _remap(p, perm)
    return perm, nd, (d_ptr, d_idx), (o_ptr, o_idx)


def build_csr(n_rows: int, blocks: list[tuple[np.ndarray, np.ndarray]]):
    """CSR pattern of ``n_rows`` local rows from element blocks.

    Each block is ``(rows (ne, k) local row or -1, cols (ne, m) global column or -1)``;
    returns ``(indptr, indices, [pos (ne, k, m) for each block])`` with ``pos`` the index into
    the CSR value array of every element entry (-1 where dropped).
    """
    rows_list = tuple(np.ascontiguousarray(r, dtype=np.int64) for r, _ in blocks)
    cols_list = tuple(np.ascontiguousarray(c, dtype=np.int64) for _, c in blocks)
    indptr, indices = _count_and_fill(n_rows, rows_list, cols_list)
    pos = [_positions(indptr, indices, r, c) for r, c in zip(rows_list, cols_list)]
    return indptr, indices, pos
