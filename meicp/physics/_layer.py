"""Growth rates of a viscous layer on the lattice, held to the continuum theory (:mod:`._theory`).

The "fold-cell" scene with ``model="continuum"`` is a layer of continuum materials on the
lattice's cells (meicp.assembly.CellMaterials). Its pre-stress D (C·v = D·u) acts on the points
of the interface rows only, so the viscous problem λ·C·u = (D + ε̇_yy·C)·u has few eigenvalues
other than the passive rate ε̇_yy: those of the small matrix (C⁻¹D)[J, J] on the interfaces'
layer-normal dofs J, with the modes C⁻¹D[:, J]·v. :func:`layer_modes` solves any such scene
that way (exactly; one sparse factorisation of C), each mode judged by the residual of the
scene's problem; meicp.solve gets the same λ densely on small cells.

:func:`layer_growth_rate` gives one wavelength of the periodic lattice at any real λ: the Bloch
strip (meicp.assembly.bloch_strip) of a five-column piece of the same scene, whose eigenvalues
are those of the fold cell of width λ/2 (the cell's side walls are its symmetry planes).
With two interface rows, (C⁻¹D)[J, J] is 2 × 2: the fold and the pinch-and-swell mode.
FOLDER's q follows from the eigenvalue λ = d ln A/dt: q = λ/ε̇ − 1 in shortening, −λ/ε̇ − 1 in
extension. :func:`converged_depth` adds matrix one wavelength at a time until q stops moving;
:func:`lattice_dominant_wavelength` finds the lattice's fastest fold or neck.

Over 400 lines: one concern, a layer's growth rates on the lattice: the interface eigenproblem,
the fold/pinch test and the Bloch strip serve all four public functions; about a third of the
lines are the numpydoc sections of the public names and their records.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import minimize_scalar
from scipy.spatial import cKDTree

from .._errors import InputError
from .._linalg import largest_eigpair
from .._problem import judge
from ..assembly import bloch_strip
from ..scenes import Scene, build
from ._theory import SHORTENING, check_loading

#: the production resolution of the benchmark: lattice spacings across the layer
ROWS_ACROSS_LAYER = 16


@dataclass(frozen=True)
class LayerMode:
    """One eigenmode of a viscous layer, a fold or a pinch, with its residual.

    Made by :func:`layer_modes`.

    Attributes
    ----------
    lam : float
        Its eigenvalue λ = d ln A/dt, in the unit of the scene's strain rate (an inverse time).
    x : ndarray
        The mode on the reduced dofs of the scene's problem, (n,).
    fold : bool
        True when it moves both interfaces the same way (a fold), False for opposite ways
        (a pinch).
    residual : float
        Its residual in the scene's problem (meicp.residual).
    """
    lam: float
    x: np.ndarray
    fold: bool
    residual: float = float("nan")


def _interface_eigen(D: sp.spmatrix, C: sp.spmatrix):
    """Nonzero eigenpairs (μ, x) of C⁻¹D through D's nonzero columns J: μ is an eigenvalue of
    (C⁻¹D)[J, J] = M, x = C⁻¹D[:, J]·v for its eigenvector v. Real ones only (sorted by μ)."""
    D = sp.csc_matrix(D)
    D.eliminate_zeros()
    J = np.flatnonzero(np.diff(D.indptr))
    if J.size == 0:
        return np.zeros(0), np.zeros((C.shape[0], 0))
    Z = spla.splu(sp.csc_matrix(C)).solve(D[:, J].toarray())
    vals, vecs = sla.eig(Z[J, :])
    scale = max(float(np.abs(vals).max()), 1e-300)
    real = (np.abs(vals.imag) <= 1e-8 * scale) & (np.abs(vals) > 1e-12 * scale)
    order = np.argsort(vals[real].real)
    return vals[real].real[order], (Z @ vecs[:, real].real)[:, order]


def _is_fold(where: np.ndarray, x: np.ndarray, is_y: np.ndarray, centre: float) -> bool:
    """The layer-normal displacement is even about the layer's centre line (a fold), not odd (a
    pinch): Σ u_y(p)·u_y(p') ≥ 0 over the points p' mirrored from p across the centre line
    (``where``: (x, y) of each dof; a mirror point that is fixed counts as 0)."""
    pos, uy = where[is_y], x[is_y]
    mirrored = pos * np.array([1.0, -1.0]) + np.array([0.0, 2.0 * centre])
    scale = max(float(np.ptp(pos[:, 1])), 1.0)
    dist, idx = cKDTree(pos).query(mirrored)
    partner = np.where(dist <= 1e-6 * scale, uy[idx], 0.0)
    return float(np.dot(uy, partner)) >= 0.0


def layer_modes(scene: Scene, *, tol: float = 1e-8) -> list[LayerMode]:
    """The modes of a viscous layer with a continuum pre-stress, other than the passive ones.

    The scene is a "fold-cell" with ``model="continuum"``; its modes come fastest first, each
    judged by the residual of ``scene.problem()``.

    Parameters
    ----------
    scene : Scene
        Its materials carry a base stress (``scene.prestress`` is not None).
    tol : float
        Residual a mode must meet to be returned.

    Returns
    -------
    list of LayerMode
        The solved modes, the largest λ first.

    Raises
    ------
    InputError
        The scene has no continuum pre-stress.
    """
    if scene.prestress is None or scene.materials is None:
        raise InputError(f"scene {scene.name!r} has no continuum pre-stress: layer_modes needs "
                         "'fold-cell' with model='continuum'.")
    kept = scene.boundary.kept
    D = scene.prestress.tocsr()[kept][:, kept]
    C = scene.viscosity.tocsr()[kept][:, kept]
    mus, X = _interface_eigen(D, C)
    problem = scene.problem()
    shift = scene.materials.kinematic_rate
    layer = scene.labels == 0
    centre = float(scene.points[layer, 1].mean())
    where = scene.points[kept // 2]
    is_y = kept % 2 == 1
    out = []
    for mu, x in zip(mus[::-1], X.T[::-1]):
        sol = judge(problem, mu + shift, x, tol=tol, method="layer modes")
        if sol.success:
            out.append(LayerMode(sol.lam, sol.x, _is_fold(where, sol.x, is_y, centre),
                                 sol.residual))
    return out


@dataclass(frozen=True)
class LayerGrowth:
    """The lattice's growth of one wavelength of a layer (FOLDER's convention).

    ``fold`` and ``pinch``: the d ln A/dt of the two modes in units of ε̇ (the passive rate
    ε̇_yy/ε̇ = ±1 where a mode was not found); ``q``: FOLDER's dynamic part of the mode the
    loading drives (the fold in shortening, the pinch in extension). ``mode``: the strip's
    eigenvector of that mode, one row (a, b) per lattice row (u_x = −a·sin kx, u_y = b·cos kx;
    zero on fixed dofs), the rows at ``heights`` (in units of h from the layer's centre).
    Made by :func:`layer_growth_rate`.

    Attributes
    ----------
    q : float
        FOLDER's dynamic growth rate of the driven mode, in units of ε̇.
    fold, pinch : float
        The d ln A/dt of the fold and of the pinch, in units of ε̇.
    loading : str
        "shortening" or "extension".
    wavelength_over_thickness : float
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.
    layer_exponent, matrix_exponent : float
        The stress exponents n.
    rows_across_layer : int
        Lattice spacings across the layer (h/a).
    matrix_depth_over_wavelength : float
        The matrix on each side, in wavelengths (after rounding to whole spacings).
    boundary : str
        The far rows: "held" or "free-slip".
    model : str
        "continuum" or "bonds".
    mode : ndarray
        The driven mode, (rows, 2): (a, b) per lattice row.
    heights : ndarray
        The rows' heights from the layer's centre, in units of h, (rows,).
    """
    q: float
    fold: float
    pinch: float
    loading: str
    wavelength_over_thickness: float
    viscosity_contrast: float
    layer_exponent: float
    matrix_exponent: float
    rows_across_layer: int
    matrix_depth_over_wavelength: float
    boundary: str
    model: str
    mode: np.ndarray = field(repr=False)
    heights: np.ndarray = field(repr=False)

    @property
    def growing(self) -> bool:
        """The mode the loading drives grows: d ln A/dt > 0."""
        return (self.fold if self.loading == SHORTENING else self.pinch) > 0


def _strip(scene: Scene, k: float):
    """The strip matrices (C, A) of a five-column piece's middle column at wavenumber k, its
    fixed rows removed, and the heights of the kept dofs."""
    x0 = float(np.median(np.unique(scene.points[:, 0])))
    col = np.flatnonzero(np.isclose(scene.points[:, 0], x0))
    col = col[np.argsort(scene.points[col, 1])]
    fixed = np.zeros(2 * scene.n_points, dtype=bool)
    fixed[scene.boundary.fixed] = True
    keep = ~np.concatenate([fixed[2 * col][:, None], fixed[2 * col + 1][:, None]], axis=1).ravel()
    C = bloch_strip(scene.viscosity, scene.points, col, k)[keep][:, keep]
    heights = np.repeat(scene.points[col, 1], 2)[keep]
    return C.tocsc(), col, keep, heights


def layer_growth_rate(wavelength_over_thickness: float, viscosity_contrast: float, *,
                      loading: str = SHORTENING, layer_exponent: float = 1.0,
                      matrix_exponent: float = 1.0, rows_across_layer: int = ROWS_ACROSS_LAYER,
                      matrix_depth: float = 1.0, boundary: str = "held",
                      area_rate: float | None = None, model: str = "continuum",
                      rows_matrix: int | None = None) -> LayerGrowth:
    """The lattice's growth rate of a layer at one wavelength (the Bloch strip of "fold-cell").

    With ``model="continuum"`` FOLDER's q = λ/ε̇ − 1 in shortening, −λ/ε̇ − 1 in extension,
    from the strip's eigenvalue λ = d ln A/dt (the module docstring).

    Parameters
    ----------
    wavelength_over_thickness : float
        λ/h (any real value: the strip is the periodic lattice at k = 2π/λ).
    viscosity_contrast : float
        R = η_layer/η_matrix.
    loading : {"shortening", "extension"}
    layer_exponent, matrix_exponent : float
        Stress exponents n (the tangent viscosity η/n for normal stress, η for shear).
    rows_across_layer : int
        Lattice spacings across the layer (h/a).
    matrix_depth : float
        Matrix on each side, in wavelengths, to the far rows (rounded to whole spacings).
    boundary : {"held", "free-slip"}
        The far rows: u = 0, or free-slip walls (u_y = 0; FOLDER's bounded matrix).
    area_rate : float, optional
        κ/η of the area-rate term (default 10⁵; 0: the bonds' own compressibility).
    model : {"continuum", "bonds"}
        "bonds": the seed's model (equal dashpots, the bonds' geometric stiffness): its
        eigenvalue is taken as q itself, as the Biot comparison on main did.
    rows_matrix : int, optional
        The matrix rows per side directly, overriding ``matrix_depth``.

    Returns
    -------
    LayerGrowth
        q, the fold's and the pinch's rates and the driven mode.

    Raises
    ------
    InputError
        An unknown loading, a wavelength or matrix depth that is not positive.
    """
    check_loading(loading)
    w = float(wavelength_over_thickness)
    if not (np.isfinite(w) and w > 0):
        raise InputError(f"wavelength_over_thickness must be positive, got {w!r}.")
    r = int(rows_across_layer)
    lam = w * r                                   # the wavelength in lattice spacings
    if rows_matrix is None:
        if not (np.isfinite(matrix_depth) and matrix_depth > 0):
            raise InputError(f"matrix_depth must be positive (wavelengths), got {matrix_depth!r}.")
        rows_matrix = max(1, int(round(matrix_depth * lam)))
    scene = build("fold-cell", wavelength=8, rows_layer=r, rows_matrix=int(rows_matrix),
                  viscosity_contrast=viscosity_contrast, model=model, loading=loading,
                  stress_exponent=(layer_exponent, matrix_exponent), boundary=boundary,
                  area_rate=area_rate)
    k = 2.0 * math.pi / lam
    C, col, keep, heights = _strip(scene, k)
    centre = float(scene.points[col, 1].mean())
    is_y = (np.arange(2 * len(col)) % 2 == 1)[keep]
    where = np.column_stack([np.zeros_like(heights), heights])
    passive = 1.0 if loading == SHORTENING else -1.0
    if model == "continuum":
        D = bloch_strip(scene.prestress, scene.points, col, k)[keep][:, keep]
        mus, X = _interface_eigen(D, C)
        rates = mus + passive
    else:   # the seed's model: a symmetric pencil; its largest eigenvalue is the fold's
        A = -bloch_strip(scene.stiffness, scene.points, col, k)[keep][:, keep]
        lam_top, x_top, _ = largest_eigpair(A.tocsr(), C.tocsr())
        rates, X = np.array([lam_top]), x_top[:, None]
    fold = pinch = passive
    fold_x = pinch_x = np.zeros(len(heights))
    for rate, x in zip(rates, X.T):
        if _is_fold(where, x, is_y, centre):
            if fold == passive or rate > fold:
                fold, fold_x = float(rate), x
        elif pinch == passive or rate > pinch:
            pinch, pinch_x = float(rate), x
    if model == "continuum":
        q = fold - 1.0 if loading == SHORTENING else -pinch - 1.0
    else:
        q = fold if loading == SHORTENING else pinch
    full = np.zeros(2 * len(col))
    full[keep] = fold_x if loading == SHORTENING else pinch_x
    return LayerGrowth(float(q), fold, pinch, loading, w, float(viscosity_contrast),
                       float(layer_exponent), float(matrix_exponent), r,
                       int(rows_matrix) / lam, boundary, model, full.reshape(-1, 2),
                       (scene.points[col, 1] - centre) / r)


def converged_depth(wavelength_over_thickness: float, viscosity_contrast: float, *,
                    tol: float = 1e-3, start: float = 1.0, step: float = 1.0,
                    max_depth: float = 8.0, **kw: Any) -> LayerGrowth:
    """:func:`layer_growth_rate` with the matrix deepened until q stops moving.

    The matrix is deepened by ``step`` wavelengths from ``start`` until one more step changes q
    by at most ``tol``·|q| (the issue's criterion is 1 %); the deeper of the last two.

    Parameters
    ----------
    wavelength_over_thickness : float
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.
    tol : float, optional
        The relative change of q that counts as settled (default 1e-3).
    start, step, max_depth : float, optional
        The first depth, the step and the deepest matrix tried, in wavelengths per side.
    **kw
        The other keyword arguments of :func:`layer_growth_rate`.

    Returns
    -------
    LayerGrowth
        The growth at the deeper of the last two depths.

    Raises
    ------
    InputError
        ``max_depth`` reached before q settles.
    """
    depth = float(start)
    prev = layer_growth_rate(wavelength_over_thickness, viscosity_contrast, matrix_depth=depth,
                             **kw)
    while depth + step <= max_depth + 1e-12:
        depth += step
        cur = layer_growth_rate(wavelength_over_thickness, viscosity_contrast,
                                matrix_depth=depth, **kw)
        if abs(cur.q - prev.q) <= tol * max(abs(cur.q), 1e-300):
            return cur
        prev = cur
    raise InputError(f"q did not settle within {max_depth:g} wavelengths of matrix (λ/h = "
                     f"{wavelength_over_thickness:g}): raise max_depth.")


@dataclass(frozen=True)
class LatticeDominant:
    """The lattice's fastest wavelength λ_d/h and its LayerGrowth.

    Made by :func:`lattice_dominant_wavelength`.

    Attributes
    ----------
    wavelength_over_thickness : float
        λ_d/h.
    growth : LayerGrowth
        The growth at λ_d.
    """
    wavelength_over_thickness: float
    growth: LayerGrowth


def lattice_dominant_wavelength(viscosity_contrast: float, *, loading: str = SHORTENING,
                                guess: float, matrix_depth: float = 2.0, xtol: float = 1e-4,
                                **kw: Any) -> LatticeDominant:
    """The wavelength of the lattice's fastest fold (shortening) or neck (extension).

    The fastest fold has the largest q, the fastest neck the most negative q; found by a
    bounded scalar search in [guess/2, 2·guess], with the matrix ``matrix_depth`` wavelengths
    deep on each side.

    Parameters
    ----------
    viscosity_contrast : float
        R = η_layer/η_matrix.
    loading : {"shortening", "extension"}, optional
        Default "shortening".
    guess : float
        A guess of λ_d/h (from the continuum theory, say); the search spans a factor 2 each
        way.
    matrix_depth : float, optional
        The matrix on each side, in wavelengths (default 2).
    xtol : float, optional
        The search's tolerance, relative to ``guess``.
    **kw
        The other keyword arguments of :func:`layer_growth_rate`.

    Returns
    -------
    LatticeDominant
        λ_d/h and the growth there.

    Raises
    ------
    InputError
        An unknown loading.
    """

    check_loading(loading)
    sign = -1.0 if loading == SHORTENING else 1.0

    def cost(w):
        return sign * layer_growth_rate(w, viscosity_contrast, loading=loading,
                                        matrix_depth=matrix_depth, **kw).q
    res = minimize_scalar(cost, bounds=(0.5 * guess, 2.0 * guess), method="bounded",
                          options=dict(xatol=xtol * guess))
    best = layer_growth_rate(float(res.x), viscosity_contrast, loading=loading,
                             matrix_depth=matrix_depth, **kw)
    return LatticeDominant(float(res.x), best)
