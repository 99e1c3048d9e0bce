"""Biot's viscous folding: the lattice's growth-rate curve against thin-plate theory.

A stiff viscous layer in a viscous matrix shortened at the rate ε̇ folds at the wavelength whose
growth rate is largest. :func:`fold_growth_rate` computes the rate of one wavelength on the
"fold-cell" scene, :func:`fold_growth_curve` the curve; :func:`biot_growth_rate` and
:func:`biot_dominant_wavelength` are the theory they are compared with.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike

from .._errors import InputError
from .._linalg import arpack_start, dense
from .._problem import judge
from ..scenes import build
from ._modes import FOLDING, classify_mode


def biot_dominant_wavelength(thickness: float, viscosity_contrast: float) -> float:
    """Biot's dominant wavelength of a thin viscous layer in an infinite viscous matrix.

    L_d = 2πh·(η_layer / (6·η_matrix))^(1/3) (Biot 1961; thin-plate theory, valid for a large
    viscosity contrast).

    Parameters
    ----------
    thickness : float
        The layer's thickness h (any length unit; the wavelength comes out in the same one).
    viscosity_contrast : float
        η_layer / η_matrix.

    Returns
    -------
    float
        The wavelength of the fastest-growing fold, in the unit of ``thickness``.
    """
    return 2.0 * np.pi * thickness * (viscosity_contrast / 6.0) ** (1.0 / 3.0)


def biot_growth_rate(wavelength: ArrayLike, thickness: float,
                     viscosity_contrast: float) -> np.ndarray | float:
    """Biot's thin-plate growth rate of a fold, in units of the shortening rate ε̇.

    q/ε̇ = P·k² / (η₁h³k⁴/3 + 4η₂k) with the layer load P = 4η₁ε̇h, k = 2π/wavelength,
    η₂ = 1, η₁ = ``viscosity_contrast`` (Biot 1961). Its maximum is at
    :func:`biot_dominant_wavelength`.

    Parameters
    ----------
    wavelength : array_like
        The fold's wavelength(s), in the unit of ``thickness``.
    thickness : float
        The layer's thickness h.
    viscosity_contrast : float
        η_layer / η_matrix.

    Returns
    -------
    ndarray or float
        q/ε̇ for each wavelength (the shape of ``wavelength``; a scalar for a scalar).
    """
    k = 2.0 * np.pi / np.asarray(wavelength, dtype=np.float64)
    c, h = float(viscosity_contrast), float(thickness)
    return 4.0 * c * h * k ** 2 / (c * h ** 3 * k ** 4 / 3.0 + 4.0 * k)


@dataclass
class GrowthCurve:
    """Growth rate of the fold of each wavelength (units of the shortening rate) on the lattice.

    Made by :func:`fold_growth_curve`.

    Attributes
    ----------
    wavelengths : ndarray of float
        The wavelengths tried, (k,), in lattice spacings.
    rates : ndarray of float
        The fold's growth rate q/ε̇ at each wavelength, (k,); nan where no fold mode of that
        wavelength was found.
    viscosity_contrast : float
        η_layer / η_matrix.
    rows_layer : int
        The layer's thickness, in lattice spacings.
    """
    wavelengths: np.ndarray
    rates: np.ndarray             # nan where no fold mode of that wavelength was found
    viscosity_contrast: float
    rows_layer: int

    @property
    def dominant_wavelength(self) -> float:
        """The wavelength of the fastest fold: the vertex of the parabola through the fastest
        sample and its two neighbours (the fastest sample itself at an end; nan without folds)."""
        if not np.isfinite(self.rates).any():
            return float("nan")
        i = int(np.nanargmax(self.rates))
        if 0 < i < self.rates.size - 1 and np.isfinite(self.rates[i - 1:i + 2]).all():
            a, b, _ = np.polyfit(self.wavelengths[i - 1:i + 2], self.rates[i - 1:i + 2], 2)
            if a < 0:
                return float(-b / (2 * a))
        return float(self.wavelengths[i])

    @property
    def largest_rate(self) -> float:
        """The largest growth rate sampled, in units of ε̇ (nan without folds)."""
        return float(np.nanmax(self.rates)) if np.isfinite(self.rates).any() else float("nan")

    @property
    def has_interior_maximum(self) -> bool:
        """True when the fastest fold is neither the shortest nor the longest wavelength tried."""
        ok = np.flatnonzero(np.isfinite(self.rates))
        i = int(np.nanargmax(self.rates)) if ok.size else -1
        return bool(ok.size >= 3 and ok[0] < i < ok[-1])


def fold_growth_rate(wavelength: int, *, viscosity_contrast: float = 100.0, rows_layer: int = 2,
                     rows_matrix: int = 12, modes: int = 8, tol: float = 1e-9) -> float:
    """Growth rate of the fold of one wavelength on the lattice, in the viscous limit.

    The largest eigenvalue of the "fold-cell" scene (half a wavelength, symmetry walls) among
    its ``modes`` largest whose eigenvector is a fold with one sign change of w across the
    cell; nan if none is.

    The cell has no contact dofs, so its MEiCP is the symmetric pencil (−K_g, C_v) with C_v
    positive definite: Lanczos (eigsh) gives its top modes (dense eigh for small cells), each
    judged by the one residual.

    Parameters
    ----------
    wavelength : int
        The fold's wavelength, in lattice spacings (even, ≥ 4).
    viscosity_contrast : float, optional
        η_layer / η_matrix (default 100).
    rows_layer, rows_matrix : int, optional
        The layer's thickness and the matrix above and below it, in lattice spacings.
    modes : int, optional
        How many of the largest eigenvalues to look among for the fold.
    tol : float, optional
        The residual below which an eigenpair counts as solved.

    Returns
    -------
    float
        The growth rate q/ε̇ (units of the shortening rate), or nan when none of the ``modes``
        largest modes is a solved single fold.
    """
    scene = build("fold-cell", wavelength=wavelength, viscosity_contrast=viscosity_contrast,
                  rows_layer=rows_layer, rows_matrix=rows_matrix)
    problem = scene.problem()
    n = problem.n
    k = min(int(modes), n)
    if n > 10 * k:
        vals, vecs = spla.eigsh(problem.A.tocsc(), k=k, M=problem.B.tocsc(), which="LA",
                                v0=arpack_start(n))
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
    else:
        vals, vecs = sla.eigh(dense(problem.A), dense(problem.B), subset_by_index=[n - k, n - 1])
    for lam, v in zip(vals[::-1], vecs.T[::-1]):
        sol = judge(problem, lam, v, tol=tol, method="dense eigh")
        shape = classify_mode(scene, sol.x)
        if sol.success and shape.kind == FOLDING and shape.sign_changes == 1:
            return float(lam)
    return float("nan")


def fold_growth_curve(wavelengths: ArrayLike, *, viscosity_contrast: float = 100.0,
                      rows_layer: int = 2, rows_matrix: int = 12,
                      modes: int = 8) -> GrowthCurve:
    """:func:`fold_growth_rate` over a range of wavelengths: the lattice's Biot curve.

    Parameters
    ----------
    wavelengths : array_like of int
        At least 3 even wavelengths, in lattice spacings.
    viscosity_contrast : float, optional
        η_layer / η_matrix (default 100).
    rows_layer, rows_matrix : int, optional
        The layer's thickness and the matrix above and below it, in lattice spacings.
    modes : int, optional
        How many of the largest eigenvalues to look among for each fold.

    Returns
    -------
    GrowthCurve
        The growth rate of each wavelength, with its dominant wavelength.

    Raises
    ------
    InputError
        Fewer than 3 wavelengths, or not a 1-D list of them.
    """

    wl = np.asarray(wavelengths, dtype=np.int64)
    if wl.ndim != 1 or wl.size < 3:
        raise InputError("give at least 3 wavelengths to draw a growth-rate curve.")
    rates = np.array([fold_growth_rate(int(w), viscosity_contrast=viscosity_contrast,
                                       rows_layer=rows_layer, rows_matrix=rows_matrix, modes=modes)
                      for w in wl])
    return GrowthCurve(wl.astype(float), rates, float(viscosity_contrast), int(rows_layer))
