"""Exact CSR sparsity of the owned rows and the element-to-CSR position maps (Numba)."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _count_and_fill(n_rows, rows_list, cols_list):
    # rows_list / cols_list: tuples of (ne, k) / (ne, m) blocks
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
    # sort + unique per row
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    out = np.empty(ptr[-1], dtype=np.int64)
    k = 0
    for r in range(n_rows):
        seg = np.sort(buf[ptr[r]:ptr[r + 1]])
        last = -1
        for c in seg:
            if c != last:
                out[k] = c
                k += 1
                last = c
        indptr[r + 1] = k
    return indptr, out[:k].copy()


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


def build_csr(n_rows: int, blocks: list[tuple[np.ndarray, np.ndarray]]):
    """CSR pattern of ``n_rows`` local rows from element blocks.

    Each block is ``(rows (ne, k) local row or -1, cols (ne, m) global column or -1)``;
    returns ``(indptr, indices, [pos (ne, k, m) for each block])`` with ``pos`` the index into
    the CSR value array of every element entry (-1 where dropped).
    """
    rows_list = tuple(np.ascontiguousarray(r, dtype=np.int64) for r, _ in blocks)
    cols_list = tuple(np.ascontiguousarray(c, dtype=np.int64) for _, c in blocks)
    indptr, indices = _count_and_fill(n_rows, numba.typed.List(rows_list), numba.typed.List(cols_list))
    pos = [_positions(indptr, indices, r, c) for r, c in zip(rows_list, cols_list)]
    return indptr, indices, pos
