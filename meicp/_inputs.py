"""The input checks of the problem objects: matrices and free sets as given by a caller, validated
and normalised before any back-end sees them (every failure an InputError naming the fix); and
the facts about a matrix that the checks and the residual need (largest entry, 1-norm formed in
units of a power of two so that it cannot overflow, symmetry)."""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ._errors import InputError


def as_matrix(M, name: str):
    """Float64 CSR for sparse input, C-contiguous float64 ndarray for dense input. Complex input
    is accepted only when every imaginary part is zero (a cast would silently drop it)."""
    if sp.issparse(M):
        if M.ndim != 2:
            raise InputError(f"{name} must be 2-D, got {M.ndim}-D.")
        if np.iscomplexobj(M):                 # any format: look at the stored values in CSR
            M = sp.csr_matrix(M)
            refuse_imaginary(M.data, name)
            M = M.real
        M = sp.csr_matrix(M, dtype=np.float64)
        M.sum_duplicates()
        M.sort_indices()
        values = M.data
    else:
        try:
            M = np.asarray(M)
            if np.iscomplexobj(M):
                refuse_imaginary(M, name)
                M = M.real
            M = np.array(M, dtype=np.float64)
        except InputError:
            raise
        except (TypeError, ValueError) as exc:
            raise InputError(
                f"{name} must be a real matrix (numpy array or scipy.sparse): {exc}") from None
        if M.ndim != 2:
            raise InputError(f"{name} must be a 2-D matrix, got shape {M.shape}.")
        values = M
    if M.shape[0] != M.shape[1]:
        raise InputError(f"{name} must be square, got shape {M.shape}.")
    if M.shape[0] == 0:
        raise InputError(f"{name} is empty (0×0): a problem needs at least one unknown.")
    bad = ~np.isfinite(values)
    if bad.any():
        raise InputError(f"{name} has {int(bad.sum())} NaN or Inf entries: every entry must be "
                         "finite.")
    return M


def refuse_imaginary(values: np.ndarray, name: str) -> None:
    """InputError when a complex array has an entry with a nonzero imaginary part: the MEiCP is
    real, and casting would keep only the real part without a word."""
    imag = np.abs(np.imag(values))
    bad = imag != 0
    if bad.any():
        raise InputError(
            f"{name} is complex with {int(bad.sum())} entries of nonzero imaginary part (largest "
            f"|Im| = {float(imag.max()):.3g}): the MEiCP is real; pass the real part (numpy.real) "
            "if the imaginary part is round-off.")


def free_mask(free, n: int) -> np.ndarray:
    """Boolean mask of length n from None, a boolean mask or an index array."""
    if free is None:
        return np.zeros(n, dtype=bool)
    arr = np.asarray(free)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise InputError(f"free as a boolean mask must have length n = {n}, got shape "
                             f"{arr.shape}.")
        return arr.copy()
    arr = arr.ravel()
    if arr.size == 0:
        return np.zeros(n, dtype=bool)
    if not np.issubdtype(arr.dtype, np.integer):
        if np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise InputError("free must be a boolean mask or integer indices, got dtype "
                             f"{arr.dtype}.")
    if arr.min() < 0 or arr.max() >= n:
        raise InputError(
            f"free indices must lie in [0, {n - 1}], got range [{arr.min()}, {arr.max()}]: "
            "indices are 0-based positions in x.")
    mask = np.zeros(n, dtype=bool)
    mask[arr] = True
    return mask


def exponent(value: float) -> int:
    """e with value = m·2^e, 0.5 <= m < 1 (0 for 0): the power of two that scales value to order
    one."""
    return int(np.frexp(value)[1]) if value > 0 else 0


def max_abs(M) -> float:
    """The largest |entry| of a dense or sparse matrix (0 for an empty pattern)."""
    if sp.issparse(M):
        return float(abs(M).max()) if M.nnz else 0.0
    return float(np.abs(M).max(initial=0.0))


def scaled_norm1(M, e: int) -> float:
    """‖M·2^−e‖₁: scaling by a power of two first (exact) keeps the column sums finite."""
    if sp.issparse(M):
        T = abs(M).tocsr()
        T.data = np.ldexp(T.data, -e)
        sums = np.asarray(T.sum(axis=0)).ravel()
    else:
        sums = np.ldexp(np.abs(M), -e).sum(axis=0)
    return float(np.max(sums, initial=0.0))


def ldexp_safe(m: float, e: int) -> float:
    """m·2^e, inf where that leaves the float range."""
    try:
        return math.ldexp(m, e)
    except OverflowError:
        return math.inf


def matrix_norm1(M) -> float:
    """‖M‖₁, the largest column sum of |M|, summed after scaling by a power of two so that no
    partial sum overflows (inf only when the norm itself exceeds the float range)."""
    e = exponent(max_abs(M))
    return ldexp_safe(scaled_norm1(M, e), e)


def is_symmetric_to(M, norm1: float) -> bool:
    if sp.issparse(M):
        D = M - M.T
        asym = float(abs(D).max()) if D.nnz else 0.0
    else:
        asym = float(np.abs(M - M.T).max())
    return symmetric_within(asym, norm1)


def symmetric_within(asym: float, norm1: float) -> bool:
    """max|M − Mᵀ| = ``asym`` is within 1e-12 of ‖M‖₁ = ``norm1`` (:func:`is_symmetric_to`)."""
    return asym <= 1e-12 * max(norm1, np.finfo(float).tiny)


def is_symmetric(M) -> bool:
    """M symmetric to 1e-12 relative to ‖M‖₁ (the test MEiCP.is_symmetric applies to A and B)."""
    return is_symmetric_to(M, matrix_norm1(M))
