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

Over 400 lines: one concern, a layer in simple shear: its base flow, one orientation, the phase
diagram and the layer followed through γ build on one another; about a third of the lines are
the numpydoc sections of the public names and their records.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from .._errors import InputError
from ..scenes import Scene, build
from ._layer import LayerGrowth, lattice_dominant_wavelength
from ._modes import BOUDINAGE, FOLDING, STABLE, ModeShape, classify_mode
from ._theory import EXTENSION, SHORTENING, dominant_wavelength


@dataclass(frozen=True)
class ShearBase:
    """The base flow of a layer at ``angle`` in simple shear, in units of γ̇.

    Made by :func:`shear_base_flow`.

    Attributes
    ----------
    angle : float
        θ, degrees from the shear plane, counterclockwise.
    stretching : float
        The layer-parallel stretching ε̇_∥/γ̇ (< 0: shortening).
    matrix_shear, layer_shear : float
        The matrix's and the layer's layer-parallel shear D_xy/γ̇.
    viscosity_contrast : float
        The effective contrast R(θ) (inf when the layer does not deform).
    tilt : float
        The tilt of the layer's principal axes of flow from the layer, degrees.
    """
    angle: float
    stretching: float
    matrix_shear: float
    layer_shear: float
    viscosity_contrast: float
    tilt: float

    @property
    def loading(self) -> str:
        """"shortening" when the layer-parallel stretching is negative, else "extension"."""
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
        The layer's stretching, shears, effective contrast and tilt.

    Raises
    ------
    InputError
        An angle outside (0, 180), a contrast not above 1, an exponent below 1.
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
    """A layer at one orientation in simple shear: its base flow, verdict and fastest mode.

    Made by :func:`shear_point`.

    Attributes
    ----------
    base : ShearBase
        The base flow.
    stress_exponent : float
        The layer's n.
    verdict : str
        "stable", "folding", "boudinage" (the kind of the fastest mode,
        meicp.physics.classify_mode, when it grows) or "other".
    rate : float
        The driven mode's d ln A/dt, in units of γ̇.
    wavelength_over_thickness : float
        Its λ/h (nan when the layer does not stretch).
    fold_rate, neck_rate : float
        Both modes' d ln A/dt at that λ/h, in units of γ̇.
    growth : LayerGrowth or None
        The lattice's growth there (None when the layer does not stretch).
    shape : ModeShape or None
        The driven mode's shape (None when the layer does not stretch).
    """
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
    """A fold cell of half the growth's wavelength holding its strip mode.

    The width is rounded to whole spacings; the strip mode u_x = −a·sin kx, u_y = b·cos kx
    becomes the reduced vector of the cell's problem: the lattice mode drawn and classified on
    a 2D lattice.

    Parameters
    ----------
    growth : LayerGrowth
        A growth from meicp.physics.layer_growth_rate, with its mode.
    rows_matrix : int, optional
        The cell's matrix rows per side (default: the layer's rows).

    Returns
    -------
    scene : meicp.scenes.Scene
        The "fold-cell" scene (model "continuum").
    x : ndarray
        The mode on the scene's kept dofs, (n,).
    """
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

    Parameters
    ----------
    angle : float
        θ from the shear plane, degrees, in (0, 180).
    stress_exponent : float
        The layer's n (≥ 1).
    viscosity_contrast : float, optional
        R₀ at the matrix's strain-rate invariant (default 100).
    rows_across_layer : int, optional
        Lattice spacings across the layer.
    matrix_depth : float, optional
        The matrix on each side, in wavelengths.

    Returns
    -------
    ShearPoint
        The verdict, rates, wavelength and mode.

    Raises
    ------
    InputError
        A bad angle, contrast or exponent (:func:`shear_base_flow`).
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


def shear_phase_diagram(angles: Iterable[float], exponents: Iterable[float],
                        **kw: Any) -> list[ShearPoint]:
    """:func:`shear_point` over a grid of angles (degrees) and layer stress exponents.

    Parameters
    ----------
    angles : iterable of float
        θ from the shear plane, degrees, each in (0, 180).
    exponents : iterable of float
        The layer's stress exponents n.
    **kw
        The keyword arguments of :func:`shear_point`.

    Returns
    -------
    list of ShearPoint
        One per (n, θ), the angles varying fastest.
    """
    return [shear_point(float(a), float(n), **kw) for n in exponents for a in angles]


@dataclass(frozen=True)
class ShearStep:
    """One increment of a layer followed through simple shear, with its analysis.

    Made by :func:`shear_sequence`.

    Attributes
    ----------
    shear_strain : float
        γ.
    angle : float
        The layer's current orientation, degrees from the shear plane.
    thickness : float
        Its current thickness, in units of the initial one.
    point : ShearPoint
        Its analysis at that orientation.
    """
    shear_strain: float
    angle: float
    thickness: float
    point: ShearPoint


def layer_orientation(angle0: float, shear_strain: ArrayLike) -> np.ndarray:
    """The angle of a material line at ``angle0`` after the simple shear γ: cot θ = cot θ₀ + γ.

    Parameters
    ----------
    angle0 : float
        The line's initial angle θ₀ from the shear plane, degrees.
    shear_strain : float or array_like
        γ.

    Returns
    -------
    ndarray
        θ in degrees, in (0, 180); the shape of ``shear_strain`` (a numpy scalar for a
        scalar γ).
    """
    t0 = math.radians(float(angle0))
    g = np.asarray(shear_strain, dtype=np.float64)
    return np.degrees(np.arctan2(1.0, 1.0 / math.tan(t0) + g)) % 180.0


def layer_stretch(angle0: float, shear_strain: ArrayLike) -> np.ndarray:
    """The stretch of a material line at ``angle0`` after the simple shear γ.

    The layer's thickness is its inverse (simple shear keeps area).

    Parameters
    ----------
    angle0 : float
        The line's initial angle θ₀ from the shear plane, degrees.
    shear_strain : float or array_like
        γ.

    Returns
    -------
    ndarray
        The stretch (current length over initial), the shape of ``shear_strain`` (a numpy
        scalar for a scalar γ).
    """
    t0 = math.radians(float(angle0))
    g = np.asarray(shear_strain, dtype=np.float64)
    return np.hypot(math.cos(t0) + g * math.sin(t0), math.sin(t0))


def shear_sequence(angle0: float, shear_strains: ArrayLike, stress_exponent: float,
                   **kw: Any) -> list[ShearStep]:
    """Follow one layer through simple shear, analysing it at each γ.

    At each γ its orientation cot θ = cot θ₀ + γ and thickness h₀/stretch, analysed by
    :func:`shear_point` (the kinematic approximation of the module docstring).

    Parameters
    ----------
    angle0 : float
        The initial angle θ₀, degrees, in the shortening field (90, 180).
    shear_strains : array_like
        The γ of the steps, (s,).
    stress_exponent : float
        The layer's n.
    **kw
        The keyword arguments of :func:`shear_point`.

    Returns
    -------
    list of ShearStep
        One per γ.

    Raises
    ------
    InputError
        ``angle0`` outside (90, 180).
    """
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
    """Two material perturbations of the followed layer, a fold and a neck, through the shear.

    λ stretches with the layer and h thins; the rates are the lattice's fold mode for the fold,
    its pinch mode for the neck. Made by :func:`track_amplitudes`; every array is (s,), one
    entry per step.

    Attributes
    ----------
    shear_strain : ndarray
        γ of each step.
    fold_wavelength, neck_wavelength : ndarray
        Their current λ/h.
    fold_rate, neck_rate : ndarray
        Their d ln A/dt, in units of γ̇ (0 where the layer does not stretch).
    fold_log_amplitude, neck_log_amplitude : ndarray
        ln(A/A₀) integrated over γ (trapezoids).
    """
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
    """The growth of a fold and of a neck through the steps of :func:`shear_sequence`.

    At each step both are analysed on the lattice at their current λ/h = (λ₀/h₀)·stretch² and
    the current contrast and stretching.

    Parameters
    ----------
    steps : list of ShearStep
        The steps of :func:`shear_sequence`.
    angle0 : float
        The layer's initial angle θ₀, degrees (as given to :func:`shear_sequence`).
    fold_wavelength0, neck_wavelength0 : float
        The fold's and the neck's initial λ₀/h₀.
    viscosity_contrast : float, optional
        Not used: each step's analysis carries its own effective contrast R(θ).
    rows_across_layer : int, optional
        Lattice spacings across the layer.
    matrix_depth : float, optional
        The matrix on each side, in wavelengths.

    Returns
    -------
    Amplitudes
        Wavelengths, rates and log amplitudes per step.
    """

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
