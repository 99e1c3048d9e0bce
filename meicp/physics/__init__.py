"""Visco-elastic physics on the point model: stability, mode shapes and Biot's folding.

    meicp.physics.critical_shortening("layer-in-matrix")      # bisection on the sign of λ
    meicp.physics.critical_shortening_eicp("layer-in-matrix") # 1/θ of the buckling EiCP
    meicp.physics.classify_mode(scene, solution.x)            # folding or boudinage
    meicp.physics.fold_growth_curve(range(10, 60, 2))         # the lattice's Biot curve
    meicp.physics.growth_rate(16, 100)                        # Fletcher's thick plate: q
    meicp.physics.layer_growth_rate(16, 100)                  # the lattice's q, same layer

One module per concern: :mod:`._threshold` (largest growth, critical loading, buckling EiCP),
:mod:`._modes` (mode classification), :mod:`._biot` (the seed's lattice against Biot's theory),
:mod:`._theory` (the continuum theory of folding and necking: thin and thick plates, power-law
layers, bounded matrices), :mod:`._layer` (a layer of continuum materials on the lattice, its
growth rates and modes), :mod:`._calibration` (the lattice's effective viscosities and
moduli), :mod:`._shear` (a layer under simple shear: the (θ, n) phase diagram and a layer
followed as γ grows).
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
from ._calibration import LatticeProperties, lattice_properties
from ._layer import (
    ROWS_ACROSS_LAYER,
    LatticeDominant,
    LayerGrowth,
    LayerMode,
    converged_depth,
    lattice_dominant_wavelength,
    layer_growth_rate,
    layer_modes,
)
from ._modes import BOUDINAGE, FOLDING, OTHER, STABLE, ModeShape, classify_mode
from ._shear import (
    Amplitudes,
    ShearBase,
    ShearPoint,
    ShearStep,
    layer_orientation,
    layer_stretch,
    shear_base_flow,
    shear_phase_diagram,
    shear_point,
    shear_sequence,
    strip_mode_scene,
    track_amplitudes,
)
from ._theory import (
    EXTENSION,
    LOADINGS,
    SHORTENING,
    Dominant,
    ExactRates,
    biot_thin_plate,
    dominant_wavelength,
    exact_growth_rates,
    growth_rate,
    power_law_thick_plate,
    power_law_thin_plate,
    thick_plate,
)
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
    "LatticeProperties", "lattice_properties",
    "ROWS_ACROSS_LAYER", "LatticeDominant", "LayerGrowth", "LayerMode", "converged_depth",
    "lattice_dominant_wavelength", "layer_growth_rate", "layer_modes",
    "EXTENSION", "LOADINGS", "SHORTENING", "Dominant", "ExactRates", "biot_thin_plate",
    "dominant_wavelength", "exact_growth_rates", "growth_rate", "power_law_thick_plate",
    "power_law_thin_plate", "thick_plate",
    "Amplitudes", "ShearBase", "ShearPoint", "ShearStep", "layer_orientation", "layer_stretch",
    "shear_base_flow", "shear_phase_diagram", "shear_point", "shear_sequence",
    "strip_mode_scene", "track_amplitudes",
]
