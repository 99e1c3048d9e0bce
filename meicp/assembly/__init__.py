"""Assembly: the point model, its loads, the bond graph, the boundary, the regimes and the
2n × 2n matrices; continuum materials on a square lattice's cells (bond viscosities from η and n,
the area-rate term, the pre-stress of a viscous base flow) and the Bloch reduction of an
x-periodic lattice. Assembly never solves."""
from ._bloch import bloch_strip, bloch_symbol
from ._bonding import bonds, degrees, in_range_pairs
from ._boundary import Boundary, canonical_problem, dof, quadratic_problem
from ._loading import (
    bond_forces,
    bond_forces_from_strain,
    extension_strain,
    far_field_strain,
    pure_shear,
    shortening_strain,
    simple_shear_strain,
)
from ._matrices import (
    BondGraph,
    adjacency_matrix,
    geometric_stiffness,
    mass_matrix,
    pair_constants,
    stiffness_matrix,
    viscosity_matrix,
)
from ._points import (
    MATERIAL_A,
    MATERIAL_B,
    jittered_lattice,
    lattice,
    layer_in_matrix,
    mean_spacing,
    point_masses,
    random_points,
    two_layers,
)
from ._regimes import ELASTIC, REGIMES, VISCO_ELASTIC, VISCOUS, Regime, regime
from ._rheology import (
    AREA_RATE,
    CellMaterials,
    area_rate_matrix,
    axial_bonds,
    bond_viscosities,
    cell_gradients,
    lattice_cells,
    prestress_matrix,
)

__all__ = [
    "bonds", "degrees", "in_range_pairs",
    "Boundary", "canonical_problem", "dof", "quadratic_problem",
    "bond_forces", "bond_forces_from_strain", "extension_strain", "far_field_strain",
    "pure_shear", "shortening_strain", "simple_shear_strain",
    "BondGraph", "adjacency_matrix", "geometric_stiffness", "mass_matrix", "pair_constants",
    "stiffness_matrix", "viscosity_matrix",
    "MATERIAL_A", "MATERIAL_B", "jittered_lattice", "lattice", "layer_in_matrix", "mean_spacing",
    "point_masses", "random_points", "two_layers",
    "ELASTIC", "REGIMES", "VISCO_ELASTIC", "VISCOUS", "Regime", "regime",
    "AREA_RATE", "CellMaterials", "area_rate_matrix", "axial_bonds", "bond_viscosities",
    "cell_gradients", "lattice_cells", "prestress_matrix", "bloch_strip", "bloch_symbol",
]
