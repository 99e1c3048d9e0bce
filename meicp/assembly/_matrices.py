"""Adjacency, stiffness, viscosity, geometric stiffness and mass matrices (2n × 2n, CSR).

For the bond i–j at angle θ to the X axis, O = [[c², cs], [cs, s²]] (c = cos θ, s = sin θ).
  adjacency (the seed's A):  O in blocks (i, j), (j, i); added to (i, i), (j, j)
  stiffness K = Σ k_ij·[[O, −O], [−O, O]]     viscosity = Σ μ_ij·[[O, −O], [−O, O]]
  geometric   = Σ (N_ij/L_ij)·[[P, −P], [−P, P]],  P = I − O,  N_ij the axial force (tension > 0)
  mass        = diag(m_i ⊗ I₂)

Assembly is vectorised and duplicate-free: each bond owns its two off-diagonal 2×2 blocks and
the diagonal blocks are bincount sums. :class:`BondGraph` computes once where every block's four
scalars go in the CSR arrays; a matrix is then a handful of scatters, O(m + n) time and memory.
Every bond matrix shares that one sparsity pattern (explicit zeros kept), so K, the viscosity
matrix and the geometric stiffness add without changing it.

Over 400 lines: one concern, the bond matrices and the CSR layout they share: BondGraph lays the
pattern out once and every matrix function is a few scatters into it; about a third of the lines
are the numpydoc sections of BondGraph's methods and of the public functions.
"""
from __future__ import annotations

import sys
import weakref

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._errors import InputError
from ._bonding import compiled_loops
from ._points import check_points


def check_bonds(points, bond_array, values: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(points, bonds) validated: bonds an (m, 2) int array of distinct in-range indices (the
    indices themselves only with ``values``: BondGraph's compiled pass checks them otherwise)."""
    pts = check_points(points)
    b = np.asarray(bond_array)
    if b.size == 0:
        b = b.reshape(0, 2)
    if b.ndim != 2 or b.shape[1] != 2:
        raise InputError("bonds must be an (m, 2) integer array of point index pairs, got shape "
                         f"{b.shape}.")
    if not np.issubdtype(b.dtype, np.integer):
        raise InputError(f"bonds must hold integer point indices, got dtype {b.dtype}.")
    b = b.astype(np.int64, copy=False)
    n = pts.shape[0]
    if not values:
        return pts, b
    if b.size and (b.min() < 0 or b.max() >= n):
        raise InputError(f"bond indices must lie in [0, {n - 1}] (0-based point numbers).")
    if np.any(b[:, 0] == b[:, 1]):
        raise InputError("a bond joins a point to itself: each bond needs two different points.")
    return pts, b


def _per_bond(values, m: int, name: str, nonnegative: bool) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 0:
        v = np.full(m, float(v))
    if v.shape != (m,):
        raise InputError(f"{name} must be a scalar or one value per bond ({m}), got shape "
                         f"{v.shape}.")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} has NaN or Inf values: every bond constant must be finite.")
    if nonnegative and np.any(v < 0):
        raise InputError(f"{name} must be >= 0 on every bond, got a minimum of {v.min():g}.")
    return v


class BondGraph:
    """The bonds of a point set with their geometry and the CSR layout shared by every bond matrix.

    Built once per (points, bonds); each matrix then costs a few scatters of its values.
    Bonds are stored with i < j in lexicographic order; ``order`` maps the caller's bond list to
    that order, and per-bond values given in the caller's order are permuted with it.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2), each pair once, in any order.

    Attributes
    ----------
    points : ndarray
        The points, (n, 2), as float.
    n, m : int
        The numbers of points and of bonds.
    i, j : ndarray of int
        The bonds' ends, (m,), i < j, in lexicographic order.
    order : ndarray of int or None
        The permutation from the caller's bond list to that order (None when it is that
        order already).
    length : ndarray
        Each bond's length L, (m,), in the points' length unit.
    c, s : ndarray
        cos θ and sin θ of each bond's angle θ to the x axis, (m,).

    Raises
    ------
    InputError
        Bad points or bonds: indices out of range, a bond from a point to itself, a bond listed
        twice, coinciding points.
    """

    def __init__(self, points: ArrayLike, bond_array: ArrayLike):
        loops = compiled_loops(np.shape(points)[0]) if np.ndim(points) == 2 else None
        if loops is not None and self._compiled_geometry(loops, points, bond_array):
            self._layout()
            return
        pts, b = check_bonds(points, bond_array)
        n, m = pts.shape[0], b.shape[0]
        lo, hi = np.minimum(b[:, 0], b[:, 1]), np.maximum(b[:, 0], b[:, 1])
        key = lo * n + hi
        if m > 1 and np.all(key[1:] > key[:-1]):
            self.order = None
        else:
            self.order = np.argsort(key, kind="stable")
            key = key[self.order]
            if m > 1 and np.any(key[1:] == key[:-1]):
                k = int(np.argmax(key[1:] == key[:-1]))
                raise InputError(f"bond {key[k] // n}–{key[k] % n} is listed twice: list each pair "
                                 "once.")
            lo, hi = key // n, key % n
        self.points, self.n, self.m = pts, n, m
        self.i, self.j = np.ascontiguousarray(lo), np.ascontiguousarray(hi)
        x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        dx, dy = x[self.j] - x[self.i], y[self.j] - y[self.i]
        self.length = np.hypot(dx, dy)
        if np.any(self.length == 0.0):
            k = int(np.argmax(self.length == 0.0))
            raise InputError(f"points {lo[k]} and {hi[k]} coincide: a bond needs two distinct "
                             "points; "
                             "remove duplicate points.")
        self.c, self.s = dx / self.length, dy / self.length
        self._layout()

    def _compiled_geometry(self, loops, points, bond_array) -> bool:
        """The bonds' columns and geometry in one compiled pass (large models); False when the
        bonds are not in BondGraph's order (the numpy path sorts them). The same values and
        the same errors as that path."""
        pts, b = check_bonds(points, bond_array, values=False)
        n, m = pts.shape[0], b.shape[0]
        x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        problem, where, i, j, length, c, s = loops.bond_geometry(n, x, y,
                                                                 np.ascontiguousarray(b))
        if problem == 1:
            raise InputError(f"bond indices must lie in [0, {n - 1}] (0-based point numbers).")
        if problem == 2:
            raise InputError("a bond joins a point to itself: each bond needs two different "
                             "points.")
        if problem == 3 or m < 2:
            return False
        if problem == 4:
            raise InputError(f"points {i[where]} and {j[where]} coincide: a bond needs two "
                             "distinct points; remove duplicate points.")
        self.order = None
        self.points, self.n, self.m = pts, n, m
        self.i, self.j, self.length, self.c, self.s = i, j, length, c, s
        return True

    def _layout(self):
        """Where each block's scalars go in the CSR arrays.

        Block row r (dofs 2r, 2r+1) holds its blocks in column order: lower blocks (j = r,
        ordered by i), the diagonal block, upper blocks (i = r, ordered by j). Scalar row 2r
        holds the first row of each of those blocks, row 2r+1 the second, so a block's
        [xx, xy] sit side by side at an even position p0 and its [xy, yy] at p1 = p0 + 2·nb_r.
        Side-by-side pairs are written as one complex (values) or one int64 (column pairs).
        Large graphs are laid out by one compiled loop when numba is installed
        (meicp.assembly._compiled.csr_rows), which writes every row in memory order and keeps,
        instead of each block's positions, each row's lower bonds: every bond matrix is then
        written row by row too (bond_matrix_rows). The numpy path gives the same arrays.
        """
        n, m, i, j = self.n, self.m, self.i, self.j
        nnz = 4 * (2 * m + n)                                        # 2m + n blocks of 4
        idx_dtype = np.int32 if 2 * n < 2**31 else np.int64
        indices = np.empty(nnz, dtype=idx_dtype)
        loops = compiled_loops(n)
        self._rows = None
        if loops is not None:
            indptr, *self._rows = loops.csr_rows(n, i, j, indices)
        else:
            indptr = self._layout_numpy(indices)
        self._indptr = indptr.astype(idx_dtype)
        self._indices = indices
        self._nnz = nnz

    def _layout_numpy(self, indices):
        n, m, i, j = self.n, self.m, self.i, self.j
        n_upper = np.bincount(i, minlength=n)
        n_lower = np.bincount(j, minlength=n)
        nb = n_lower + 1 + n_upper                                   # blocks per block row
        bptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(nb, out=bptr[1:])
        first_i = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(n_upper, out=first_i[1:])
        rank_upper = np.arange(m) - first_i[i]                       # bonds sorted by (i, j)
        by_j = np.argsort(j, kind="stable")                          # → sorted by (j, i)
        first_j = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(n_lower, out=first_j[1:])
        rank_lower = np.empty(m, dtype=np.int64)
        rank_lower[by_j] = np.arange(m) - first_j[j[by_j]]
        nodes = np.arange(n)
        # pair positions (half the scalar position) of [row 0 of block, row 1 of block]
        parts = ((j, i, rank_lower), (nodes, nodes, n_lower), (i, j, n_lower[i] + 1 + rank_upper))
        positions = []
        packable = indices.dtype == np.int32 and sys.byteorder == "little"
        pair_view = indices.view(np.int64) if packable else None
        for r, col, slot in parts:
            q0 = 2 * bptr[r] + slot
            q1 = q0 + nb[r]
            positions.append((q0, q1))
            if packable:  # the pair (2c, 2c+1) as one little-endian int64
                packed = (2 * col) | ((2 * col + 1) << 32)
                pair_view[q0] = packed
                pair_view[q1] = packed
            else:
                indices[2 * q0], indices[2 * q0 + 1] = 2 * col, 2 * col + 1
                indices[2 * q1], indices[2 * q1 + 1] = 2 * col, 2 * col + 1
        self._positions = tuple(positions)
        indptr = np.empty(2 * n + 1, dtype=np.int64)
        indptr[0:-1:2] = 4 * bptr[:-1]
        indptr[1::2] = 4 * bptr[:-1] + 2 * nb
        indptr[-1] = 4 * bptr[-1]
        return indptr

    @classmethod
    def of(cls, points: ArrayLike, bond_array: ArrayLike) -> "BondGraph":
        """The BondGraph of (points, bonds), reused while the same two arrays come back unchanged.

        adjacency_matrix, stiffness_matrix, viscosity_matrix and geometric_stiffness take their
        graph from here, so consecutive calls on one model lay it out once. One graph is kept:
        the last one built here from two numpy arrays, forgotten as soon as either array is
        garbage-collected. A call reuses it only when its arrays hold the same values (compared
        in full: about 1 % of building the graph); other inputs get a new graph.

        Parameters
        ----------
        points : array_like
            The n points, (n, 2).
        bond_array : array_like of int
            The bonds, (m, 2).

        Returns
        -------
        BondGraph
            The graph, the cached one when both arrays are unchanged numpy arrays.
        """
        global _last_graph
        if not (isinstance(points, np.ndarray) and isinstance(bond_array, np.ndarray)):
            return cls(points, bond_array)
        last = _last_graph
        if (last is not None and points.shape == last.points.shape
                and bond_array.shape == last.bonds.shape
                and np.array_equal(points, last.points) and np.array_equal(bond_array, last.bonds)):
            return last.graph
        # built from copies: the graph must not keep the caller's arrays alive, and the copies
        # are the values a later call is compared with
        bonds_copy = np.array(bond_array)
        graph = cls(np.array(points, dtype=np.float64), bonds_copy)
        _last_graph = _CachedGraph(graph, bonds_copy, points, bond_array)
        return graph

    def per_bond(self, values: ArrayLike | float, name: str, nonnegative: bool) -> np.ndarray:
        """Per-bond values (scalar, or one per bond in the caller's order) in this graph's order.

        Parameters
        ----------
        values : float or array_like
            One value for all bonds, or one per bond (m,) in the caller's order.
        name : str
            What the values are, for the error message.
        nonnegative : bool
            Whether a negative value is an error.

        Returns
        -------
        ndarray
            The values, (m,), in the graph's order.

        Raises
        ------
        InputError
            Not a scalar or (m,), a NaN or Inf, or (``nonnegative``) a negative value.
        """
        v = _per_bond(values, self.m, name, nonnegative)
        return v if self.order is None else v[self.order]

    def assemble(self, xx: np.ndarray, xy: np.ndarray, yy: np.ndarray,
                 off_sign: float) -> sp.csr_matrix:
        """Σ over bonds of [[X, off_sign·X], [off_sign·X, X]] on the dofs of each bond's ends.

        X = [[xx, xy], [xy, yy]], one value per bond in the graph's order; every bond matrix
        of the graph has this one sparsity pattern.

        Parameters
        ----------
        xx, xy, yy : ndarray
            The entries of each bond's 2×2 block X, (m,), graph order.
        off_sign : float
            The sign of the off-diagonal blocks (+1 for the adjacency, −1 for a stiffness).

        Returns
        -------
        scipy.sparse.csr_matrix
            2n × 2n, sorted indices.
        """
        if self._rows is not None:       # laid out by the compiled loops: written row by row
            data = compiled_loops(self.n).bond_matrix_rows(self.n, xx, xy, yy, float(off_sign),
                                                           *self._rows)
            A = sp.csr_matrix((data, self._indices, self._indptr),
                              shape=(2 * self.n, 2 * self.n))
            A.has_sorted_indices = True
            return A
        n, i, j = self.n, self.i, self.j
        data = np.empty(self._nnz)
        pairs = data.view(np.complex128)  # data[2q], data[2q+1] = value.real, value.imag
        (lo0, lo1), (d0, d1), (up0, up1) = self._positions
        z = np.empty(self.m, dtype=np.complex128)
        z.real, z.imag = xx, xy
        z *= off_sign
        pairs[lo0] = z
        pairs[up0] = z
        z.real, z.imag = xy, yy
        z *= off_sign
        pairs[lo1] = z
        pairs[up1] = z
        dxx, dxy, dyy = (np.bincount(i, v, minlength=n) + np.bincount(j, v, minlength=n)
                         for v in (xx, xy, yy))
        pairs[d0] = dxx + 1j * dxy
        pairs[d1] = dxy + 1j * dyy
        A = sp.csr_matrix((data, self._indices, self._indptr), shape=(2 * n, 2 * n))
        A.has_sorted_indices = True
        return A

    def adjacency(self) -> sp.csr_matrix:
        """The seed's adjacency matrix A, 2n × 2n (see :func:`adjacency_matrix`).

        Returns
        -------
        scipy.sparse.csr_matrix
            O_ij in the off-diagonal blocks of each bond, Σ O on the diagonal blocks.
        """
        c, s = self.c, self.s
        return self.assemble(c * c, c * s, s * s, +1.0)

    def stiffness(self, k: ArrayLike | float) -> sp.csr_matrix:
        """The elastic stiffness K = Σ k_ij·[[O, −O], [−O, O]], 2n × 2n.

        Parameters
        ----------
        k : float or array_like
            The spring constant, one for all or one per bond in the caller's order (force per
            unit length), >= 0.

        Returns
        -------
        scipy.sparse.csr_matrix
            K.
        """
        kk = self.per_bond(k, "k (stiffness)", nonnegative=True)
        c, s = self.c, self.s
        return self.assemble(kk * c * c, kk * c * s, kk * s * s, -1.0)

    def viscosity(self, mu: ArrayLike | float) -> sp.csr_matrix:
        """The viscosity (dashpot) matrix Σ μ_ij·[[O, −O], [−O, O]], 2n × 2n.

        Parameters
        ----------
        mu : float or array_like
            The dashpot constant, one for all or one per bond in the caller's order (force·time
            per unit length), >= 0.

        Returns
        -------
        scipy.sparse.csr_matrix
            The viscosity matrix.
        """
        mm = self.per_bond(mu, "mu (viscosity)", nonnegative=True)
        c, s = self.c, self.s
        return self.assemble(mm * c * c, mm * c * s, mm * s * s, -1.0)

    def geometric(self, forces: ArrayLike | float) -> sp.csr_matrix:
        """The geometric stiffness of a pre-stress Σ (N_ij/L_ij)·[[P, −P], [−P, P]], P = I − O.

        Parameters
        ----------
        forces : float or array_like
            The axial force N, one for all or one per bond in the caller's order (tension
            > 0, compression < 0).

        Returns
        -------
        scipy.sparse.csr_matrix
            2n × 2n.
        """
        g = self.per_bond(forces, "forces", nonnegative=False) / self.length
        c, s = self.c, self.s
        return self.assemble(g * (1 - c * c), -g * c * s, g * (1 - s * s), -1.0)

    def axial_strain(self, strain: ArrayLike) -> np.ndarray:
        """tᵀ ε t per bond (graph order) for a homogeneous small strain ε (2×2).

        Parameters
        ----------
        strain : array_like
            ε, 2×2 (only its symmetric part stretches bonds); or a strain rate, for the rate
            of stretching.

        Returns
        -------
        ndarray
            The axial strain of each bond, (m,), graph order.

        Raises
        ------
        InputError
            ``strain`` not a finite 2×2 tensor.
        """
        eps = np.asarray(strain, dtype=np.float64)
        if eps.shape != (2, 2) or not np.all(np.isfinite(eps)):
            raise InputError(f"strain must be a finite 2×2 tensor, got {eps!r}.")
        eps = 0.5 * (eps + eps.T)  # only the symmetric part stretches bonds
        c, s = self.c, self.s
        return c * c * eps[0, 0] + 2 * c * s * eps[0, 1] + s * s * eps[1, 1]


class _CachedGraph:
    """BondGraph.of's one entry: the graph, the values it was built from, and weak references to
    the caller's arrays that drop the entry when either array goes."""

    def __init__(self, graph, bonds_copy, points, bond_array):
        self.graph, self.points, self.bonds = graph, graph.points, bonds_copy
        # the callback is a module function: a bound method would make a reference cycle that
        # keeps a replaced entry's memory until the cyclic garbage collector runs
        self.refs = (weakref.ref(points, _forget_graph), weakref.ref(bond_array, _forget_graph))


def _forget_graph(dead_ref):
    global _last_graph
    if _last_graph is not None and any(dead_ref is r for r in _last_graph.refs):
        _last_graph = None


_last_graph: _CachedGraph | None = None


def adjacency_matrix(points: ArrayLike, bond_array: ArrayLike) -> sp.csr_matrix:
    """The seed's adjacency matrix A (2n × 2n): O_ij off the diagonal, Σ O on the diagonal blocks.

    Symmetric; the trace of diagonal block i is the number of bonds of point i; blocks of
    unconnected pairs are zero.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2).

    Returns
    -------
    scipy.sparse.csr_matrix
        A, 2n × 2n.
    """
    return BondGraph.of(points, bond_array).adjacency()


def stiffness_matrix(points: ArrayLike, bond_array: ArrayLike,
                     k: ArrayLike | float) -> sp.csr_matrix:
    """Elastic stiffness K = Σ k_ij·[[O, −O], [−O, O]] (k: scalar or one value per bond, >= 0).

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2).
    k : float or array_like
        The spring constant, one for all or one per bond (force per unit length), >= 0.

    Returns
    -------
    scipy.sparse.csr_matrix
        K, 2n × 2n.
    """
    return BondGraph.of(points, bond_array).stiffness(k)


def viscosity_matrix(points: ArrayLike, bond_array: ArrayLike,
                     mu: ArrayLike | float) -> sp.csr_matrix:
    """Viscosity (dashpot) matrix Σ μ_ij·[[O, −O], [−O, O]].

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2).
    mu : float or array_like
        The dashpot constant, one for all or one per bond (force·time per unit length), >= 0.

    Returns
    -------
    scipy.sparse.csr_matrix
        2n × 2n.
    """
    return BondGraph.of(points, bond_array).viscosity(mu)


def geometric_stiffness(points: ArrayLike, bond_array: ArrayLike,
                        forces: ArrayLike | float) -> sp.csr_matrix:
    """Geometric stiffness of pre-stress: Σ (N_ij/L_ij)·[[P, −P], [−P, P]], P = I − O.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2).
    forces : float or array_like
        The axial force N per bond (tension > 0, compression < 0), one for all or one per
        bond.

    Returns
    -------
    scipy.sparse.csr_matrix
        2n × 2n (force per unit length).
    """
    return BondGraph.of(points, bond_array).geometric(forces)


def mass_matrix(masses: ArrayLike) -> sp.csr_array:
    """Diagonal mass matrix diag(m_i ⊗ I₂) from one (positive) mass per point.

    Parameters
    ----------
    masses : array_like
        One mass per point, (n,), each positive and finite.

    Returns
    -------
    scipy.sparse.csr_array
        2n × 2n, diagonal.

    Raises
    ------
    InputError
        No masses, or one that is not positive and finite.
    """
    m = np.asarray(masses, dtype=np.float64).ravel()
    if m.size == 0:
        raise InputError("masses is empty: one mass per point is needed.")
    if not np.all(np.isfinite(m)) or np.any(m <= 0):
        raise InputError("every mass must be positive and finite.")
    return sp.diags_array(np.repeat(m, 2), format="csr")


def pair_constants(labels: ArrayLike, bond_array: ArrayLike, aa: float, bb: float,
                   ab: float | None = None) -> np.ndarray:
    """Per-bond constant by material pair: A–A → aa, B–B → bb, A–B → ab.

    The interface default is the series (harmonic-mean) value 2·aa·bb/(aa + bb): two half-bonds,
    one in each material, in series.

    Parameters
    ----------
    labels : array_like of int
        The material of each point, (n,): 0 for A, 1 for B.
    bond_array : array_like of int
        The bonds, (m, 2).
    aa, bb : float
        The constants of A–A and B–B bonds.
    ab : float, optional
        The constant of A–B bonds (default: their series value).

    Returns
    -------
    ndarray
        The constant of each bond, (m,), in the order of ``bond_array``.
    """

    lab = np.asarray(labels)
    b = np.asarray(bond_array, dtype=np.int64).reshape(-1, 2)
    if ab is None:
        ab = 2.0 * aa * bb / (aa + bb) if aa + bb > 0 else 0.0
    la, lb = lab[b[:, 0]], lab[b[:, 1]]
    return np.where(la == lb, np.where(la == 0, aa, bb), ab).astype(np.float64)
