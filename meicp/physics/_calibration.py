"""The lattice's effective continuum properties, measured from its assembled matrices.

A homogeneous square lattice (spacing a; axial bonds of constant c_a, diagonal bonds c_d, an
optional area-rate term κ_c per cell) is a continuum at long wavelengths. A plane wave
u = û·e^{ik·x} meets the operator's symbol S(k) = Σ_q A_{pq}·e^{ik·(x_q − x_p)} at a point p
(meicp.assembly.bloch_symbol), and S(k)/(a²|k|²) tends to the continuum's ℂ contracted with
k̂: a transverse wave along x measures the shear viscosity (or modulus) in the lattice axes, a
transverse wave along the diagonal the shear at 45°, which is the normal viscosity η_n of the
lattice axes ((σ_xx − σ_yy)/2 = 2η_n·(D_xx − D_yy)/2), and a longitudinal wave along x the bulk
plus η_n. The homogeneous limit k → 0 is exact from the symbol's second derivative
−Σ_q A_{pq}·d_q⊗d_q/2 (an affine flow); finite wavelengths L = N·a show how a flow that
varies on the scale L sees the lattice (errors O((a/L)²)).

:func:`lattice_properties` measures them for given bond constants (dashpots or springs: the
same tensor); the expected values are c_d (shear), c_a/2 (normal) and (c_a + 2c_d)/2 + κ_c
(bulk), so c_a = 2c_d makes the lattice isotropic, and a power-law tangent (η_n = η/n, shear η)
is c_a = 2η/n, c_d = η (meicp.assembly.bond_viscosities).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._errors import InputError
from ..assembly import (
    BondGraph,
    area_rate_matrix,
    axial_bonds,
    bloch_symbol,
    bonds,
    lattice,
    lattice_cells,
)


@dataclass(frozen=True)
class LatticeProperties:
    """Effective viscosities (or moduli) of a homogeneous lattice, per unit area.

    ``shear``: σ_xy = 2·shear·D_xy in the lattice axes; ``normal``: the same at 45°, i.e.
    (σ_xx − σ_yy)/2 = 2·normal·(D_xx − D_yy)/2; ``bulk``: (σ_xx + σ_yy)/2 = bulk·div v.
    ``wavelength`` of the plane waves, in lattice spacings (inf: the homogeneous limit).
    Made by :func:`lattice_properties`; in the unit of the bond constants (a viscosity for
    dashpots, a modulus for springs).

    Attributes
    ----------
    shear : float
        σ_xy = 2·shear·D_xy in the lattice axes.
    normal : float
        The shear at 45°: (σ_xx − σ_yy)/2 = 2·normal·(D_xx − D_yy)/2.
    bulk : float
        (σ_xx + σ_yy)/2 = bulk·div v.
    wavelength : float
        The plane waves' wavelength, in lattice spacings (inf: the homogeneous limit).
    """
    shear: float

    normal: float
    bulk: float
    wavelength: float

    @property
    def anisotropy(self) -> float:
        """normal/shear: 1 for an isotropic lattice, 1/n for a power-law tangent."""
        return self.normal / self.shear

    @property
    def bulk_over_shear(self) -> float:
        """κ/η: the lattice's compressibility (∞: incompressible)."""
        return self.bulk / self.shear


def _patch(axial: float, diagonal: float, area_rate: float):
    """A 5 × 5 homogeneous lattice patch: its operator and its centre point."""
    for name, value in (("axial", axial), ("diagonal", diagonal), ("area_rate", area_rate)):
        if not (np.isfinite(value) and value >= 0):
            raise InputError(f"{name} must be a finite constant >= 0, got {value!r}.")
    pts = lattice(5, 5)
    b = bonds(pts, 1.5, 8)
    graph = BondGraph(pts, b)
    c = np.where(axial_bonds(pts, b), float(axial), float(diagonal))
    A = graph.viscosity(c)
    if area_rate:
        A = A + area_rate_matrix(pts, lattice_cells(5, 5), float(area_rate))
    return A, pts, 12


def lattice_properties(axial: float, diagonal: float, *, area_rate: float = 0.0,
                       wavelength: float = math.inf) -> LatticeProperties:
    """Measure a homogeneous lattice's shear, normal and bulk viscosity (or moduli).

    Parameters
    ----------
    axial, diagonal : float
        The bond constants of the axial and the diagonal bonds (dashpots μ or springs k).
    area_rate : float
        κ_c of the area-rate term per cell (0: none).
    wavelength : float
        L/a of the plane waves; ``math.inf`` for the homogeneous limit.

    Returns
    -------
    LatticeProperties

    Examples
    --------
    >>> p = lattice_properties(2.0, 1.0)       # calibrated: isotropic, κ = 2η
    >>> round(p.shear, 12), round(p.normal, 12), round(p.bulk, 12)
    (1.0, 1.0, 2.0)
    """
    A, pts, centre = _patch(axial, diagonal, area_rate)
    if math.isinf(wavelength):
        rows = A[[2 * centre, 2 * centre + 1]].tocoo()
        d = pts[rows.col // 2] - pts[centre]
        T = np.zeros((2, 2, 2, 2))           # T[i, j, a, b] = −½ Σ A_{pi,qj} d_a d_b
        np.add.at(T, (rows.row, rows.col % 2), -0.5 * rows.data[:, None, None]
                  * d[:, :, None] * d[:, None, :])

        def wave(direction, polarisation):
            return float(polarisation @ np.einsum("ijab,a,b->ij", T, direction, direction)
                         @ polarisation)
    else:
        if not wavelength >= 2:
            raise InputError(f"wavelength must be >= 2 lattice spacings, got {wavelength!r}.")
        kk = 2.0 * math.pi / float(wavelength)

        def wave(direction, polarisation):
            S = bloch_symbol(A, pts, centre, kk * direction)
            return float((polarisation @ S @ polarisation).real) / kk ** 2
    x, y = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    d1, d2 = np.array([1.0, 1.0]) / math.sqrt(2), np.array([1.0, -1.0]) / math.sqrt(2)
    shear = wave(x, y)
    normal = wave(d1, d2)
    bulk = wave(x, x) - normal
    return LatticeProperties(shear, normal, bulk, float(wavelength))
