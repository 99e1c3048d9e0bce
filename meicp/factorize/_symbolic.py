"""Symbolic Cholesky analysis of a symmetric pattern under a given ordering: the column counts of
the factor L (the elimination tree built on the way), from which its entries and flops follow.

The algorithm walks, for each row i, the row subtree of the elimination tree: from every j < i
with M_ij ≠ 0 up the tree to the first node already marked for row i. Each step marks one
entry L_ik, so the work is O(|L|), a small fraction of the factorisation's O(Σ c_k²) flops. The
loop is compiled with numba when it is installed (the `fast` extra); without numba it runs in
Python only on patterns small enough for that (FALLBACK_MAX entries), and the caller gets None.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

#: without numba, the Python loop is run on patterns with at most this many stored entries
FALLBACK_MAX = 20_000

_KERNEL: list = []


def _counts_loop(n, indptr, indices, parent, mark, count):
    for i in range(n):
        mark[i] = i
        for p in range(indptr[i], indptr[i + 1]):
            k = indices[p]
            while k < i and mark[k] != i:
                mark[k] = i
                count[k] += 1
                if parent[k] == -1:
                    parent[k] = i
                k = parent[k]


def _kernel(entries: int):
    """The compiled loop (numba), or the Python one for small patterns, or None."""
    if not _KERNEL:
        try:
            import numba
        except ImportError:
            _KERNEL.append(None)
        else:
            _KERNEL.append(numba.njit(cache=True, nogil=True)(_counts_loop))
    if _KERNEL[0] is not None:
        return _KERNEL[0]
    return _counts_loop if entries <= FALLBACK_MAX else None


def column_counts(M: Any, order: np.ndarray | None = None) -> np.ndarray | None:
    """The below-diagonal entries of each column of L, LLᵀ = the symmetric pattern of M (that of
    |M| + |Mᵀ|) with rows and columns taken in ``order`` (the pivot sequence: ``order[k]`` is
    eliminated k-th; None: as given); None when the count cannot be made cheaply here."""
    S = sp.csr_matrix(M, copy=True)
    S.data = np.ones_like(S.data)
    S = (S + S.T).tocsr()
    if order is not None:
        S = S[order][:, order]
    lower = sp.tril(S, -1, format="csr")
    lower.sort_indices()
    kernel = _kernel(lower.nnz)
    if kernel is None:
        return None
    n = S.shape[0]
    parent = np.full(n, -1, dtype=np.int64)
    mark = np.full(n, -1, dtype=np.int64)
    count = np.zeros(n, dtype=np.int64)
    kernel(n, lower.indptr.astype(np.int64), lower.indices.astype(np.int64), parent, mark, count)
    return count


def cholesky_figures(count: np.ndarray) -> tuple[int, float]:
    """(entries of L with its diagonal, flops of the Cholesky factorisation Σ (c_k² + 2c_k + 1))
    from the column counts."""
    c = count.astype(np.float64)
    return int(count.sum()) + count.size, float(np.sum(c * c + 2.0 * c + 1.0))
