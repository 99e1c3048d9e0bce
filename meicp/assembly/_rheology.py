"""Continuum materials on a square lattice: bond viscosities from (η, n), the area-rate term and
the pre-stress of a viscous base flow acting on the perturbed geometry.

The lattice (spacing a, each point bonded to its 4 axial and 4 diagonal neighbours) is cut into
square cells; each cell holds one material. A dashpot of constant μ between two points carries
the force μ·(t·Δv)·t, so the bonds of one cell give the stress σ = Σ μ·L²/a²·(t⊗t⊗t⊗t):D. For
the square lattice this is, in the lattice axes (D the strain rate),

    (σ_xx − σ_yy)/2 = μ_axial · (D_xx − D_yy)/2     σ_xy = 2·μ_diagonal · D_xy
    (σ_xx + σ_yy)/2 = (μ_axial + 2μ_diagonal)/2 · (D_xx + D_yy)

a normal viscosity μ_axial/2, a shear viscosity μ_diagonal and a bulk viscosity
(μ_axial + 2μ_diagonal)/2 (meicp.physics.lattice_properties measures them from the assembled
matrices). A power-law fluid (stress exponent n) linearised about a base flow whose principal
axes are the lattice axes has the tangent viscosity η/n for normal-stress and η for shear
perturbations (Smith 1977), so :func:`bond_viscosities` gives axial bonds 2η/n and diagonal
bonds η: orientation-dependent bond viscosities (isotropic, 2η and η, at n = 1). Each cell owns
half of its edge bonds and all of its diagonals, so an interface on a point row gives its
bonds the mean of the two materials, and a boundary (a symmetry wall) half a bond.

A central-force lattice is compressible: its bulk viscosity is (1 + 1/n)·η. The area-rate term
(:func:`area_rate_matrix`) adds κ·(div v)² per cell, κ = β·η, from the cell's mean velocity
gradient (its four corners: the one-point rule of a bilinear element, the selective reduced
integration that does not lock), so that β ≫ 1 makes the flow nearly incompressible.

The pre-stress (:func:`prestress_matrix`): a base flow with Cauchy stress σ⁰ (uniform in each
cell) acts on a perturbation u of the geometry through the nominal stress's first-order part
(div u)·σ⁰ − ∇u·σ⁰, whose divergence vanishes where σ⁰ is uniform: the force falls on the
interfaces, where σ⁰_xx jumps, as the shear traction [σ⁰_xx]·∂ζ/∂x of the continuum theory
(Fletcher 1977). With the cells' one-point gradients this cancellation is exact on the lattice
too (the difference and mean operators commute), so D (C·v = D·u) has nonzero entries only on
the points of interface rows. D is not symmetric: the pre-stress pushes tangentially in
proportion to the slope of the normal displacement.

Over 400 lines: one concern, continuum materials on the lattice's cells: the cell gradients
serve the area-rate term, the pre-stress and (through the cells) the bond viscosities; about a
third of the lines are the numpydoc sections of the public names.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._errors import InputError

#: κ/η of the area-rate term in the scenes' continuum model: its compressibility moves no growth
#: rate of meicp.bench.theory by more than 0.05 % (κ = 10³η left 7 % in a thin free-slip channel)
AREA_RATE = 1e5


def lattice_cells(nx: int, ny: int) -> np.ndarray:
    """The (nx − 1)(ny − 1) square cells of a lattice numbered row by row (x fastest).

    Parameters
    ----------
    nx, ny : int
        The lattice's points per row and rows (meicp.assembly.lattice), each >= 2.

    Returns
    -------
    ndarray of int
        The cells, ((nx − 1)(ny − 1), 4): corner indices (lower left, lower right, upper left,
        upper right), cells numbered row by row.

    Raises
    ------
    InputError
        nx or ny < 2.
    """
    if nx < 2 or ny < 2:
        raise InputError(f"a lattice of cells needs nx, ny >= 2, got {nx}, {ny}.")
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    p = (j * nx + i).ravel()
    return np.column_stack([p, p + 1, p + nx, p + nx + 1])


def _check_cells(points: np.ndarray, cells) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells as an (m, 4) int array of axis-parallel rectangles; their widths and heights."""
    c = np.asarray(cells)
    if c.ndim != 2 or c.shape[1] != 4 or not np.issubdtype(c.dtype, np.integer):
        raise InputError(f"cells must be an (m, 4) integer array of corner indices, got {c.shape}.")
    if c.size and (c.min() < 0 or c.max() >= len(points)):
        raise InputError("cell corner indices must be point numbers.")
    p = points[c]
    dx, dy = p[:, 1, 0] - p[:, 0, 0], p[:, 2, 1] - p[:, 0, 1]
    tol = 1e-9 * np.maximum(np.abs(dx), np.abs(dy))
    if (np.any(dx <= 0) or np.any(dy <= 0)
            or np.any(np.abs(p[:, 3] - p[:, 0] - np.column_stack([dx, dy])).max(axis=1) > tol)
            or np.any(np.abs(p[:, 2, 0] - p[:, 0, 0]) > tol)
            or np.any(np.abs(p[:, 1, 1] - p[:, 0, 1]) > tol)):
        raise InputError("cells must be axis-parallel rectangles listed (lower left, lower right, "
                         "upper left, upper right).")
    return c.astype(np.int64), dx, dy


def cell_gradients(points: ArrayLike,
                   cells: ArrayLike) -> tuple[sp.csr_matrix, sp.csr_matrix, np.ndarray]:
    """(G_x, G_y, area): each cell's mean x- and y-derivative of a point field, and its area.

    The mean derivative over a cell comes from its four corners (the one-point rule of a
    bilinear element).

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    cells : array_like of int
        The m cells, (m, 4), axis-parallel rectangles (:func:`lattice_cells`).

    Returns
    -------
    G_x, G_y : scipy.sparse.csr_matrix
        m × n: a point field f gives G_x·f, G_y·f per cell (per unit length).
    area : ndarray
        Each cell's area, (m,).

    Raises
    ------
    InputError
        Cells that are not (m, 4) corner indices of axis-parallel rectangles.
    """
    pts = np.asarray(points, dtype=np.float64)
    c, dx, dy = _check_cells(pts, cells)
    m, n = len(c), len(pts)
    rows = np.repeat(np.arange(m), 4)
    gx = np.tile([-1.0, 1.0, -1.0, 1.0], (m, 1)) * (0.5 / dx)[:, None]
    gy = np.tile([-1.0, -1.0, 1.0, 1.0], (m, 1)) * (0.5 / dy)[:, None]
    Gx = sp.csr_matrix((gx.ravel(), (rows, c.ravel())), shape=(m, n))
    Gy = sp.csr_matrix((gy.ravel(), (rows, c.ravel())), shape=(m, n))
    return Gx, Gy, dx * dy


def _on_dofs(G: sp.csr_matrix, component: int) -> sp.csr_matrix:
    """A point operator (m × n) acting on one displacement component of the 2n dofs."""
    n = G.shape[1]
    pick = sp.csr_matrix((np.ones(n), (2 * np.arange(n) + component, np.arange(n))),
                         shape=(2 * n, n))
    return (G @ pick.T).tocsr()


def area_rate_matrix(points: ArrayLike, cells: ArrayLike,
                     bulk_viscosity: ArrayLike | float) -> sp.csr_matrix:
    """Σ_cells κ·area·(div v)² as a symmetric 2n × 2n matrix (div v: the cell's mean).

    Parameters
    ----------
    points : (n, 2) array
    cells : (m, 4) int array
        Corner indices (:func:`lattice_cells`).
    bulk_viscosity : float or (m,) array
        κ per cell (>= 0).

    Returns
    -------
    scipy.sparse.csr_matrix
        2n × 2n, symmetric positive semidefinite.

    Raises
    ------
    InputError
        Bad cells, or κ negative or not finite.
    """
    Gx, Gy, area = cell_gradients(points, cells)
    kappa = np.broadcast_to(np.asarray(bulk_viscosity, dtype=np.float64), area.shape)
    if not np.all(np.isfinite(kappa)) or np.any(kappa < 0):
        raise InputError("bulk_viscosity must be finite and >= 0 in every cell.")
    div = _on_dofs(Gx, 0) + _on_dofs(Gy, 1)
    return (div.T @ sp.diags_array(kappa * area) @ div).tocsr()


def prestress_matrix(points: ArrayLike, cells: ArrayLike, stress: ArrayLike) -> sp.csr_matrix:
    """D, the force of the base stress on a perturbed geometry (C·v = D·u): the bilinear form

        D(u, w) = Σ_cells area·[σ⁰_ki·∂_k u_j·∂_j w_i − (div u)·σ⁰_ji·∂_j w_i]

    (row: the test field w, column: u). It is the divergence of the first-order part of the
    nominal stress, (div u)·σ⁰ − ∇u·σ⁰, and vanishes wherever σ⁰ is uniform.

    Parameters
    ----------
    points : (n, 2) array
    cells : (m, 4) int array
    stress : (m, 3) array
        σ⁰_xx, σ⁰_xy, σ⁰_yy per cell (tension > 0).

    Returns
    -------
    scipy.sparse.csr_matrix
        2n × 2n, not symmetric.

    Raises
    ------
    InputError
        Bad cells, or a stress that is not finite and (m, 3).
    """
    Gx, Gy, area = cell_gradients(points, cells)
    s = np.asarray(stress, dtype=np.float64)
    if s.shape != (len(area), 3) or not np.all(np.isfinite(s)):
        raise InputError(f"stress must be finite, one (σ_xx, σ_xy, σ_yy) per cell: shape "
                         f"({len(area)}, 3), got {s.shape}.")
    sig = np.array([[s[:, 0], s[:, 1]], [s[:, 1], s[:, 2]]])          # sig[a, b] per cell
    G = [[_on_dofs(g, comp) for comp in (0, 1)] for g in (Gx, Gy)]     # G[k][j]: ∂_k u_j
    D = sp.csr_matrix((2 * Gx.shape[1],) * 2)
    for i in (0, 1):
        for j in (0, 1):
            for k in (0, 1):
                # σ_ki ∂_k u_j ∂_j w_i  −  σ_ji ∂_j w_i ∂_k u_k
                D = D + G[j][i].T @ sp.diags_array(area * sig[k, i]) @ G[k][j]
                D = D - G[j][i].T @ sp.diags_array(area * sig[j, i]) @ G[k][k]
    D = D.tocsr()
    D.eliminate_zeros()
    return D


def bond_viscosities(points: ArrayLike, bond_array: ArrayLike, cells: ArrayLike,
                     viscosity: ArrayLike | float,
                     stress_exponent: ArrayLike | float = 1.0) -> np.ndarray:
    """Dashpot constants (one per bond, in the order given) for continuum materials on cells.

    A bond along a lattice axis carries twice the normal viscosity, 2η/n, and a diagonal bond
    the shear viscosity η (module docstring): the tangent viscosity of a power-law fluid about
    a base flow whose principal axes are the lattice axes, isotropic at n = 1. Each cell owns
    half of each of its edges: an axial bond between two cells carries the mean of their 2η/n,
    one on the lattice's boundary half its cell's (the rest belongs to the mirror image across a
    symmetry wall); a diagonal lies in one cell.

    Parameters
    ----------
    points : (n, 2) array
    bond_array : (b, 2) int array
        Bonds between corners of the cells (each must lie on or in a cell).
    cells : (m, 4) int array
    viscosity : float or (m,) array
        η per cell: the effective viscosity of the base flow (> 0).
    stress_exponent : float or (m,) array
        n per cell (>= 1).

    Returns
    -------
    ndarray
        μ per bond.

    Raises
    ------
    InputError
        A bond that is neither an edge nor a diagonal of a cell; a viscosity that is not
        positive or an exponent below 1.
    """
    pts = np.asarray(points, dtype=np.float64)
    c, _, _ = _check_cells(pts, cells)
    m, npts = len(c), len(pts)
    eta = np.broadcast_to(np.asarray(viscosity, dtype=np.float64), (m,))
    n = np.broadcast_to(np.asarray(stress_exponent, dtype=np.float64), (m,))
    if not (np.all(np.isfinite(eta)) and np.all(eta > 0)):
        raise InputError("viscosity must be positive and finite in every cell.")
    if not (np.all(np.isfinite(n)) and np.all(n >= 1)):
        raise InputError("stress_exponent must be >= 1 in every cell (1: Newtonian).")
    b = np.asarray(bond_array, dtype=np.int64).reshape(-1, 2)
    # the cells' six corner pairs: four edges (axial), two diagonals
    edges = [(0, 1), (2, 3), (0, 2), (1, 3)]
    diagonals = [(0, 3), (1, 2)]
    keys, values = [], []
    # each cell owns half of each of its edge bonds (the other half is the neighbour's, or the
    # mirror image's across a symmetry wall) and all of its diagonals
    for pairs, value in ((edges, eta / n), (diagonals, eta)):
        for p, q in pairs:
            lo, hi = np.minimum(c[:, p], c[:, q]), np.maximum(c[:, p], c[:, q])
            keys.append(lo * npts + hi)
            values.append(value)
    keys_all, vals_all = np.concatenate(keys), np.concatenate(values)
    uniq, inverse = np.unique(keys_all, return_inverse=True)
    total = np.bincount(inverse, vals_all, minlength=uniq.size)
    bk = np.minimum(b[:, 0], b[:, 1]) * npts + np.maximum(b[:, 0], b[:, 1])
    where = np.searchsorted(uniq, bk)
    found = (where < uniq.size) & (uniq[np.minimum(where, uniq.size - 1)] == bk)
    if not np.all(found):
        k = int(np.argmin(found))
        raise InputError(f"bond {b[k, 0]}–{b[k, 1]} is neither an edge nor a diagonal of a cell: "
                         "continuum materials need the square lattice's bonds.")
    return total[where]


def axial_bonds(points: ArrayLike, bond_array: ArrayLike) -> np.ndarray:
    """Mask of bonds nearer a lattice axis than a diagonal: |cos θ·sin θ| < 1/4.

    θ is the bond's angle to x; these are the bonds that carry normal stress in the lattice
    axes.

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2).

    Returns
    -------
    ndarray of bool
        (m,), True for an axial bond.
    """
    pts = np.asarray(points, dtype=np.float64)
    b = np.asarray(bond_array, dtype=np.int64).reshape(-1, 2)
    d = pts[b[:, 1]] - pts[b[:, 0]]
    L2 = np.einsum("ij,ij->i", d, d)
    return np.abs(d[:, 0] * d[:, 1]) < 0.25 * L2


class CellMaterials:
    """Continuum materials on the cells of a square lattice and the stress of their base flow.

    Parameters
    ----------
    cells : (m, 4) int array
        Corner indices (:func:`lattice_cells`).
    viscosity : float or (m,) array
        η per cell, the effective viscosity of the base flow (continuum units).
    stress_exponent : float or (m,) array
        n per cell (1: Newtonian).
    area_rate : float
        β: the area-rate term's bulk viscosity κ = β·η per cell (0: none, the bonds' own
        compressibility).
    stress : (m, 3) array, optional
        The base flow's Cauchy stress (σ_xx, σ_xy, σ_yy) per cell: the pre-stress that acts on
        the perturbed geometry (:func:`prestress_matrix`). None: no pre-stress from here.
    kinematic_rate : float
        ε̇_yy of the base flow: a layer-normal amplitude carried passively grows at this rate,
        so that an eigenvalue of the viscous problem is d ln A/dt (FOLDER's (1 + q)·ε̇).

    Attributes
    ----------
    cells : ndarray of int
        (m, 4).
    viscosity, stress_exponent : ndarray
        η and n per cell, (m,).
    area_rate, kinematic_rate : float
        As given.
    stress : ndarray or None
        (m, 3), or None.

    Raises
    ------
    InputError
        A negative or non-finite area_rate.
    """

    def __init__(self, cells: ArrayLike, viscosity: ArrayLike | float,
                 stress_exponent: ArrayLike | float = 1.0, *, area_rate: float = 0.0,
                 stress: ArrayLike | None = None, kinematic_rate: float = 0.0):
        self.cells = np.asarray(cells, dtype=np.int64)
        m = len(self.cells)
        self.viscosity = np.broadcast_to(np.asarray(viscosity, dtype=np.float64), (m,)).copy()
        self.stress_exponent = np.broadcast_to(np.asarray(stress_exponent, dtype=np.float64),
                                               (m,)).copy()
        self.area_rate = float(area_rate)
        if not (np.isfinite(self.area_rate) and self.area_rate >= 0):
            raise InputError(f"area_rate must be >= 0 (κ/η of the area-rate term), got "
                             f"{area_rate!r}.")
        self.stress = None if stress is None else np.asarray(stress, dtype=np.float64)
        self.kinematic_rate = float(kinematic_rate)

    def dashpots(self, points: ArrayLike, bond_array: ArrayLike) -> np.ndarray:
        """Per-bond dashpot constants (:func:`bond_viscosities`).

        Parameters
        ----------
        points : array_like
            The lattice's n points, (n, 2).
        bond_array : array_like of int
            The bonds, (b, 2), each an edge or a diagonal of a cell.

        Returns
        -------
        ndarray
            μ per bond, (b,), in the order given.
        """
        return bond_viscosities(points, bond_array, self.cells, self.viscosity,
                                self.stress_exponent)

    def bulk_matrix(self, points: ArrayLike) -> sp.csr_matrix:
        """The area-rate term (:func:`area_rate_matrix`) with κ = area_rate·η per cell.

        Parameters
        ----------
        points : array_like
            The lattice's n points, (n, 2).

        Returns
        -------
        scipy.sparse.csr_matrix
            2n × 2n, symmetric positive semidefinite.
        """
        return area_rate_matrix(points, self.cells, self.area_rate * self.viscosity)

    def prestress(self, points: ArrayLike) -> sp.csr_matrix:
        """D of the base stress (:func:`prestress_matrix`).

        Parameters
        ----------
        points : array_like
            The lattice's n points, (n, 2).

        Returns
        -------
        scipy.sparse.csr_matrix
            D, 2n × 2n, not symmetric.

        Raises
        ------
        InputError
            These materials carry no base stress.
        """

        if self.stress is None:
            raise InputError("these materials carry no base stress: give stress=.")
        return prestress_matrix(points, self.cells, self.stress)
