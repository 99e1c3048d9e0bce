"""Named, reproducible set-ups: points, materials, bonds, boundary conditions and a regime.

    scene = meicp.scenes.build("layer-in-matrix", shortening=0.02)
    problem = scene.problem()        # the canonical MEiCP of the scene's regime, fixed dofs gone
    sol = meicp.solve(problem)
    u = scene.expand(sol.x)          # back to all 2n dofs, in the seed's order (u1x, u1y, ...)

A scene assembles a matrix only when first asked, and only the ones its regime needs
(the elastic regime never builds the viscosity matrix; the viscous one never builds the mass).

The module is over 400 lines because the Scene class and the seven named builders it serves are
one concern: each builder is a dozen lines of geometry and boundary conditions behind a
docstring that `meicp scenes` prints.
"""
from __future__ import annotations

import inspect
from functools import cached_property

import numpy as np

from ._amg import rigid_body_modes
from ._errors import InputError
from ._problem import MEiCP, QuadraticMEiCP
from ._solution import Solution
from ._text import typed
from ._verdict import Stability, stability
from .assembly import (
    MATERIAL_A,
    MATERIAL_B,
    REGIMES,
    BondGraph,
    Boundary,
    bonds,
    canonical_problem,
    dof,
    in_range_pairs,
    lattice,
    layer_in_matrix,
    mass_matrix,
    pair_constants,
    point_masses,
    quadratic_problem,
    random_points,
    two_layers,
)
from .assembly._loading import bond_forces, far_field_strain, pure_shear, shortening_strain


class Scene:
    """A point model with materials, bonds, boundary conditions and a regime.

    Material constants per material pair: ``stiffness_constants``, ``viscosity_constants`` as (A–A,
    B–B), the A–B value their series combination (``stiffness``, ``viscosity`` are the matrices);
    ``density`` as (A, B). ``strain`` is the far-field small strain (2×2) that pre-stresses the
    springs, ``strain_rate`` the strain rate that pre-stresses the dashpots
    (meicp.assembly._loading).
    """

    def __init__(self, name: str, points, labels, radius: float, *, fixed=(), contact=(),
                 contact_sign=None, regime: str = "elastic", stiffness_constants=(1.0, 1.0),
                 viscosity_constants=(1.0, 1.0), density=(1.0, 1.0), strain=None, strain_rate=None,
                 max_bonds: int = 8, params: dict | None = None):
        if regime not in REGIMES:
            raise InputError(f"unknown regime {regime!r}: choose one of {', '.join(REGIMES)}.")
        self.name = name
        self.params = dict(params or {})
        self.points = np.asarray(points, dtype=np.float64)
        self.labels = np.asarray(labels, dtype=np.int64)
        self.radius = float(radius)
        self.max_bonds = int(max_bonds)
        self.bonds = bonds(self.points, self.radius, self.max_bonds)
        self.boundary = Boundary(len(self.points), fixed, contact, contact_sign)
        self.regime = regime
        self.stiffness_constants = tuple(map(float, stiffness_constants))
        self.viscosity_constants = tuple(map(float, viscosity_constants))
        self.density = tuple(map(float, density))
        self.strain = None if strain is None else np.asarray(strain, dtype=np.float64)
        self.strain_rate = (None if strain_rate is None
                            else np.asarray(strain_rate, dtype=np.float64))

    def __repr__(self) -> str:
        return (f"Scene({self.name!r}, points={len(self.points)}, bonds={len(self.bonds)}, "
                f"regime={self.regime!r}, {self.boundary})")

    # -- the model -------------------------------------------------------------------------
    @property
    def n_points(self) -> int:
        return len(self.points)

    @cached_property
    def graph(self) -> BondGraph:
        return BondGraph(self.points, self.bonds)

    @cached_property
    def in_range_pairs(self) -> np.ndarray:
        """All pairs within range before the reduction (seed Figure 1A)."""
        return in_range_pairs(self.points, self.radius)

    @cached_property
    def bond_stiffness(self) -> np.ndarray:
        return pair_constants(self.labels, self.bonds, *self.stiffness_constants)

    @cached_property
    def bond_viscosity(self) -> np.ndarray:
        return pair_constants(self.labels, self.bonds, *self.viscosity_constants)

    @cached_property
    def bond_forces(self) -> np.ndarray:
        """Axial pre-stress force per bond (tension > 0): N = k·L·tᵀεt + μ·L·tᵀε̇t."""
        if self.strain is None and self.strain_rate is None:
            return np.zeros(len(self.bonds))
        # the graph stores bonds in the scene's (lexicographic) order: g.order is None
        return bond_forces(
            self.graph, strain=self.strain, strain_rate=self.strain_rate,
            stiffness=self.bond_stiffness if self.strain is not None else None,
            viscosity=self.bond_viscosity if self.strain_rate is not None else None)

    @cached_property
    def masses(self) -> np.ndarray:
        return point_masses(self.points, self.labels, self.density)

    # -- matrices, each built on first use ------------------------------------------------
    @cached_property
    def adjacency(self):
        return self.graph.adjacency()

    @cached_property
    def elastic_stiffness(self):
        return self.graph.stiffness(self.bond_stiffness)

    @cached_property
    def geometric_stiffness(self):
        return self.graph.geometric(self.bond_forces)

    @cached_property
    def stiffness(self):
        """Total stiffness: elastic plus geometric (of the pre-stress), when there is one."""
        if not np.any(self.bond_forces):
            return self.elastic_stiffness
        return self.elastic_stiffness + self.geometric_stiffness

    @cached_property
    def mass(self):
        return mass_matrix(self.masses)

    @cached_property
    def viscosity(self):
        return self.graph.viscosity(self.bond_viscosity)

    # -- the canonical problem --------------------------------------------------------------
    def problem(self, regime: str | None = None) -> MEiCP:
        """The canonical MEiCP of the scene's regime (or of ``regime``), fixed dofs eliminated."""
        regime = regime or self.regime
        key = f"_problem_{regime}"
        if key not in self.__dict__:
            needs_mass = regime in ("elastic", "visco-elastic")
            needs_visc = regime in ("viscous", "visco-elastic")
            problem = canonical_problem(
                regime, self.boundary, self.stiffness,
                mass=self.mass if needs_mass else None,
                viscosity=self.viscosity if needs_visc else None,
                name=f"{self.name} ({regime})")
            # A = −K on the kept dofs (not a 2n linearization)
            if problem.n == self.boundary.n_kept:
                problem.near_null_space = rigid_body_modes(self.points, self.boundary.kept,
                                                           self.boundary.sign)
            self.__dict__[key] = problem
        return self.__dict__[key]

    def quadratic_problem(self) -> QuadraticMEiCP:
        """The visco-elastic problem in its direct quadratic form (λ²M + λC + K)v = w, fixed dofs
        eliminated: QuadraticMEiCP(M_r, C_r, K_r, free), reduced like ``problem()``. Its 2n
        linearization is ``problem("visco-elastic")``; both are judged by the same residual."""
        if "_quadratic" not in self.__dict__:
            self.__dict__["_quadratic"] = quadratic_problem(
                self.boundary, self.stiffness, self.mass, self.viscosity,
                name=f"{self.name} (visco-elastic, quadratic)")
        return self.__dict__["_quadratic"]

    def expand(self, x) -> np.ndarray:
        """A solution vector of ``problem()`` (or a Solution, as ``growth_rate`` takes) mapped
        back to all 2n dofs (zeros at fixed dofs).

        For the 2n visco-elastic form z = (v, λv) the displacement part v is returned.
        """
        x = np.asarray(x.x if isinstance(x, Solution) else x, dtype=np.float64).ravel()
        nk = self.boundary.n_kept
        if x.size == 2 * nk:
            x = x[:nk]
        return self.boundary.expand(x)

    def growth_rate(self, solution: Solution | float, regime: str | None = None) -> float:
        """The physical growth rate of a solution's eigenvalue: √μ in the elastic regime (μ = λ²),
        λ otherwise; NaN where there is no growth (μ < 0 or λ < 0)."""
        lam = solution.lam if isinstance(solution, Solution) else float(solution)
        regime = regime or self.regime
        if regime == "elastic":
            return float(np.sqrt(lam)) if lam >= 0 else float("nan")
        return float(lam) if lam >= 0 else float("nan")

    def stability(self, regime: str | None = None, *, time_limit: float | None = None,
                  tol: float = 1e-10, **options) -> Stability:
        """Stable, unstable or undecided in the scene's regime (or ``regime``), with the bound or
        the mode that proves it (meicp._verdict.stability; ``options`` go there: found, starts,
        seed, dnn, branch, max_nodes). The mode of a visco-elastic verdict is z = (v, λv):
        ``expand`` maps it back."""
        return stability(self.problem(regime), time_limit=time_limit, tol=tol, **options)

    def interface_bonds(self) -> np.ndarray:
        """Mask of bonds joining material A to material B."""
        return self.labels[self.bonds[:, 0]] != self.labels[self.bonds[:, 1]]


# -- the named scenes --------------------------------------------------------------------------
_SCENES: dict[str, callable] = {}


def _scene(name):
    def register(fn):
        _SCENES[name] = fn
        return fn
    return register


def names() -> list[str]:
    """Names of the built-in scenes."""
    return list(_SCENES)


def build(name: str, **params) -> Scene:
    """Build the named scene; ``params`` override its defaults (see ``describe(name)``), each
    typed from the builder's annotation or default (meicp._text.typed: "8" or 8.0 → 8 for an int,
    2.5 for one refused); ranges are the builder's own checks."""
    signature = parameters(name)
    accepted = signature.parameters
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise InputError(f"scene {name!r} has no parameter {', '.join(unknown)}: "
                         f"it accepts {', '.join(accepted)}.")
    return _SCENES[name](**{k: typed(k, v, signature, what="scene parameter") for k,
                            v in params.items()})


def parameters(name: str) -> inspect.Signature:
    """The named scene's parameters with their defaults (the signature of its builder)."""
    if name not in _SCENES:
        raise InputError(f"unknown scene {name!r}: choose one of {', '.join(_SCENES)}.")
    return inspect.signature(_SCENES[name])


def describe(name: str) -> str:
    """The scene's docstring and its parameters with their defaults."""
    return f"{name}{parameters(name)}\n{inspect.getdoc(_SCENES[name])}"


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


@_scene("seed-quad4")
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


@_scene("seed-16")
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


@_scene("two-layer")
def _two_layer(nx: int = 12, rows_a: int = 3, rows_b: int = 3, jitter: float = 0.1, seed: int = 0,
               regime: str = "elastic", stiffness=(10.0, 1.0), viscosity=(10.0, 1.0),
               density=(1.0, 1.0), shortening: float = 0.0):
    """Seed Figure 2A: material A (rows_a rows, stiffer by default) over material B, on a
    jittered square lattice bonded to its 8 nearest neighbours. Side walls clamped, the bottom
    row rests on a rigid base (u_y ≥ 0)."""
    _whole(0, seed=seed)
    _whole(3, nx=nx)            # the side walls are clamped: nx <= 2 leaves nothing to move
    _whole(1, rows_a=rows_a, rows_b=rows_b)
    pts, labels = two_layers(nx, rows_a, rows_b, 1.0, jitter, seed)
    return Scene("two-layer", pts, labels, radius=1.5, **_walls_and_base(nx, rows_a + rows_b),
                 regime=regime,
                 stiffness_constants=stiffness, viscosity_constants=viscosity, density=density,
                 strain=pure_shear(shortening) if shortening else None,
                 params=dict(nx=nx, rows_a=rows_a, rows_b=rows_b, jitter=jitter, seed=seed,
                             regime=regime, shortening=shortening))


def _load(scene: Scene, shortening=0.0, extension=0.0, shear=0.0) -> Scene:
    """Pre-stress a freshly built lattice scene by a far-field strain (meicp.assembly._loading):
    layer-parallel shortening or extension with the layer-normal strain that leaves no
    layer-normal stress on the square lattice, plus simple shear. Set before any matrix is built."""
    scene.strain = far_field_strain(shortening, extension, shear)
    return scene


@_scene("layer-in-matrix")
def _layer_in_matrix(shortening: float = 0.0, nx: int = 48, rows_below: int = 6,
                     rows_layer: int = 2,
                     rows_above: int = 6, stiffness_contrast: float = 100.0,
                     viscosity_contrast: float = 1000.0, regime: str = "viscous",
                     extension: float = 0.0, shear: float = 0.0, lid: bool = True,
                     jitter: float = 0.0, seed: int = 0, density=(1.0, 1.0)):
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
    Default regime: viscous (the geological limit, (λC_v + K)v = w)."""
    for name, value in (("nx", nx), ("rows_below", rows_below), ("rows_layer", rows_layer),
                        ("rows_above", rows_above)):
        if int(value) != value or value < (3 if name == "nx" else 1):
            raise InputError(f"{name} must be an integer >= {3 if name == 'nx' else 1}, got "
                             f"{value!r}.")
    for name, value in (("stiffness_contrast", stiffness_contrast),
                        ("viscosity_contrast", viscosity_contrast)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{name} must be a positive number (layer / matrix), got {value!r}.")
    _whole(0, seed=seed)
    pts, labels = layer_in_matrix(int(nx), int(rows_below), int(rows_layer), int(rows_above), 1.0,
                                  jitter, seed)
    scene = Scene("layer-in-matrix", pts, labels, radius=1.5,
                  **_walls_and_base(int(nx), int(rows_below + rows_layer + rows_above), lid),
                  regime=regime, stiffness_constants=(stiffness_contrast, 1.0),
                  viscosity_constants=(viscosity_contrast, 1.0), density=density,
                  params=dict(shortening=shortening, extension=extension, shear=shear, nx=nx,
                              rows_below=rows_below, rows_layer=rows_layer, rows_above=rows_above,
                              stiffness_contrast=stiffness_contrast,
                              viscosity_contrast=viscosity_contrast, regime=regime, lid=lid,
                              jitter=jitter, seed=seed))
    return _load(scene, shortening, extension, shear)


@_scene("fold-cell")
def _fold_cell(wavelength: int = 24, rows_layer: int = 2, rows_matrix: int = 12,
               viscosity_contrast: float = 100.0, shortening_rate: float = 1.0):
    """Half a fold wavelength of a viscous layer in a viscous matrix, for Biot's theory: a
    purely viscous body (no springs; Newtonian dashpots, the layer ``viscosity_contrast`` times
    the matrix) pre-stressed by layer-parallel shortening at ``shortening_rate`` (N = μ·L·tᵀε̇t).
    The cell is wavelength/2 wide; its side walls are symmetry planes through a crest and a
    trough (u_x = 0, u_y free) and the top and bottom matrix rows are held (the far field). The
    fold of that wavelength is the cell's mode whose layer-normal displacement changes sign
    once; growth rates come out in units of the shortening rate. Regime: viscous."""
    if int(wavelength) != wavelength or wavelength < 4 or wavelength % 2:
        raise InputError("wavelength must be an even integer >= 4 (lattice spacings), got "
                         f"{wavelength!r}.")
    if not (np.isfinite(shortening_rate) and shortening_rate > 0):
        raise InputError(f"shortening_rate must be positive, got {shortening_rate!r}.")
    nx = int(wavelength) // 2 + 1
    ny = 2 * int(rows_matrix) + int(rows_layer)
    pts, labels = layer_in_matrix(nx, int(rows_matrix), int(rows_layer), int(rows_matrix))
    ix, iy = np.arange(nx * ny) % nx, np.arange(nx * ny) // nx
    far = np.flatnonzero((iy == 0) | (iy == ny - 1))
    sides = np.flatnonzero(((ix == 0) | (ix == nx - 1)) & (iy > 0) & (iy < ny - 1))
    fixed = np.concatenate([dof(far, "x"), dof(far, "y"), dof(sides, "x")])
    scene = Scene("fold-cell", pts, labels, radius=1.5, fixed=fixed, regime="viscous",
                  stiffness_constants=(0.0, 0.0), viscosity_constants=(viscosity_contrast, 1.0),
                  params=dict(wavelength=wavelength, rows_layer=rows_layer, rows_matrix=rows_matrix,
                              viscosity_contrast=viscosity_contrast,
                              shortening_rate=shortening_rate))
    scene.strain_rate = shortening_strain(shortening_rate)
    return scene


@_scene("column")
def _column(ny: int = 5, slenderness: float = 20.0, shortening: float = 0.0,
            regime: str = "elastic",
            stiffness: float = 1.0, viscosity: float = 1.0, density: float = 1.0):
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
    scene = Scene("column", pts, np.zeros(len(pts), dtype=np.int64), radius=1.5, fixed=fixed,
                  regime=regime, stiffness_constants=(stiffness, stiffness),
                  viscosity_constants=(viscosity, viscosity),
                  density=(density, density),
                  params=dict(ny=ny, slenderness=slenderness, shortening=shortening, regime=regime))
    return _load(scene, shortening)


@_scene("lattice")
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
