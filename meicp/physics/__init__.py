"""Visco-elastic physics on the point model: stability, mode shapes and Biot's folding.

    meicp.physics.critical_shortening("layer-in-matrix")      # bisection on the sign of λ
    meicp.physics.critical_shortening_eicp("layer-in-matrix") # 1/θ of the buckling EiCP
    meicp.physics.classify_mode(scene, solution.x)            # folding or boudinage
    meicp.physics.fold_growth_curve(range(10, 60, 2))         # the lattice's Biot curve

One module per concern: :mod:`.stability` (largest growth, critical loading, buckling EiCP),
:mod:`.modes` (mode classification), :mod:`.biot` (the viscous limit against Biot's theory).
The loads (far-field strains and the bond forces of the pre-stress) sit below the scenes, in
meicp.assembly._loading, and are re-exported here.
"""
from ..assembly._loading import (
                                 LATTICE_NORMAL_RATIO,
                                 bond_forces,
                                 extension_strain,
                                 far_field_strain,
                                 shortening_strain,
                                 simple_shear_strain,
)
from ._biot import (
                                 GrowthCurve,
                                 biot_dominant_wavelength,
                                 biot_growth_rate,
                                 fold_growth_curve,
                                 fold_growth_rate,
)
from ._modes import BOUDINAGE, FOLDING, OTHER, STABLE, ModeShape, classify_mode
from ._threshold import (
                                 CriticalLoad,
                                 buckling_mode,
                                 critical_shortening,
                                 critical_shortening_eicp,
                                 held_contact_start,
                                 largest_growth,
)

__all__ = [
    "LATTICE_NORMAL_RATIO", "bond_forces", "extension_strain", "far_field_strain",
    "shortening_strain", "simple_shear_strain", "GrowthCurve", "biot_dominant_wavelength",
    "biot_growth_rate", "fold_growth_curve", "fold_growth_rate", "BOUDINAGE", "FOLDING", "OTHER",
    "STABLE", "ModeShape", "classify_mode", "CriticalLoad", "buckling_mode", "critical_shortening",
    "critical_shortening_eicp", "held_contact_start", "largest_growth",
]
