"""Bloch reduction of a lattice operator: one wavelength of an x-periodic lattice from one column.

A lattice that repeats along x with the spacing a, loaded uniformly along x, has operators that
commute with a shift by a: their modes are u(x) = û·e^{ikx}, and the operator acting on them
is the symbol Â(k) = Σ_s A_{0,s}·e^{iks·a}, the couplings of one column to its neighbours
weighted by the phase. :func:`bloch_strip` forms it from a matrix assembled on a few columns of
the lattice (the middle column's rows hold every coupling when bonds and cells reach one column
either way), so the strip is exactly the infinite periodic lattice at the wavenumber k, for any
real k. When the lattice is also symmetric under x → −x, the substitution û_x = i·a_x makes
Â(k) real: the modes u = Re(û·e^{ikx}), u_x = −a_x·sin kx, u_y = b_y·cos kx, the ones a cell
of half a wavelength between symmetry walls (u_x = 0) holds, so a fold cell of width λ/2 has
the strip's eigenvalues at k = 2π/λ. :func:`bloch_symbol` does the same in both directions
around one point, for a homogeneous lattice (the effective continuum behind a plane wave).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._errors import InputError


def bloch_strip(matrix: sp.spmatrix | sp.sparray | np.ndarray, points: ArrayLike,
                column: ArrayLike, wavenumber: float, *, real: bool = True) -> sp.csr_matrix:
    """The strip operator of ``matrix`` at the wavenumber k along x.

    Parameters
    ----------
    matrix : sparse (2n × 2n)
        Assembled on a lattice of at least three columns (rows of equal y across columns).
    points : (n, 2) array
    column : (r,) int array
        The points of one interior column, in the order of the strip's rows.
    wavenumber : float
        k (per unit length).
    real : bool
        Return the real form (u_x = i·a_x), checking that it is real (an x-symmetric lattice);
        else the complex Hermitian one.

    Returns
    -------
    scipy.sparse.csr_matrix
        2r × 2r (dofs 2j, 2j + 1: u_x, u_y of row j); complex Hermitian when ``real`` is
        False.

    Raises
    ------
    InputError
        A matrix that is not 2n × 2n, a column whose heights repeat, couplings to heights
        without a strip row, or (``real``) a lattice that is not symmetric under x → −x.
    """
    pts = np.asarray(points, dtype=np.float64)
    col = np.asarray(column, dtype=np.int64)
    M = sp.csr_matrix(matrix)
    n = len(pts)
    if M.shape != (2 * n, 2 * n):
        raise InputError(f"matrix must be 2n × 2n for n = {n} points, got {M.shape}.")
    scale = float(np.ptp(pts[:, 1])) or 1.0
    ys = pts[col, 1]
    order = np.argsort(ys)
    if np.any(np.diff(ys[order]) <= 1e-9 * scale):
        raise InputError("the column's points must have distinct heights (one per strip row).")
    # every point's strip row: the column point at the same height
    where = np.searchsorted(ys[order], pts[:, 1])
    where = np.clip(where, 0, len(col) - 1)
    same = np.abs(ys[order][where] - pts[:, 1]) <= 1e-9 * scale
    row_of = np.where(same, order[where], -1)
    dofs = np.concatenate([2 * col, 2 * col + 1])
    sub = M[dofs].tocoo()
    comp = np.concatenate([np.zeros(len(col), int), np.ones(len(col), int)])
    strip_row = np.concatenate([np.arange(len(col))] * 2)
    r_row, r_comp = strip_row[sub.row], comp[sub.row]
    q_point, q_comp = sub.col // 2, sub.col % 2
    q_row = row_of[q_point]
    if np.any(q_row < 0):
        raise InputError("the column couples to points at heights without a strip row: the "
                         "lattice's rows must line up.")
    phase = np.exp(1j * float(wavenumber) * (pts[q_point, 0] - pts[col[r_row], 0]))
    Z = sp.csr_matrix((sub.data * phase, (2 * r_row + r_comp, 2 * q_row + q_comp)),
                      shape=(2 * len(col), 2 * len(col)))
    if not real:
        return Z
    d = np.where(np.arange(2 * len(col)) % 2 == 0, 1j, 1.0)
    R = (sp.diags_array(d.conj()) @ Z @ sp.diags_array(d)).tocsr()
    big = max(float(abs(R).max()), 1e-300)
    if R.nnz and float(abs(R.imag).max()) > 1e-10 * big:
        raise InputError("the strip operator is not real in the sin/cos form: the lattice or its "
                         "load is not symmetric under x → −x (use real=False).")
    return sp.csr_matrix(R.real)


def bloch_symbol(matrix: sp.spmatrix | sp.sparray | np.ndarray, points: ArrayLike,
                 point: int, wavevector: ArrayLike) -> np.ndarray:
    """The 2 × 2 symbol Σ_q A_{p,q}·e^{ik·(x_q − x_p)} of ``matrix`` at one interior point p.

    On a homogeneous lattice this is the operator acting on the plane wave û·e^{ik·x}.

    Parameters
    ----------
    matrix : sparse or ndarray
        The operator, 2n × 2n.
    points : array_like
        The n points, (n, 2).
    point : int
        The interior point p (its bonds and cells all inside the lattice).
    wavevector : array_like
        k = (k_x, k_y), per unit length.

    Returns
    -------
    ndarray of complex
        The symbol, 2 × 2 (rows and columns u_x, u_y).
    """

    pts = np.asarray(points, dtype=np.float64)
    M = sp.csr_matrix(matrix)
    k = np.asarray(wavevector, dtype=np.float64).reshape(2)
    rows = M[[2 * point, 2 * point + 1]].tocoo()
    q = rows.col // 2
    phase = np.exp(1j * ((pts[q] - pts[point]) @ k))
    out = np.zeros((2, 2), dtype=np.complex128)
    np.add.at(out, (rows.row, rows.col % 2), rows.data * phase)
    return out
