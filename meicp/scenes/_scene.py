"""The Scene: a point model with its materials, bonds, boundary conditions, loads and regime.

A scene assembles a matrix only when first asked, and only the ones its regime needs (the
elastic regime never builds the viscosity matrix; the viscous one never builds the mass). What a
regime needs and what its eigenvalue means come from its meicp.assembly.Regime.

Over 400 lines: one room, the Scene record and the matrices it derives on demand from its
own data (bonds, constants, loads, continuum materials) into its regime's problem; each is a few
lines, and a numpydoc section for every public member of the class is most of the length.
"""
from __future__ import annotations

import inspect
from functools import cached_property
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._amg import rigid_body_modes
from .._errors import InputError
from .._problem import MEiCP, QuadraticMEiCP
from .._solution import Solution
from .._verdict import Stability, stability
from ..assembly import (
    BondGraph,
    Boundary,
    CellMaterials,
    Regime,
    axial_bonds,
    bond_forces,
    bonds,
    canonical_problem,
    in_range_pairs,
    mass_matrix,
    pair_constants,
    point_masses,
    quadratic_problem,
)
from ..assembly import regime as regime_of


class Scene:
    """A point model with materials, bonds, boundary conditions and a regime.

    The bonds are made at once (all pairs within ``radius``, reduced to at most ``max_bonds``
    per point); every matrix is built on first use, and only those its regime needs. Material
    constants are per material pair: ``stiffness_constants`` and ``viscosity_constants`` as
    (A–A, B–B), the A–B value their series combination (``stiffness``, ``viscosity`` are the
    matrices); ``density`` as (A, B). ``strain`` is the far-field small strain (2×2) that
    pre-stresses the springs, ``strain_rate`` the strain rate that pre-stresses the dashpots
    (meicp.assembly._loading). The named scenes are made by :func:`build`.

    ``stress_exponent`` (A, B): the dashpots are the tangent of a power-law fluid flowing in the
    lattice axes, so a bond nearer an axis than a diagonal carries the normal-stress viscosity,
    divided by n, and a diagonal the shear viscosity (A–B bonds: the series value of the two).
    ``materials`` (meicp.assembly.CellMaterials) replaces the material-pair constants by
    continuum materials on the lattice's cells: orientation-dependent bond viscosities from
    (η, n), the area-rate term and, when it carries a base stress, the pre-stress that acts on
    the perturbed geometry in place of the bonds' geometric stiffness.

    Parameters
    ----------
    name : str
        The scene's name, for messages and problem names.
    points : array_like
        The n points, (n, 2).
    labels : array_like of int
        The material of each point, (n,): 0 for A, 1 for B (meicp.assembly.MATERIAL_A, _B).
    radius : float
        Points closer than this are bonded (before the reduction to ``max_bonds``).
    fixed : array_like of int, optional
        The fixed dofs (dof 2i is u_ix, 2i+1 is u_iy).
    contact : array_like of int, optional
        The contact dofs, each with a unilateral constraint sign·u ≥ 0.
    contact_sign : array_like, optional
        One ±1 per contact dof (default +1: a base under the point; −1 a lid above it).
    regime : {"elastic", "viscous", "visco-elastic"} or Regime, optional
        Default "elastic".
    stiffness_constants, viscosity_constants : tuple of float, optional
        The spring and dashpot constants (A–A, B–B); default (1, 1).
    density : tuple of float, optional
        The densities (A, B); default (1, 1).
    strain, strain_rate : array_like, optional
        The far-field small strain and strain rate (2×2) that pre-stress the bonds.
    max_bonds : int, optional
        The most bonds a point keeps (default 8).
    stress_exponent : tuple of float, optional
        The power-law exponents (A, B) of the dashpots (default (1, 1): Newtonian).
    materials : meicp.assembly.CellMaterials, optional
        Continuum materials on the lattice's cells, in place of the material-pair constants.
    params : dict, optional
        The parameters the scene was built with (a builder's, for the record).

    Attributes
    ----------
    name, params, points, labels, radius, max_bonds, regime, stiffness_constants,
    viscosity_constants, density, strain, strain_rate, stress_exponent, materials
        As given (arrays as float or int ndarrays, the regime as its name).
    bonds : ndarray of int
        The bonds, (m, 2), i < j per row, in lexicographic order.
    boundary : meicp.assembly.Boundary
        The roles of the 2n dofs (fixed, contact with their signs, free) and the reduction
        to the kept dofs.

    Raises
    ------
    InputError
        Bad points, radius or max_bonds; dofs out of range or both fixed and contact; a
        contact_sign that is not ±1 per contact dof; an unknown regime.

    Examples
    --------
    >>> import meicp
    >>> from meicp.scenes import Scene
    >>> scene = Scene("triangle", [[0, 0], [1, 0], [0.5, 0.8]], [0, 0, 0], radius=1.5,
    ...               fixed=[0, 1, 3], contact=[5])
    >>> scene
    Scene('triangle', points=3, bonds=3, regime='elastic',
          Boundary(points=3, fixed=3, contact=1, free=2))
    >>> scene.problem()
    MEiCP(n=3, |F|=2, |C|=1, sparse, symmetric=True, name='triangle (elastic)')
    >>> scene.stability().verdict
    'stable'
    """

    def __init__(self, name: str, points: ArrayLike, labels: ArrayLike, radius: float, *,
                 fixed: ArrayLike = (), contact: ArrayLike = (),
                 contact_sign: ArrayLike | None = None, regime: str | Regime = "elastic",
                 stiffness_constants: tuple[float, float] = (1.0, 1.0),
                 viscosity_constants: tuple[float, float] = (1.0, 1.0),
                 density: tuple[float, float] = (1.0, 1.0), strain: ArrayLike | None = None,
                 strain_rate: ArrayLike | None = None, max_bonds: int = 8,
                 stress_exponent: tuple[float, float] = (1.0, 1.0),
                 materials: CellMaterials | None = None,
                 params: dict[str, Any] | None = None):
        self.name = name
        self.params = dict(params or {})
        self.points = np.asarray(points, dtype=np.float64)
        self.labels = np.asarray(labels, dtype=np.int64)
        self.radius = float(radius)
        self.max_bonds = int(max_bonds)
        self.bonds = bonds(self.points, self.radius, self.max_bonds)
        self.boundary = Boundary(len(self.points), fixed, contact, contact_sign)
        #: the regime's name (meicp.assembly.REGIMES; InputError for any other)
        self.regime = regime_of(regime).name
        self.stiffness_constants = tuple(map(float, stiffness_constants))
        self.viscosity_constants = tuple(map(float, viscosity_constants))
        self.density = tuple(map(float, density))
        self.strain = None if strain is None else np.asarray(strain, dtype=np.float64)
        self.strain_rate = (None if strain_rate is None
                            else np.asarray(strain_rate, dtype=np.float64))
        self.stress_exponent = tuple(map(float, stress_exponent))
        if len(self.stress_exponent) != 2 or not all(np.isfinite(n) and n >= 1
                                                      for n in self.stress_exponent):
            raise InputError(f"stress_exponent must be (n_A, n_B), each >= 1 (1: Newtonian), got "
                             f"{stress_exponent!r}.")
        self.materials = materials
        if materials is not None and self.stress_exponent != (1.0, 1.0):
            raise InputError("give the stress exponents of continuum materials in "
                             "CellMaterials, not stress_exponent.")

    def __repr__(self) -> str:
        return (f"Scene({self.name!r}, points={len(self.points)}, bonds={len(self.bonds)}, "
                f"regime={self.regime!r}, {self.boundary})")

    # -- the model -------------------------------------------------------------------------
    @property
    def n_points(self) -> int:
        """The number of points n (the model has 2n dofs)."""
        return len(self.points)

    @cached_property
    def graph(self) -> BondGraph:
        """The bonds' geometry and sparsity layout, from which every bond matrix is built."""
        return BondGraph(self.points, self.bonds)

    @cached_property
    def in_range_pairs(self) -> np.ndarray:
        """All pairs within range before the reduction (seed Figure 1A)."""
        return in_range_pairs(self.points, self.radius)

    @cached_property
    def bond_stiffness(self) -> np.ndarray:
        """The spring constant of each bond, (m,), by material pair (A–B in series)."""
        return pair_constants(self.labels, self.bonds, *self.stiffness_constants)

    @cached_property
    def bond_viscosity(self) -> np.ndarray:
        """Dashpot constant per bond: from the continuum materials when there are some, else by
        material pair, the axial bonds' divided by the stress exponent."""
        if self.materials is not None:
            return self.materials.dashpots(self.points, self.bonds)
        mu = pair_constants(self.labels, self.bonds, *self.viscosity_constants)
        if self.stress_exponent == (1.0, 1.0):
            return mu
        (mu_a, mu_b), (n_a, n_b) = self.viscosity_constants, self.stress_exponent
        normal = pair_constants(self.labels, self.bonds, mu_a / n_a, mu_b / n_b)
        return np.where(axial_bonds(self.points, self.bonds), normal, mu)

    @cached_property
    def bond_forces(self) -> np.ndarray:
        """Axial pre-stress force per bond (tension > 0): N = k·L·tᵀεt + μ·L·tᵀε̇t."""
        if (self.strain is None and self.strain_rate is None) or self.continuum_prestress:
            return np.zeros(len(self.bonds))
        # the graph stores bonds in the scene's (lexicographic) order: g.order is None
        return bond_forces(
            self.graph, strain=self.strain, strain_rate=self.strain_rate,
            stiffness=self.bond_stiffness if self.strain is not None else None,
            viscosity=self.bond_viscosity if self.strain_rate is not None else None)

    @cached_property
    def masses(self) -> np.ndarray:
        """The mass of each point, (n,): its material's density × a³.

        a is the mean nearest-neighbour distance.
        """
        return point_masses(self.points, self.labels, self.density)

    # -- matrices, each built on first use ------------------------------------------------
    @cached_property
    def adjacency(self) -> sp.csr_matrix:
        """The seed's adjacency matrix (2n × 2n, sparse).

        O_ij off the diagonal, Σ O on the diagonal blocks.
        """
        return self.graph.adjacency()

    @cached_property
    def elastic_stiffness(self) -> sp.csr_matrix:
        """The elastic stiffness K_e = Σ k_ij·[[O, −O], [−O, O]] (2n × 2n, sparse)."""
        return self.graph.stiffness(self.bond_stiffness)

    @property
    def continuum_prestress(self) -> bool:
        """The pre-stress is the continuum materials' base stress (not the bonds' forces)."""
        return self.materials is not None and self.materials.stress is not None

    @cached_property
    def prestress(self):
        """D (2n × 2n, not symmetric): the force C·v = D·u of the continuum base stress on the
        perturbed geometry (meicp.assembly.prestress_matrix); None without one."""
        return self.materials.prestress(self.points) if self.continuum_prestress else None

    @cached_property
    def geometric_stiffness(self) -> sp.csr_matrix:
        """The pre-stress's stiffness: the bonds' geometric stiffness Σ (N/L)·[[P, −P], [−P, P]],
        or, for a continuum base stress, −D − ε̇_yy·C_v (the kinematic term: a layer-normal
        amplitude carried by the base flow grows at ε̇_yy, so λ is its d ln A/dt)."""
        if self.materials is not None and self.continuum_prestress:
            return (-(self.prestress + self.materials.kinematic_rate * self.viscosity)).tocsr()
        return self.graph.geometric(self.bond_forces)

    @cached_property
    def stiffness(self) -> sp.csr_matrix:
        """Total stiffness: elastic plus geometric (of the pre-stress), when there is one."""
        if not (self.continuum_prestress or np.any(self.bond_forces)):
            return self.elastic_stiffness
        return self.elastic_stiffness + self.geometric_stiffness

    @cached_property
    def mass(self) -> sp.csr_array:
        """The lumped mass matrix M (2n × 2n, sparse diagonal): each point's mass on its dofs."""
        return mass_matrix(self.masses)

    @cached_property
    def viscosity(self) -> sp.csr_matrix:
        """The dashpots' matrix, plus the continuum materials' area-rate term."""
        C = self.graph.viscosity(self.bond_viscosity)
        if self.materials is not None and self.materials.area_rate > 0:
            C = (C + self.materials.bulk_matrix(self.points)).tocsr()
        return C

    # -- the canonical problem --------------------------------------------------------------
    def problem(self, regime: str | Regime | None = None) -> MEiCP:
        """The canonical MEiCP of the scene's regime (or of ``regime``), fixed dofs eliminated.

        Parameters
        ----------
        regime : {"elastic", "viscous", "visco-elastic"} or Regime, optional
            The scene's own when None.

        Returns
        -------
        MEiCP
            A = −K on the kept dofs and B the regime's (mass or viscosity), with the rigid-body
            modes as its near-null space; in the visco-elastic regime the 2n linearization,
            which knows its quadratic form. Made once per regime, then the same object.

        Raises
        ------
        InputError
            An unknown regime.
        """
        r = regime_of(regime or self.regime)
        key = f"_problem_{r.name}"
        if key not in self.__dict__:
            # the rigid-body modes: a hint for AMG on the problems of K's own size
            near = None if r.quadratic else rigid_body_modes(self.points, self.boundary.kept,
                                                             self.boundary.sign)
            self.__dict__[key] = canonical_problem(
                r, self.boundary, self.stiffness, mass=self.mass if r.inertia else None,
                viscosity=self.viscosity if r.viscosity else None, name=f"{self.name} ({r})",
                near_null_space=near)
        return self.__dict__[key]

    def quadratic_problem(self) -> QuadraticMEiCP:
        """The visco-elastic problem in its direct quadratic form (λ²M + λC + K)v = w.

        Its 2n linearization is ``problem("visco-elastic")``; both are judged by the same
        residual.

        Returns
        -------
        QuadraticMEiCP
            QuadraticMEiCP(M_r, C_r, K_r, free), fixed dofs eliminated and reduced like
            ``problem()``. Made once, then the same object.
        """
        if "_quadratic" not in self.__dict__:
            self.__dict__["_quadratic"] = quadratic_problem(
                self.boundary, self.stiffness, self.mass, self.viscosity,
                name=f"{self.name} (visco-elastic, quadratic)")
        return self.__dict__["_quadratic"]

    def expand(self, x: ArrayLike | Solution) -> np.ndarray:
        """A solution vector of ``problem()`` mapped back to all 2n dofs (zeros at fixed dofs).

        Parameters
        ----------
        x : array_like or Solution
            A vector over the kept dofs, or z = (v, λv) of the 2n visco-elastic form (its
            displacement part v is taken), or a Solution (its ``x``).

        Returns
        -------
        ndarray
            u over all 2n dofs in the seed's order (u1x, u1y, u2x, ...), the contact signs
            undone.

        Examples
        --------
        >>> import meicp
        >>> scene = meicp.scenes.build("two-layer", shortening=0.3)
        >>> scene.expand(meicp.solve(scene.problem())).shape
        (144,)
        """
        x = np.asarray(x.x if isinstance(x, Solution) else x, dtype=np.float64).ravel()
        nk = self.boundary.n_kept
        if x.size == 2 * nk:
            x = x[:nk]
        return self.boundary.expand(x)

    def growth_rate(self, solution: Solution | float,
                    regime: str | Regime | None = None) -> float:
        """The physical growth rate of a solution's eigenvalue in the scene's regime.

        Parameters
        ----------
        solution : Solution or float
            A solution of ``problem(regime)``, or its eigenvalue.
        regime : {"elastic", "viscous", "visco-elastic"} or Regime, optional
            The scene's own when None.

        Returns
        -------
        float
            √μ in the elastic regime (its eigenvalue is μ = λ²), λ otherwise; NaN where there is
            no growth (μ < 0 or λ < 0).

        Examples
        --------
        >>> import meicp
        >>> scene = meicp.scenes.build("two-layer", shortening=0.3)   # elastic: μ = λ²
        >>> scene.growth_rate(2.25), scene.growth_rate(-1.0)
        (1.5, nan)
        """
        lam = solution.lam if isinstance(solution, Solution) else float(solution)
        return regime_of(regime or self.regime).growth_rate(lam)

    def stability(self, regime: str | Regime | None = None, *, time_limit: float | None = None,
                  tol: float = 1e-10, **options: Any) -> Stability:
        """Stable, unstable or undecided in the scene's regime, with the bound or mode proving it.

        ``meicp.stability`` of ``problem(regime)``. The mode of a visco-elastic verdict is
        z = (v, λv): ``expand`` maps it back.

        Parameters
        ----------
        regime : {"elastic", "viscous", "visco-elastic"} or Regime, optional
            The scene's own when None.
        time_limit : float, optional
            Seconds for the search (a verdict then undecided says so); None: no limit.
        tol : float, optional
            The residual a growth mode must reach.
        **options
            Passed to ``meicp.stability``: found, starts, seed, dnn, branch, max_nodes,
            blas_threads.

        Returns
        -------
        Stability
            The verdict ("stable", "unstable" or "undecided"), the largest λ found, the proven
            bound and the proof.

        Raises
        ------
        InputError
            An unknown regime, a time_limit that is not positive, or an option
            ``meicp.stability`` does not take.

        Examples
        --------
        >>> import meicp
        >>> verdict = meicp.scenes.build("two-layer", shortening=0.3).stability()
        >>> verdict.verdict, verdict.by
        ('unstable', 'growth mode')
        """
        takes = inspect.signature(stability).parameters
        unknown = sorted(set(options) - set(takes))
        if unknown:
            raise InputError(f"Scene.stability has no option {', '.join(unknown)}: it takes "
                             f"{', '.join(p for p in takes if p != 'problem')}.")
        return stability(self.problem(regime), time_limit=time_limit, tol=tol, **options)

    def interface_bonds(self) -> np.ndarray:
        """Which bonds join material A to material B.

        Returns
        -------
        ndarray of bool
            (m,), one entry per row of ``bonds``.
        """
        return self.labels[self.bonds[:, 0]] != self.labels[self.bonds[:, 1]]


