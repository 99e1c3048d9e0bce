"""Visco-elastic physics on the point model: stability, mode shapes and Biot's folding.

    meicp.physics.critical_shortening("layer-in-matrix")      # bisection on the sign of λ
    meicp.physics.critical_shortening_eicp("layer-in-matrix") # 1/θ of the buckling EiCP
    meicp.physics.classify_mode(scene, solution.x)            # folding or boudinage
    meicp.physics.fold_growth_curve(range(10, 60, 2))         # the lattice's Biot curve

One module per concern: :mod:`._threshold` (largest growth, critical loading, buckling EiCP),
:mod:`._modes` (mode classification), :mod:`._biot` (the viscous limit against Biot's theory).
The loads (far-field strains and the bond forces of the pre-stress) sit below the scenes, in
meicp.assembly.
"""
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
    "GrowthCurve", "biot_dominant_wavelength",
    "biot_growth_rate", "fold_growth_curve", "fold_growth_rate", "BOUDINAGE", "FOLDING", "OTHER",
    "STABLE", "ModeShape", "classify_mode", "CriticalLoad", "buckling_mode", "critical_shortening",
    "critical_shortening_eicp", "held_contact_start", "largest_growth",
]
