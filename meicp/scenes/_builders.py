"""The built-in scenes: one builder each, registered by name (meicp.scenes.register), whose
docstring says what it models (``meicp scenes`` prints it) and whose signature is its
parameters. Each builder checks its parameters (InputError) and returns a Scene with its loads
given at construction.
"""
from __future__ import annotations

import numpy as np

from .._errors import InputError
from ..assembly import (
    AREA_RATE,
    MATERIAL_A,
    MATERIAL_B,
    CellMaterials,
    dof,
    extension_strain,
    far_field_strain,
    lattice,
    lattice_cells,
    layer_in_matrix,
    pure_shear,
    random_points,
    shortening_strain,
    two_layers,
)
from ._registry import register
from ._scene import Scene


def _whole(low: int, **values) -> None:
    """InputError unless every value is an integer >= low (seeds, lattice sizes)."""
    for name, value in values.items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer, float)) \
                or int(value) != value or value < low:
            raise InputError(f"{name} must be an integer >= {low}, got {value!r}.")


def _walls_and_base(nx: int, ny: int, lid: bool = False) -> dict:
    """Boundary of a lattice numbered row by row (x fastest): clamped side walls (both dofs of
    the first and last column fixed), a rigid frictionless base under the bottom row
    (u_y >= 0, contact dofs) and, with ``lid``, a rigid lid on the top row (u_y <= 0)."""
    ix, iy = np.arange(nx * ny) % nx, np.arange(nx * ny) // nx
    inner = (ix > 0) & (ix < nx - 1)
    walls = np.flatnonzero(~inner)
    base = np.flatnonzero(inner & (iy == 0))
    top = np.flatnonzero(inner & (iy == ny - 1)) if lid and ny > 1 else np.array([], dtype=np.int64)
    return dict(fixed=np.concatenate([dof(walls, "x"), dof(walls, "y")]),
                contact=np.concatenate([dof(base, "y"), dof(top, "y")]),
                contact_sign=np.concatenate([np.ones(base.size), -np.ones(top.size)]))


@register("seed-quad4")
def _seed_quad4(regime: str = "elastic", stiffness=(1.0, 1.0), viscosity=(1.0, 1.0),
                density=(1.0, 1.0), shortening: float = 0.0):
    """The seed's 4-node cell (Figures 2B and 3): a quadrilateral with its 6 bonds
    α (1–2), β (2–3), γ (1–3), θ (2–4), φ (3–4), δ (1–4). Nodes 1, 2 are material B (below the
    interface), 3, 4 material A. Node 1 is pinned; node 2 runs on a guide (x fixed) and rests on
    the base (u_y ≥ 0, a contact dof)."""
    pts = np.array([[0.0, 0.0], [1.0, 0.15], [1.1, 1.05], [-0.05, 0.9]])
    labels = np.array([MATERIAL_B, MATERIAL_B, MATERIAL_A, MATERIAL_A])
    return Scene("seed-quad4", pts, labels, radius=2.0, fixed=[0, 1, 2], contact=[3],
                 regime=regime, stiffness_constants=stiffness, viscosity_constants=viscosity,
                 density=density,
                 strain=pure_shear(shortening) if shortening else None,
                 params=dict(regime=regime, shortening=shortening))


@register("seed-16")
def _seed_16(seed: int = 7, radius: float = 0.6, regime: str = "elastic", stiffness=(1.0, 1.0),
             viscosity=(1.0, 1.0), density=(1.0, 1.0), shortening: float = 0.0):
    """16 random points in the unit square (seed Figure 1), at least 0.12 apart, bonded within
    ``radius`` and reduced to at most 8 bonds per node. One material (A). The lowest-left point is
    pinned, the lowest-right point runs on a vertical guide (x fixed), the four lowest other
    points rest on a rigid base (u_y >= 0) and the three highest touch a rigid lid (u_y <= 0)."""
    _whole(0, seed=seed)
    pts = random_points(16, (1.0, 1.0), min_spacing=0.12, seed=seed)
    labels = np.full(16, MATERIAL_A)
    by_height = np.argsort(pts[:, 1])
    low = by_height[:6]
    pin = low[np.argmin(pts[low, 0])]
    guide = low[np.argmax(pts[low, 0])]
    resting = [p for p in by_height if p != pin][:4]
    lidded = by_height[-3:]
    fixed = [2 * pin, 2 * pin + 1, 2 * guide]
    contact = [2 * p + 1 for p in resting] + [2 * p + 1 for p in lidded]
    sign = [1.0] * len(resting) + [-1.0] * len(lidded)
    return Scene("seed-16", pts, labels, radius=radius, fixed=fixed, contact=contact,
                 contact_sign=sign,
                 regime=regime, stiffness_constants=stiffness, viscosity_constants=viscosity,
                 density=density,
                 strain=pure_shear(shortening) if shortening else None,
                 params=dict(seed=seed, radius=radius, regime=regime, shortening=shortening))


@register("two-layer")
def _two_layer(nx: int = 12, rows_a: int = 3, rows_b: int = 3, jitter: float = 0.1, seed: int = 0,
               regime: str = "elastic", stiffness=(10.0, 1.0), viscosity=(10.0, 1.0),
               density=(1.0, 1.0), shortening: float = 0.0, stress_exponent=(1.0, 1.0)):
    """Seed Figure 2A: material A (rows_a rows, stiffer by default) over material B, on a
    jittered square lattice bonded to its 8 nearest neighbours. Side walls clamped, the bottom
    row rests on a rigid base (u_y ≥ 0). ``stress_exponent`` (A, B): the dashpots as the
    tangent of power-law fluids flowing in the lattice axes (axial bonds' viscosity / n)."""
    _whole(0, seed=seed)
    _whole(3, nx=nx)            # the side walls are clamped: nx <= 2 leaves nothing to move
    _whole(1, rows_a=rows_a, rows_b=rows_b)
    pts, labels = two_layers(nx, rows_a, rows_b, 1.0, jitter, seed)
    return Scene("two-layer", pts, labels, radius=1.5, **_walls_and_base(nx, rows_a + rows_b),
                 regime=regime,
                 stiffness_constants=stiffness, viscosity_constants=viscosity, density=density,
                 strain=pure_shear(shortening) if shortening else None,
                 stress_exponent=_exponents(stress_exponent),
                 params=dict(nx=nx, rows_a=rows_a, rows_b=rows_b, jitter=jitter, seed=seed,
                             regime=regime, shortening=shortening,
                             stress_exponent=_exponents(stress_exponent)))


@register("layer-in-matrix")
def _layer_in_matrix(shortening: float = 0.0, nx: int = 48, rows_below: int = 6,
                     rows_layer: int = 2, rows_above: int = 6, stiffness_contrast: float = 100.0,
                     viscosity_contrast: float = 1000.0, regime: str = "viscous",
                     extension: float = 0.0, shear: float = 0.0, lid: bool = True,
                     jitter: float = 0.0, seed: int = 0, density=(1.0, 1.0),
                     stress_exponent=(1.0, 1.0)):
    """A competent layer (material A, ``rows_layer`` rows) in a soft matrix (material B) between a
    rigid base (u_y >= 0) and, with ``lid``, a rigid lid (u_y <= 0); side walls clamped. Bonds are
    Kelvin–Voigt (spring ∥ dashpot); the layer is ``stiffness_contrast`` times stiffer and
    ``viscosity_contrast`` times more viscous than the matrix (A–B bonds: series values).

    Loading (meicp.physics): layer-parallel ``shortening`` s >= 0 or ``extension`` e >= 0, with
    the layer-normal strain that leaves no layer-normal stress (ε = [[−s, 0], [0, s/2]] here, so
    the pre-stress is in equilibrium across the interfaces), plus simple ``shear`` γ.

    Defaults (48 × 14 points, layer 2 rows in 6 + 6 matrix rows, contrasts 100 and 1000): stable
    at s = 0, folding past the critical shortening s_cr = 0.0490 (meicp.physics.
    critical_shortening), with a wavelength of about 23. The lid and base confine the matrix, so
    the layer folds inside it; without the lid the whole slab bows off the base at s = 0.018.
    Default regime: viscous (the geological limit, (λC_v + K)v = w). ``stress_exponent``
    (layer, matrix): the dashpots as the tangent of power-law fluids flowing in the loading's
    axes (a bond nearer an axis than a diagonal: its viscosity / n)."""
    for name, value in (("nx", nx), ("rows_below", rows_below), ("rows_layer", rows_layer),
                        ("rows_above", rows_above)):
        if int(value) != value or value < (3 if name == "nx" else 1):
            raise InputError(f"{name} must be an integer >= {3 if name == 'nx' else 1}, got "
                             f"{value!r}.")
    for name, contrast in (("stiffness_contrast", stiffness_contrast),
                           ("viscosity_contrast", viscosity_contrast)):
        if not (np.isfinite(contrast) and contrast > 0):
            raise InputError(f"{name} must be a positive number (layer / matrix), got "
                             f"{contrast!r}.")
    _whole(0, seed=seed)
    pts, labels = layer_in_matrix(int(nx), int(rows_below), int(rows_layer), int(rows_above), 1.0,
                                  jitter, seed)
    # layer-parallel shortening or extension with the layer-normal strain that leaves no
    # layer-normal stress on the square lattice, plus simple shear (meicp.assembly)
    return Scene("layer-in-matrix", pts, labels, radius=1.5,
                 **_walls_and_base(int(nx), int(rows_below + rows_layer + rows_above), lid),
                 regime=regime, stiffness_constants=(stiffness_contrast, 1.0),
                 viscosity_constants=(viscosity_contrast, 1.0), density=density,
                 strain=far_field_strain(shortening, extension, shear),
                 stress_exponent=_exponents(stress_exponent),
                 params=dict(shortening=shortening, extension=extension, shear=shear, nx=nx,
                             rows_below=rows_below, rows_layer=rows_layer, rows_above=rows_above,
                             stiffness_contrast=stiffness_contrast,
                             viscosity_contrast=viscosity_contrast, regime=regime, lid=lid,
                             jitter=jitter, seed=seed,
                             stress_exponent=_exponents(stress_exponent)))


FOLD_CELL_MODELS = ("bonds", "continuum")
BOUNDARIES = ("held", "free-slip")


@register("fold-cell")
def _fold_cell(wavelength: int = 24, rows_layer: int = 2, rows_matrix: int = 12,
               viscosity_contrast: float = 100.0, model: str = "bonds",
               loading: str = "shortening", strain_rate: float = 1.0,
               stress_exponent=(1.0, 1.0), viscosity_matrix: float = 1.0,
               thickness: float | None = None, area_rate: float | None = None,
               boundary: str = "held"):
    """Half a fold wavelength of a viscous layer in a viscous matrix: a purely viscous body (no
    springs) whose base flow is layer-parallel ``loading`` ("shortening" or "extension") at
    ``strain_rate``; growth rates come out in units of it. The cell is ``wavelength``/2 wide (in
    lattice spacings; wavelength even); its side walls are symmetry planes through a crest and a
    trough (u_x = 0), and the top and bottom rows, ``rows_matrix`` spacings from the layer, are
    the far field: ``boundary`` "held" (u = 0) or "free-slip" (u_y = 0). The layer is
    ``rows_layer`` spacings thick, ``viscosity_contrast`` times the matrix's
    ``viscosity_matrix``; ``thickness`` sets the layer's thickness in length units (the
    spacing is thickness/rows_layer; default 1). ``stress_exponent`` (layer, matrix). The fold of
    that wavelength is the cell's mode whose layer-normal displacement changes sign once.
    Regime: viscous.

    ``model`` "bonds" (the seed's model): equal dashpots on every bond (series values across the
    interfaces, which lie midway between point rows) pre-stressed by the base flow's strain
    rate (ν = ½ leaves no layer-normal stress), the pre-stress acting through the bonds'
    geometric stiffness; eigenvalues are growth rates of the perturbation.
    ``model`` "continuum": continuum materials on the lattice's cells (meicp.assembly.
    CellMaterials): orientation-dependent bond viscosities (axial 2η/n, diagonal η: the
    power-law tangent), the area-rate term κ = ``area_rate``·η (default 10⁵; 0: the bonds'
    own compressibility), interfaces on point rows (the layer's points are material A,
    its boundary rows included), and the base stress σ⁰_xx = ∓4η·ε̇ acting on the perturbed
    interfaces (the nominal stress); the eigenvalue of a mode is its d ln A/dt, FOLDER's
    (1 + q)·ε̇ in shortening and −(1 + q)·ε̇ in extension (meicp.physics.layer_growth_rate).
    The continuum problem is not symmetric: solve() takes it densely up to n = 3000; physics
    solves larger ones through the pre-stress's low rank."""
    _whole(4, wavelength=wavelength)
    _whole(1, rows_layer=rows_layer, rows_matrix=rows_matrix)
    if wavelength % 2:
        raise InputError("wavelength must be an even integer >= 4 (lattice spacings), got "
                         f"{wavelength!r}.")
    for option, choice, choices in (("model", model, FOLD_CELL_MODELS),
                                    ("loading", loading, ("shortening", "extension")),
                                    ("boundary", boundary, BOUNDARIES)):
        if choice not in choices:
            raise InputError(f"{option} must be one of {', '.join(choices)}, got {choice!r}.")
    for name, amount in (("strain_rate", strain_rate), ("viscosity_contrast", viscosity_contrast),
                         ("viscosity_matrix", viscosity_matrix)):
        if not (np.isfinite(amount) and amount > 0):
            raise InputError(f"{name} must be positive and finite, got {amount!r}.")
    if thickness is not None and not (np.isfinite(thickness) and thickness > 0):
        raise InputError(f"thickness must be positive (the layer's, in length units), got "
                         f"{thickness!r}.")
    n_layer, n_matrix = _exponents(stress_exponent)
    spacing = 1.0 if thickness is None else float(thickness) / int(rows_layer)
    nx = int(wavelength) // 2 + 1
    params = dict(wavelength=wavelength, rows_layer=rows_layer, rows_matrix=rows_matrix,
                  viscosity_contrast=viscosity_contrast, model=model, loading=loading,
                  strain_rate=strain_rate, stress_exponent=(n_layer, n_matrix),
                  viscosity_matrix=viscosity_matrix, thickness=thickness, area_rate=area_rate,
                  boundary=boundary)
    eta_layer, eta_matrix = viscosity_contrast * viscosity_matrix, float(viscosity_matrix)
    if model == "bonds":
        if area_rate:
            raise InputError("the 'bonds' model's pre-stress is the bonds' own, which carries no "
                             "pressure: the area-rate term needs model='continuum'.")
        ny = 2 * int(rows_matrix) + int(rows_layer)
        pts, labels = layer_in_matrix(nx, int(rows_matrix), int(rows_layer), int(rows_matrix),
                                      spacing)
        rate = (shortening_strain(strain_rate) if loading == "shortening"
                else extension_strain(strain_rate))
        return Scene("fold-cell", pts, labels, radius=1.5 * spacing,
                     fixed=_fold_cell_fixed(nx, ny, boundary), regime="viscous",
                     stiffness_constants=(0.0, 0.0),
                     viscosity_constants=(eta_layer, eta_matrix), strain_rate=rate,
                     stress_exponent=(n_layer, n_matrix), params=params)
    ny = 2 * int(rows_matrix) + int(rows_layer) + 1
    pts = lattice(nx, ny, spacing)
    row = np.arange(nx * ny) // nx
    labels = np.where((row >= rows_matrix) & (row <= rows_matrix + rows_layer),
                      MATERIAL_A, MATERIAL_B)
    cells = lattice_cells(nx, ny)
    cell_row = np.arange(len(cells)) // (nx - 1)
    in_layer = (cell_row >= rows_matrix) & (cell_row < rows_matrix + rows_layer)
    eta = np.where(in_layer, eta_layer, eta_matrix)
    sign = -1.0 if loading == "shortening" else 1.0
    stress = np.column_stack([sign * 4.0 * eta * strain_rate, np.zeros((len(cells), 2))])
    materials = CellMaterials(cells, eta, np.where(in_layer, n_layer, n_matrix),
                              area_rate=AREA_RATE if area_rate is None else area_rate,
                              stress=stress, kinematic_rate=-sign * strain_rate)
    return Scene("fold-cell", pts, labels, radius=1.5 * spacing,
                 fixed=_fold_cell_fixed(nx, ny, boundary), regime="viscous",
                 stiffness_constants=(0.0, 0.0), viscosity_constants=(eta_layer, eta_matrix),
                 materials=materials, params=params)


def _exponents(stress_exponent) -> tuple[float, float]:
    """(n_layer, n_matrix) from a pair (or one number for both), each >= 1."""
    values = np.atleast_1d(np.asarray(stress_exponent, dtype=np.float64))
    if values.size == 1:
        values = np.repeat(values, 2)
    if values.shape != (2,) or not np.all(np.isfinite(values)) or np.any(values < 1):
        raise InputError(f"stress_exponent must be (n_layer, n_matrix), each >= 1 (1: Newtonian), "
                         f"got {stress_exponent!r}.")
    return float(values[0]), float(values[1])


def _fold_cell_fixed(nx: int, ny: int, boundary: str) -> np.ndarray:
    """Fixed dofs of a fold cell: the far rows held (both dofs) or on free-slip walls (u_y), the
    side walls symmetry planes (u_x) on every row the far field leaves free."""
    ix, iy = np.arange(nx * ny) % nx, np.arange(nx * ny) // nx
    far = np.flatnonzero((iy == 0) | (iy == ny - 1))
    side = (ix == 0) | (ix == nx - 1)
    if boundary == "held":
        sides = np.flatnonzero(side & (iy > 0) & (iy < ny - 1))
        return np.concatenate([dof(far, "x"), dof(far, "y"), dof(sides, "x")])
    return np.concatenate([dof(far, "y"), dof(np.flatnonzero(side), "x")])


@register("column")
def _column(ny: int = 5, slenderness: float = 20.0, shortening: float = 0.0,
            regime: str = "elastic", stiffness: float = 1.0, viscosity: float = 1.0,
            density: float = 1.0):
    """A slender lattice column for Euler's buckling load: ny rows (odd) of spacing 1, thickness
    h = ny − 1, length L = slenderness·h, pinned at the middle point of its left end (both dofs)
    and on a roller at the middle point of its right end (u_y fixed). Axial shortening s with
    free lateral strain (no lateral stress). Euler: buckling at s_E = π²h²/(12L²) =
    π²/(12·slenderness²) as the lattice is refined (ny grows at fixed slenderness)."""
    if int(ny) != ny or ny < 3 or ny % 2 == 0:
        raise InputError(f"ny must be an odd integer >= 3 (a middle row for the pins), got {ny!r}.")
    nx = int(round(slenderness * (ny - 1))) + 1
    if nx < ny:
        raise InputError(f"slenderness must be >= 1 (length / thickness), got {slenderness!r}.")
    pts = lattice(nx, int(ny))
    mid = (int(ny) // 2) * nx
    fixed = [2 * mid, 2 * mid + 1, 2 * (mid + nx - 1) + 1]
    return Scene("column", pts, np.zeros(len(pts), dtype=np.int64), radius=1.5, fixed=fixed,
                 regime=regime, stiffness_constants=(stiffness, stiffness),
                 viscosity_constants=(viscosity, viscosity), density=(density, density),
                 strain=far_field_strain(shortening),
                 params=dict(ny=ny, slenderness=slenderness, shortening=shortening,
                             regime=regime))


@register("lattice")
def _lattice(nx: int = 20, ny: int = 10, regime: str = "elastic", shortening: float = 0.0,
             lid: bool = True, stiffness: float = 1.0, viscosity: float = 1.0,
             density: float = 1.0):
    """A regular nx × ny square lattice (8 bonds per interior node), one material, for
    benchmarks: 2·nx·ny dofs before the side walls are clamped; the bottom row on a rigid base
    and, with ``lid``, the top row under a rigid lid, so that the lowest unilateral mode can
    neither bow up nor down as a whole and the contact set matters."""
    _whole(3, nx=nx)            # the side walls are clamped: nx <= 2 leaves nothing to move
    _whole(1, ny=ny)
    pts = lattice(nx, ny)
    return Scene("lattice", pts, np.zeros(len(pts), dtype=np.int64), radius=1.5,
                 **_walls_and_base(nx, ny, lid), regime=regime,
                 stiffness_constants=(stiffness, stiffness),
                 viscosity_constants=(viscosity, viscosity), density=(density, density),
                 strain=pure_shear(shortening) if shortening else None,
                 params=dict(nx=nx, ny=ny, regime=regime, shortening=shortening, lid=lid))
