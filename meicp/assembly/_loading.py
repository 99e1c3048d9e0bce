"""Loading: far-field strains and the bond forces of the pre-stress they cause.

Bond model (Kelvin–Voigt): each bond is a spring k and a dashpot μ in parallel. A far-field
small strain ε (and/or strain rate ε̇) stretches the bond i–j of length L and unit vector t by
L·tᵀεt, so it carries the axial force (tension > 0)

    N = k·L·tᵀεt + μ·L·tᵀε̇t,

and the geometric stiffness of that pre-stress, Σ (N/L)·[[P, −P], [−P, P]] with P = I − ttᵀ,
is added to K (meicp/assembly/matrices.py). The perturbed motion then obeys
formulations/conventions.md §3 in one of three regimes: elastic (λ²M + K), viscous (λC + K) or
visco-elastic (λ²M + λC + K).

Far-field strains (the x axis is layer-parallel):

- layer-parallel shortening s ≥ 0:  ε = [[−s, 0], [0, ν·s]],
- layer-parallel extension e ≥ 0:   ε = [[e, 0], [0, −ν·e]],
- simple shear γ:                    ε = [[0, γ/2], [γ/2, 0]] (the symmetric part of the
  displacement gradient [[0, γ], [0, 0]]; its rotation does not stretch bonds).

ν is the layer-normal strain ratio that leaves no layer-normal stress. On the square lattice
with diagonals (the scenes' lattices) a point's vertical bond pulls with k·e_y and its two
diagonals with k·(e_x + e_y)/2 each, so the layer-normal force k·(2e_y + e_x) vanishes for
ν = 1/2 in every material: the pre-stress is then in equilibrium across the layer interfaces
(σ_yy = σ_xy = 0 everywhere; only σ_xx jumps, as in Biot's theory, where the competent layer
carries the layer-parallel load). Pure shear (ν = 1) is NOT used for layers: its
layer-normal tension in the stiff layer is not balanced by the soft matrix, and on the lattice it
cancels the destabilising term of a fold exactly (−P·w'² from the horizontal bonds against
+P·w'² from the vertical ones), which pushes folding to unphysically large strains.

Simple shear is imposed the same way, as a homogeneous (affine, Voigt) strain. That is in
equilibrium in a uniform body but not across a stiffness contrast, where σ_xy would have to be
continuous (the soft matrix shearing more than the layer): interface points then carry
unbalanced layer-parallel forces of order (k_layer − k_matrix)·γ. The stability analysis uses
only the bond forces N, so the shear results are those of the affine pre-stress.

The stability of the loaded body is in meicp.physics; here only the loads, below the scenes that
impose them. ``bond_forces`` works on a :class:`BondGraph` (graph order),
``bond_forces_from_strain`` on a point set and bond list (the caller's order).
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._errors import InputError
from ._matrices import BondGraph

#: ν for the square lattice with diagonals (axial and diagonal bonds of one material alike):
#: a vertical bond carries k·e_y, the two diagonals k·(e_x + e_y)/2 each, so the layer-normal
#: force on a point, k·(2e_y + e_x), vanishes for e_y = −e_x/2 in every material.
LATTICE_NORMAL_RATIO = 0.5


def _check_amount(value, name: str, nonnegative: bool = True) -> float:
    v = float(value)
    if not np.isfinite(v):
        raise InputError(f"{name} must be a finite number, got {value!r}.")
    if nonnegative and v < 0:
        raise InputError(f"{name} must be >= 0 (a magnitude), got {v:g}; use the opposite loading "
                         "(shortening ↔ extension) for the other sign.")
    return v


def shortening_strain(s: float, ratio: float = LATTICE_NORMAL_RATIO) -> np.ndarray:
    """Layer-parallel shortening s >= 0 with free layer-normal strain: [[−s, 0], [0, ratio·s]].

    Parameters
    ----------
    s : float
        The shortening, a small strain (dimensionless), >= 0.
    ratio : float, optional
        ν, the layer-normal strain per unit shortening (default 1/2: no layer-normal stress on
        the lattice with diagonals).

    Returns
    -------
    ndarray
        ε, 2×2.

    Raises
    ------
    InputError
        s negative or not finite.
    """
    s = _check_amount(s, "shortening")
    return np.array([[-s, 0.0], [0.0, ratio * s]])


def extension_strain(e: float, ratio: float = LATTICE_NORMAL_RATIO) -> np.ndarray:
    """Layer-parallel extension e >= 0 with free layer-normal strain: [[e, 0], [0, −ratio·e]].

    Parameters
    ----------
    e : float
        The extension, a small strain (dimensionless), >= 0.
    ratio : float, optional
        ν, the layer-normal shortening per unit extension (default 1/2).

    Returns
    -------
    ndarray
        ε, 2×2.

    Raises
    ------
    InputError
        e negative or not finite.
    """
    e = _check_amount(e, "extension")
    return np.array([[e, 0.0], [0.0, -ratio * e]])


def simple_shear_strain(gamma: float) -> np.ndarray:
    """Simple shear γ (layer-parallel, u_x = γ·y): the strain [[0, γ/2], [γ/2, 0]].

    Parameters
    ----------
    gamma : float
        γ, either sign (dimensionless).

    Returns
    -------
    ndarray
        ε, 2×2 (the symmetric part of the displacement gradient).

    Raises
    ------
    InputError
        γ not finite.
    """
    g = _check_amount(gamma, "shear", nonnegative=False)
    return np.array([[0.0, 0.5 * g], [0.5 * g, 0.0]])


def far_field_strain(shortening: float = 0.0, extension: float = 0.0, shear: float = 0.0,
                     ratio: float = LATTICE_NORMAL_RATIO) -> np.ndarray | None:
    """The far-field strain of a loading (None when there is none).

    Shortening and extension are the two signs of one layer-parallel strain: give at most one
    of them.

    Parameters
    ----------
    shortening, extension : float, optional
        The layer-parallel shortening or extension, >= 0 (small strains).
    shear : float, optional
        The simple shear γ.
    ratio : float, optional
        ν, the layer-normal strain ratio (default 1/2).

    Returns
    -------
    ndarray or None
        ε, 2×2, or None when every part is zero.

    Raises
    ------
    InputError
        Both shortening and extension, or a negative or non-finite amount.
    """
    s = _check_amount(shortening, "shortening")
    e = _check_amount(extension, "extension")
    if s > 0 and e > 0:
        raise InputError(f"shortening={s:g} and extension={e:g} are the two signs of one "
                         "layer-parallel strain: give only one of them.")
    eps = shortening_strain(s, ratio) + extension_strain(e, ratio) + simple_shear_strain(shear)
    return eps if np.any(eps) else None


def bond_forces(graph: BondGraph, strain: ArrayLike | None = None,
                stiffness: ArrayLike | float | None = None,
                strain_rate: ArrayLike | None = None,
                viscosity: ArrayLike | float | None = None) -> np.ndarray:
    """Axial force per bond (graph order, tension > 0): N = k·L·tᵀεt + μ·L·tᵀε̇t.

    The spring part needs ``strain`` and per-bond ``stiffness``; the dashpot part ``strain_rate``
    and per-bond ``viscosity``. Either may be absent; with neither the forces are zero.

    Parameters
    ----------
    graph : BondGraph
        The bonds' geometry.
    strain : array_like, optional
        The far-field small strain ε, 2×2.
    stiffness : float or array_like, optional
        The spring constant k per bond (m,), or one for all (force per unit length).
    strain_rate : array_like, optional
        The far-field strain rate ε̇, 2×2 (per unit time).
    viscosity : float or array_like, optional
        The dashpot constant μ per bond (m,), or one for all (force·time per unit length).

    Returns
    -------
    ndarray
        N per bond, (m,), in the graph's order (force units; tension > 0).

    Raises
    ------
    InputError
        A strain without stiffness or a strain rate without viscosity, or negative constants.
    """
    forces = np.zeros(graph.m)
    for rate, const, what in ((strain, stiffness, "stiffness"),
                              (strain_rate, viscosity, "viscosity")):
        if rate is None:
            continue
        if const is None:
            raise InputError("a pre-stress from "
                             f"{'strain' if what == 'stiffness' else 'strain rate'} "
                             f"needs the bond {what} constants.")
        forces += graph.per_bond(const, what,
                                 nonnegative=True) * graph.length * graph.axial_strain(rate)
    return forces


def pure_shear(shortening: float) -> np.ndarray:
    """Layer-parallel shortening s as a small strain: ε = [[−s, 0], [0, s]] (area preserving).

    Not used for layers (the module docstring says why: its layer-normal tension cancels the
    fold's destabilising term on the lattice).

    Parameters
    ----------
    shortening : float
        s, a small strain (dimensionless).

    Returns
    -------
    ndarray
        ε, 2×2.
    """
    return np.array([[-shortening, 0.0], [0.0, shortening]])


def bond_forces_from_strain(points: ArrayLike, bond_array: ArrayLike, k: ArrayLike | float,
                            strain: ArrayLike) -> np.ndarray:
    """Axial force N = k·L·(tᵀ ε t) in each bond (caller's order) under a small strain ε (2×2).

    t is the bond's unit vector and tᵀεt its axial strain, so k·L·tᵀεt is the spring force of
    the elongation L·tᵀεt (tension > 0). Layer-parallel shortening s is ε = [[−s, 0], [0, s]].

    Parameters
    ----------
    points : array_like
        The n points, (n, 2).
    bond_array : array_like of int
        The bonds, (m, 2).
    k : float or array_like
        The spring constant per bond (m,), or one for all (force per unit length), >= 0.
    strain : array_like
        ε, 2×2.

    Returns
    -------
    ndarray
        N per bond, (m,), in the order of ``bond_array``.

    Raises
    ------
    InputError
        Bad points or bonds, negative constants.
    """

    g = BondGraph(points, bond_array)
    forces = g.per_bond(k, "k (stiffness)", nonnegative=True) * (g.length * g.axial_strain(strain))
    if g.order is not None:
        back = np.empty_like(forces)
        back[g.order] = forces
        forces = back
    return forces
