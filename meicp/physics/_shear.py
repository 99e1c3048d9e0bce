"""Folding and boudinage in the same direction: a layer in a matrix under simple shear.

Simple shear v = (γ̇·y', 0) along the shear plane x'. A layer at the angle θ to it (counter-
clockwise) feels, in its own frame, the layer-parallel stretching ε̇_∥ = (γ̇/2)·sin 2θ (shortening
for 90° < θ < 180°, extension for 0° < θ < 90°) and the layer-parallel shear
D_xy = (γ̇/2)·cos 2θ. The base flow of an infinite layer is piecewise uniform: ε̇_∥ is common to
layer and matrix, σ_xy is continuous, so a power-law layer (stress exponent n, effective
viscosity R₀·η_M at the matrix's strain-rate invariant γ̇/2) shears less and its effective
contrast R(θ) = R₀·(I_L/I₀)^{1/n − 1} rises with the layer's own invariant I_L falling
(:func:`shear_base_flow`). The instability is then that of layer-parallel shortening or
extension at the rate |ε̇_∥| with the contrast R(θ) (:func:`shear_point`, on the lattice:
meicp.physics.layer_growth_rate): σ_xy does not jump, so the layer-parallel shear does not
enter the interface conditions.

What this leaves out (the kinematic approximation; the increments of :func:`shear_sequence` are
fresh analyses of a flat layer at its current orientation and thickness, not a re-linearisation
of the lattice at its deformed configuration):

- the tilt of the layer's tangent anisotropy: a power-law layer's principal axes of flow are
  turned from the layer by φ = ½·atan(D_xy,L/ε̇_∥) (reported as ``tilt``), but the lattice's
  orientation-dependent bonds hold its tangent in the layer's axes (exact at θ = 45° and 135°,
  where the layer does not shear);
- the advection of a perturbation by the layer-parallel shear (the jump of ∂u/∂y across the
  interfaces moves crests along the layer, a change of phase, not of growth, to first order);
- the finite amplitude of the folds grown before the layer turns into the extension field, and
  the layer's own (contrast-dependent) thinning: its thickness follows the homogeneous stretch.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .._errors import InputError
from ..scenes import Scene, build
from ._layer import LayerGrowth, lattice_dominant_wavelength
from ._modes import BOUDINAGE, FOLDING, STABLE, ModeShape, classify_mode
from ._theory import EXTENSION, SHORTENING, dominant_wavelength


@dataclass(frozen=True)
class ShearBase:
    """The base flow of a layer at ``angle`` (degrees from the shear plane), in units of γ̇:
    its layer-parallel ``stretching`` ε̇_∥/γ̇ (< 0: shortening), the matrix's and the layer's
    layer-parallel shear D_xy/γ̇, the effective ``viscosity_contrast`` R(θ) and the ``tilt`` of
    the layer's principal axes of flow from the layer (degrees)."""
    angle: float
    stretching: float
    matrix_shear: float
    layer_shear: float
    viscosity_contrast: float
    tilt: float

    @property
    def loading(self) -> str:
        return SHORTENING if self.stretching < 0 else EXTENSION


def shear_base_flow(angle: float, viscosity_contrast: float,
                    stress_exponent: float = 1.0) -> ShearBase:
    """The piecewise-uniform base flow of a layer at ``angle`` (degrees) in simple shear.

    Parameters
    ----------
    angle : float
        θ from the shear plane, counterclockwise, in (0, 180).
    viscosity_contrast : float
        R₀: the layer's effective viscosity over the (Newtonian) matrix's at the matrix's
        strain-rate invariant γ̇/2.
    stress_exponent : float
        The layer's n.

    Returns
    -------
    ShearBase
    """
    if not 0.0 < float(angle) < 180.0:
        raise InputError(f"angle must lie in (0, 180) degrees from the shear plane, got {angle!r}.")
    R0, n = float(viscosity_contrast), float(stress_exponent)
    if not (np.isfinite(R0) and R0 > 1):
        raise InputError(f"viscosity_contrast must be > 1 (a competent layer), got {R0!r}.")
    if not (np.isfinite(n) and n >= 1):
        raise InputError(f"stress_exponent must be >= 1, got {n!r}.")
    t = math.radians(float(angle))
    e, m = 0.5 * math.sin(2 * t), 0.5 * math.cos(2 * t)
    p = 1.0 / n - 1.0

    def residual(s):            # σ_xy continuous: R₀·(I_L/I₀)^p·s = m, I₀ = ½
        return R0 * (math.hypot(e, s) / 0.5) ** p * s - abs(m)
    s = 0.0 if abs(m) < 1e-15 else brentq(residual, 0.0, abs(m), xtol=1e-15, rtol=1e-13)
    s = math.copysign(s, m)
    inv = math.hypot(e, s)
    R = R0 * (inv / 0.5) ** p if inv > 0 else math.inf
    tilt = 0.5 * math.degrees(math.atan2(s, abs(e))) if inv > 0 else 45.0
    return ShearBase(float(angle), e, m, s, R, tilt)


@dataclass(frozen=True)
class ShearPoint:
    """A layer at one orientation: its base flow, the verdict (``stable``, ``folding`` or
    ``boudinage``: the kind of the fastest mode, meicp.physics.classify_mode, when it grows),
    that mode's d ln A/dt in units of γ̇ (``rate``), its λ/h, both modes' rates at that λ/h,
    the lattice's growth and the mode's shape (None when the layer does not stretch)."""
    base: ShearBase
    stress_exponent: float
    verdict: str
    rate: float
    wavelength_over_thickness: float
    fold_rate: float
    neck_rate: float
    growth: LayerGrowth | None
    shape: ModeShape | None


def strip_mode_scene(growth: LayerGrowth, *, rows_matrix: int | None = None) -> tuple[Scene,
                                                                                         np.ndarray]:
    """A fold cell of half the growth's wavelength (rounded to whole spacings) holding its
    strip mode, u_x = −a·sin kx, u_y = b·cos kx, as the reduced vector of the cell's problem:
    the lattice mode drawn and classified on a 2D lattice."""
    r = growth.rows_across_layer
    lam = growth.wavelength_over_thickness * r
    width = max(4, 2 * int(round(lam / 2)))
    m = int(rows_matrix if rows_matrix is not None else r)
    scene = build("fold-cell", model="continuum", wavelength=width, rows_layer=r, rows_matrix=m,
                  loading=growth.loading)
    centre = float(scene.points[scene.labels == 0, 1].mean())
    # rows by twice their height above the centre (half spacings when rows_layer is odd)
    lookup = {int(o): ab for o, ab in zip(np.rint(2 * growth.heights * r), growth.mode)}
    k = 2.0 * math.pi / lam
    x, y = scene.points[:, 0], scene.points[:, 1]
    ab = np.array([lookup.get(int(round(2 * (v - centre))), (0.0, 0.0)) for v in y])
    u = np.column_stack([-ab[:, 0] * np.sin(k * x), ab[:, 1] * np.cos(k * x)]).ravel()
    kept = scene.boundary.kept
    return scene, scene.boundary.sign * u[kept]


def shear_point(angle: float, stress_exponent: float, *, viscosity_contrast: float = 100.0,
                rows_across_layer: int = 8, matrix_depth: float = 1.5) -> ShearPoint:
    """The verdict and the fastest mode of a layer at ``angle`` in simple shear, on the lattice.

    The fastest wavelength of the mode the stretching drives (the fold in the shortening field,
    the neck in the extension field) by meicp.physics.lattice_dominant_wavelength at the
    effective contrast R(θ); the verdict is the kind of the faster of the two modes there
    (classify_mode of the lattice mode) when its d ln A/dt > 0, else "stable".
    """
    base = shear_base_flow(angle, viscosity_contrast, stress_exponent)
    n = float(stress_exponent)
    if abs(base.stretching) < 1e-12:
        return ShearPoint(base, n, STABLE, 0.0, math.nan, 0.0, 0.0, None, None)
    loading = base.loading
    guess = dominant_wavelength(base.viscosity_contrast, loading=loading,
                                layer_exponent=n).wavelength_over_thickness
    dom = lattice_dominant_wavelength(base.viscosity_contrast, loading=loading, guess=guess,
                                      layer_exponent=n, rows_across_layer=rows_across_layer,
                                      matrix_depth=matrix_depth, xtol=1e-3)
    g = dom.growth
    scale = abs(base.stretching)
    fold, neck = g.fold * scale, g.pinch * scale
    driven = fold if loading == SHORTENING else neck
    scene, x = strip_mode_scene(g)
    shape = classify_mode(scene, x)
    verdict = shape.kind if driven > 0 else STABLE
    if verdict not in (FOLDING, BOUDINAGE, STABLE):
        verdict = "other"
    return ShearPoint(base, n, verdict, float(driven), dom.wavelength_over_thickness,
                      float(fold), float(neck), g, shape)


def shear_phase_diagram(angles, exponents, **kw) -> list[ShearPoint]:
    """:func:`shear_point` over a grid of angles (degrees) and layer stress exponents."""
    return [shear_point(float(a), float(n), **kw) for n in exponents for a in angles]


@dataclass(frozen=True)
class ShearStep:
    """One increment of a layer followed through simple shear: the shear strain γ, the layer's
    current orientation (degrees) and thickness (units of the initial one) and its analysis."""
    shear_strain: float
    angle: float
    thickness: float
    point: ShearPoint


def layer_orientation(angle0: float, shear_strain) -> np.ndarray:
    """The angle (degrees, in (0, 180)) of a material line at ``angle0`` after the simple shear
    γ: cot θ = cot θ₀ + γ."""
    t0 = math.radians(float(angle0))
    g = np.asarray(shear_strain, dtype=np.float64)
    return np.degrees(np.arctan2(1.0, 1.0 / math.tan(t0) + g)) % 180.0


def layer_stretch(angle0: float, shear_strain) -> np.ndarray:
    """The stretch of a material line at ``angle0`` after the simple shear γ (the layer's
    thickness is its inverse: area is kept)."""
    t0 = math.radians(float(angle0))
    g = np.asarray(shear_strain, dtype=np.float64)
    return np.hypot(math.cos(t0) + g * math.sin(t0), math.sin(t0))


def shear_sequence(angle0: float, shear_strains, stress_exponent: float,
                   **kw) -> list[ShearStep]:
    """Follow one layer through simple shear: at each γ its orientation cot θ = cot θ₀ + γ and
    thickness h₀/stretch, analysed by :func:`shear_point` (the kinematic approximation of the
    module docstring)."""
    if not 90.0 < float(angle0) < 180.0:
        raise InputError(f"angle0 must lie in the shortening field (90°, 180°) for the layer to "
                         f"fold first, got {angle0!r}.")
    out = []
    for g in np.asarray(shear_strains, dtype=np.float64):
        angle = float(layer_orientation(angle0, g))
        out.append(ShearStep(float(g), angle, float(1.0 / layer_stretch(angle0, g)),
                             shear_point(angle, stress_exponent, **kw)))
    return out


@dataclass(frozen=True)
class Amplitudes:
    """Two material perturbations of the followed layer, a fold and a neck, carried through the
    shear: their λ/h at each step (λ stretches with the layer, h thins), their d ln A/dt in units
    of γ̇ (the lattice's fold mode for the fold, its pinch mode for the neck) and ln(A/A₀)
    integrated over γ (trapezoids)."""
    shear_strain: np.ndarray
    fold_wavelength: np.ndarray
    neck_wavelength: np.ndarray
    fold_rate: np.ndarray
    neck_rate: np.ndarray
    fold_log_amplitude: np.ndarray
    neck_log_amplitude: np.ndarray


def track_amplitudes(steps: list[ShearStep], angle0: float, fold_wavelength0: float,
                     neck_wavelength0: float, *, viscosity_contrast: float = 100.0,
                     rows_across_layer: int = 8, matrix_depth: float = 1.5) -> Amplitudes:
    """The growth of a fold of initial λ₀/h₀ = ``fold_wavelength0`` and of a neck of initial
    ``neck_wavelength0`` through the steps of :func:`shear_sequence`: at each step both are
    analysed on the lattice at their current λ/h = (λ₀/h₀)·stretch² and the current contrast and
    stretching."""
    from ._layer import layer_growth_rate
    g = np.array([s.shear_strain for s in steps])
    stretch = layer_stretch(angle0, g)
    fw, nw = fold_wavelength0 * stretch ** 2, neck_wavelength0 * stretch ** 2
    fr, nr = np.zeros(g.size), np.zeros(g.size)
    for i, step in enumerate(steps):
        base = step.point.base
        if abs(base.stretching) < 1e-12:
            continue
        scale = abs(base.stretching)
        for out, w, which in ((fr, fw[i], "fold"), (nr, nw[i], "pinch")):
            g_i = layer_growth_rate(w, base.viscosity_contrast, loading=base.loading,
                                    layer_exponent=step.point.stress_exponent,
                                    rows_across_layer=rows_across_layer,
                                    matrix_depth=matrix_depth)
            out[i] = getattr(g_i, which) * scale

    def integral(rate):
        out = np.zeros_like(rate)
        out[1:] = np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(g))
        return out
    return Amplitudes(g, fw, nw, fr, nr, integral(fr), integral(nr))
