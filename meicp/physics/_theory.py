"""The continuum theory of a single viscous layer in a viscous matrix: folding and necking.

Convention (FOLDER: Adamuszek, Dabrowski & Schmid 2016, J. Struct. Geol. 84): a sinusoidal
perturbation of wavelength λ of a layer of thickness h grows as

    d ln A/dt = (1 + q)·ε̇   in layer-parallel shortening at the rate ε̇ > 0,
    d ln A/dt = −(1 + q)·ε̇  in layer-parallel extension,

where the 1 is the kinematic (passive) part and q the dynamic part; k = 2πh/λ and
R = η_layer/η_matrix, the effective viscosities of the base flow. A folding mode moves both
interfaces together, a necking (pinch-and-swell) mode moves them apart. The tangent viscosity
of a power-law fluid (stress exponent n) about its base flow is anisotropic: η/n for normal-stress
perturbations in the base flow's principal axes, η for shear (Smith 1977).

Two independent routes to the same numbers:

- closed forms, written here in their own notation: Biot's (1961) thin plate, Fletcher's (1977)
  thick plate (folding) and its necking counterpart (Johnson & Fletcher 1994), Fletcher's
  (1974) power-law thin plate, and the power-law thick plate of Fletcher (1974) and Smith
  (1977) for folding and necking, all with an unbounded matrix;
- :func:`exact_growth_rates`: the exact infinitesimal-amplitude solution assembled from the
  stream function of each region (velocities continuous at the interfaces, the shear traction
  jumping by [σ⁰_xx]·∂ζ/∂x, the normal traction continuous) for an unbounded matrix or
  free-slip walls at a distance H·h from the layer's centre (FOLDER's bounded case). It needs
  no special case at n = 1 (the double roots of the Newtonian stream function are the limit
  of the basis used, not a separate branch).

:func:`growth_rate` takes the closed form for an unbounded matrix and the exact solution for a
bounded one; :func:`dominant_wavelength` maximises the folding rate (or the necking growth).

Over 400 lines: one concern, the continuum theory the lattice is held to: the closed forms and
the exact stream-function solution, two routes to the same numbers, sit side by side; the
numpydoc sections of the public names are about a third of the length.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from .._errors import InputError

SHORTENING, EXTENSION = "shortening", "extension"
LOADINGS = (SHORTENING, EXTENSION)


def check_loading(loading: str) -> str:
    """The loading, checked: "shortening" or "extension".

    Parameters
    ----------
    loading : str
        The loading's name.

    Returns
    -------
    str
        ``loading`` itself.

    Raises
    ------
    InputError
        Any other loading.
    """
    if loading not in LOADINGS:
        raise InputError(f"loading must be 'shortening' or 'extension', got {loading!r}.")
    return loading


def _wavenumber(wavelength_over_thickness):
    w = np.asarray(wavelength_over_thickness, dtype=np.float64)
    if not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise InputError("wavelength_over_thickness must be positive and finite (λ/h).")
    return 2.0 * np.pi / w


def _positive(name: str, value: float, low: float = 0.0) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > low):
        raise InputError(f"{name} must be a finite number > {low:g}, got {value!r}.")
    return v


def _exponent(name: str, value: float) -> float:
    v = float(value)
    if not (np.isfinite(v) and v >= 1.0):
        raise InputError(f"{name} must be a stress exponent >= 1 (1: Newtonian), got {value!r}.")
    return v


# -- closed forms, unbounded matrix -------------------------------------------------------------
def biot_thin_plate(wavelength_over_thickness: ArrayLike,
                    viscosity_contrast: float) -> np.ndarray | float:
    """Biot's (1961) thin-plate folding rate q = 12kR/(Rk³ + 12), k = 2πh/λ (Newtonian).

    Parameters
    ----------
    wavelength_over_thickness : float or array
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.

    Returns
    -------
    float or ndarray
        The dynamic part q of d ln A/dt = (1 + q)·ε̇.
    """
    k = _wavenumber(wavelength_over_thickness)
    R = _positive("viscosity_contrast", viscosity_contrast)
    return 12.0 * k * R / (R * k ** 3 + 12.0)


def power_law_thin_plate(wavelength_over_thickness: ArrayLike, viscosity_contrast: float,
                         layer_exponent: float = 1.0,
                         matrix_exponent: float = 1.0) -> np.ndarray | float:
    """Fletcher's (1974) power-law thin-plate folding rate q = n_L / (k²/12 + n_L/(√n_M·R·k)).

    The layer bends with its normal viscosity η_L/n_L and the matrix resists with √(N_M·M_M)
    = η_M/√n_M; k = 2πh/λ. Biot's :func:`biot_thin_plate` at n_L = n_M = 1.

    Parameters
    ----------
    wavelength_over_thickness : float or array_like
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.
    layer_exponent, matrix_exponent : float, optional
        The stress exponents n_L, n_M (≥ 1; 1: Newtonian).

    Returns
    -------
    float or ndarray
        The dynamic part q of d ln A/dt = (1 + q)·ε̇, the shape of
        ``wavelength_over_thickness``.

    Raises
    ------
    InputError
        A wavelength or contrast that is not positive, an exponent below 1.
    """
    k = _wavenumber(wavelength_over_thickness)
    R = _positive("viscosity_contrast", viscosity_contrast)
    nl, nm = _exponent("layer_exponent", layer_exponent), _exponent("matrix_exponent",
                                                                     matrix_exponent)
    return nl / (k ** 2 / 12.0 + nl / (math.sqrt(nm) * R * k))


def thick_plate(wavelength_over_thickness: ArrayLike, viscosity_contrast: float,
                loading: str = SHORTENING) -> np.ndarray | float:
    """Newtonian thick plate in an unbounded matrix: folding (Fletcher 1977) or necking.

    Fletcher's (1977) folding rate and the necking rate of the same layer in extension
    (Johnson & Fletcher 1994), k = 2πh/λ,

        q = 4kR(R − 1) / ((R + 1)²·e^{k} ∓ ... )

    with D = (R + 1)²e^{k} − (R − 1)²e^{−k}: folding q = 4kR(R − 1)/(D − 2k(R² − 1)),
    necking q = −4kR(R − 1)/(D + 2k(R² − 1)) (q > −1: a Newtonian layer does not neck).

    Parameters
    ----------
    wavelength_over_thickness : float or array_like
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.
    loading : {"shortening", "extension"}, optional
        Folding in shortening (default), necking in extension.

    Returns
    -------
    float or ndarray
        FOLDER's q, the shape of ``wavelength_over_thickness``.

    Raises
    ------
    InputError
        An unknown loading, a wavelength or contrast that is not positive.
    """
    check_loading(loading)
    k = _wavenumber(wavelength_over_thickness)
    R = _positive("viscosity_contrast", viscosity_contrast)
    d = (R + 1.0) ** 2 * np.exp(k) - (R - 1.0) ** 2 * np.exp(-k)
    if loading == SHORTENING:
        return 4.0 * k * R * (R - 1.0) / (d - 2.0 * k * (R * R - 1.0))
    return -4.0 * k * R * (R - 1.0) / (d + 2.0 * k * (R * R - 1.0))


def power_law_thick_plate(wavelength_over_thickness: ArrayLike, viscosity_contrast: float,
                          layer_exponent: float, matrix_exponent: float = 1.0,
                          loading: str = SHORTENING) -> np.ndarray | float:
    """Power-law thick plate in an unbounded matrix (Fletcher 1974; Smith 1977).

    With k = 2πh/λ, α = 1/√n_L, β = √(1 − 1/n_L), Q = √(n_L/n_M)/R and

        X = √n_L/(2k·sinc(βk)) · ((1 + Q²)·2 sinh(αk) + 4Q·cosh(αk))     (sinc z = sin z / z),

    folding q = 2n_L(1 − 1/R)/(X − (1 − Q²)) and necking q = −2n_L(1 − 1/R)/((1 − Q²) + X).
    At n_L = n_M = 1 these are :func:`thick_plate`; the sinc form has no singularity at n_L = 1.
    Valid while βk < π (λ/h > 2β).

    Parameters
    ----------
    wavelength_over_thickness : float or array_like
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.
    layer_exponent : float
        The layer's stress exponent n_L (≥ 1).
    matrix_exponent : float, optional
        The matrix's stress exponent n_M (≥ 1; default 1).
    loading : {"shortening", "extension"}, optional
        Folding in shortening (default), necking in extension.

    Returns
    -------
    float or ndarray
        FOLDER's q, the shape of ``wavelength_over_thickness``.

    Raises
    ------
    InputError
        An unknown loading, a bad wavelength, contrast or exponent, or βk ≥ π.
    """
    check_loading(loading)
    k = _wavenumber(wavelength_over_thickness)
    R = _positive("viscosity_contrast", viscosity_contrast)
    nl, nm = _exponent("layer_exponent", layer_exponent), _exponent("matrix_exponent",
                                                                     matrix_exponent)
    a, b, Q = 1.0 / math.sqrt(nl), math.sqrt(1.0 - 1.0 / nl), math.sqrt(nl / nm) / R
    if np.any(b * k >= np.pi):
        raise InputError(f"the power-law thick plate needs λ/h > 2β = {2 * b:.3g} (βk < π).")
    x = (math.sqrt(nl) / (2.0 * k * np.sinc(b * k / np.pi))
         * ((1.0 + Q * Q) * 2.0 * np.sinh(a * k) + 4.0 * Q * np.cosh(a * k)))
    top = 2.0 * nl * (1.0 - 1.0 / R)
    if loading == SHORTENING:
        return top / (x - (1.0 - Q * Q))
    return -top / ((1.0 - Q * Q) + x)


# -- the exact solution, by the stream function of each region -----------------------------------
class _Region:
    """One viscous region: normal viscosity N = η/n, shear viscosity M = η; its stream function
    ψ = F(y)·sin kx with F a combination of e^{±αk(y−y₀)}·{cos βk(y−y₀), sin βk(y−y₀)/(βk)}."""

    def __init__(self, eta: float, n: float, k: float):
        self.M, self.N, self.k = eta, eta / n, k
        self.a, self.b2 = k / math.sqrt(n), k * k * (1.0 - 1.0 / n)

    def state(self, sign: int, which: int, z: float) -> np.ndarray:
        """(U, V, S, P) at offset z from the reference of the basis function
        e^{sign·αk·z}·g(z), g = cos βkz (which 0) or sin βkz/(βk) (which 1):
        u = U sin kx, v = V cos kx, σ_xy = S sin kx, σ_yy = P cos kx."""
        a = sign * self.a
        b = math.sqrt(self.b2)
        c = math.cos(b * z)
        s = math.sin(b * z) / b if b > 0 else z
        p, r = (1.0, 0.0) if which == 0 else (0.0, 1.0)
        derivs = [(p, r)]
        for _ in range(3):      # d/dz of e^{az}(p·c + r·s) is e^{az}((ap + r)·c + (ar − b²p)·s)
            p, r = a * p + r, a * r - self.b2 * p
            derivs.append((p, r))
        e = math.exp(a * z)
        F0, F1, F2, F3 = (e * (p * c + r * s) for p, r in derivs)
        k, M, N = self.k, self.M, self.N
        return np.array([F1, -k * F0, M * (F2 + k * k * F0),
                         M / k * (F3 + k * k * F1) - 4.0 * N * k * F1])


@dataclass(frozen=True)
class ExactRates:
    """The exact dynamic rates of a symmetric layer at one wavelength.

    ``matrix``: the 2×2 map from the interface amplitudes (top, bottom) to their dynamic
    velocities, in units of ε̇; ``fold`` and ``pinch`` its eigenvalues for the modes that move
    the interfaces together and apart. FOLDER's q is ``fold`` in shortening and ``-pinch`` in
    extension (:attr:`q`). Made by :func:`exact_growth_rates`.

    Attributes
    ----------
    matrix : ndarray
        The 2×2 map from the interface amplitudes (top, bottom) to their dynamic velocities,
        in units of ε̇.
    fold : float
        Its eigenvalue for the mode that moves the interfaces together.
    pinch : float
        Its eigenvalue for the mode that moves them apart.
    loading : str
        "shortening" or "extension".
    """
    matrix: np.ndarray
    fold: float
    pinch: float
    loading: str

    @property
    def q(self) -> float:
        """FOLDER's q of the mode the loading drives: ``fold`` in shortening, −``pinch`` in
        extension."""
        return self.fold if self.loading == SHORTENING else -self.pinch


def exact_growth_rates(wavelength_over_thickness: float, viscosity_contrast: float, *,
                       layer_exponent: float = 1.0, matrix_exponent: float = 1.0,
                       loading: str = SHORTENING,
                       matrix_depth: float | None = None) -> ExactRates:
    """The exact infinitesimal-amplitude rates of a layer of thickness 1 centred at y = 0.

    Parameters
    ----------
    wavelength_over_thickness : float
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix (effective viscosities of the base flow).
    layer_exponent, matrix_exponent : float
        Stress exponents (1: Newtonian); the tangent viscosity is η/n for normal stress, η for
        shear.
    loading : {"shortening", "extension"}
        The base flow's layer-parallel strain rate: σ⁰_xx − σ⁰_yy = ∓4η·ε̇ in each region.
    matrix_depth : float, optional
        H: free-slip walls (v = 0, σ_xy = 0) at y = ±H, in units of h (H > 1/2); None for an
        unbounded matrix.

    Returns
    -------
    ExactRates
        The 2×2 rate map and its fold and pinch rates.

    Raises
    ------
    InputError
        An unknown loading, a bad wavelength, contrast or exponent, or H ≤ 1/2.
    """
    check_loading(loading)
    k = float(_wavenumber(wavelength_over_thickness))
    R = _positive("viscosity_contrast", viscosity_contrast)
    nl, nm = _exponent("layer_exponent", layer_exponent), _exponent("matrix_exponent",
                                                                     matrix_exponent)
    if matrix_depth is not None:
        H = _positive("matrix_depth", matrix_depth, 0.5)
    sign = -1.0 if loading == SHORTENING else 1.0
    jump = sign * 4.0 * (1.0 - R)          # [σ⁰_xx] across the top interface (matrix − layer)
    layer, matrix = _Region(R, nl, k), _Region(1.0, nm, k)
    # unknown coefficients: layer (4: growing referenced at +1/2, decaying at −1/2), matrix
    # above and below (decaying away from the layer, plus, when bounded, the other pair
    # referenced at the wall)
    cols = []       # (region, y-reference, sign, which, where) per unknown
    for which in (0, 1):
        cols.append(("L", 0.5, +1, which))
        cols.append(("L", -0.5, -1, which))
    for which in (0, 1):
        cols.append(("A", 0.5, -1, which))
        cols.append(("B", -0.5, +1, which))
        if matrix_depth is not None:
            cols.append(("A", H, +1, which))
            cols.append(("B", -H, -1, which))
    regions = {"L": layer, "A": matrix, "B": matrix}

    def states(name: str, y: float) -> np.ndarray:
        out = np.zeros((4, len(cols)))
        for j, (reg, y0, s, which) in enumerate(cols):
            if reg == name:
                out[:, j] = regions[reg].state(s, which, y - y0)
        return out

    rows = [states("A", 0.5) - states("L", 0.5), states("L", -0.5) - states("B", -0.5)]
    if matrix_depth is not None:
        rows += [states("A", H)[[1, 2]], states("B", -H)[[1, 2]]]
    A = np.vstack(rows)
    # right-hand sides: the shear traction jumps [S] = −k·[σ⁰_xx]·ζ at each interface (top:
    # matrix − layer; bottom: layer − matrix), one column per interface amplitude
    rhs = np.zeros((A.shape[0], 2))
    rhs[2, 0] = -k * jump
    rhs[6, 1] = -k * (-jump)
    coef = np.linalg.solve(A, rhs)
    v_top = states("L", 0.5)[1] @ coef
    v_bottom = states("L", -0.5)[1] @ coef
    G = np.vstack([v_top, v_bottom])
    fold = float(G[0, 0] + G[0, 1])
    pinch = float(G[0, 0] - G[0, 1])
    return ExactRates(G, fold, pinch, loading)


# -- one entry point ---------------------------------------------------------------------------
def growth_rate(wavelength_over_thickness: ArrayLike, viscosity_contrast: float, *,
                loading: str = SHORTENING, layer_exponent: float = 1.0,
                matrix_exponent: float = 1.0,
                matrix_depth: float | None = None) -> np.ndarray | float:
    """FOLDER's q for a layer at λ/h: folding in shortening, necking in extension.

    The closed forms for an unbounded matrix (:func:`thick_plate`, :func:`power_law_thick_plate`);
    :func:`exact_growth_rates` for free-slip walls at ``matrix_depth`` = H (in units of h from
    the layer's centre). Vectorised over ``wavelength_over_thickness``.

    Parameters
    ----------
    wavelength_over_thickness : float or array_like
        λ/h.
    viscosity_contrast : float
        R = η_layer/η_matrix.
    loading : {"shortening", "extension"}, optional
        Folding in shortening (default), necking in extension.
    layer_exponent, matrix_exponent : float, optional
        The stress exponents n_L, n_M (≥ 1; 1: Newtonian).
    matrix_depth : float, optional
        H, free-slip walls at y = ±H·h; None (default) for an unbounded matrix.

    Returns
    -------
    float or ndarray
        FOLDER's q, the shape of ``wavelength_over_thickness``.

    Raises
    ------
    InputError
        An unknown loading, a bad wavelength, contrast, exponent or depth.

    Examples
    --------
    >>> round(float(growth_rate(16.0, 100.0)), 3)     # FOLDER's check point
    24.441
    """
    check_loading(loading)
    if matrix_depth is not None:
        w = np.asarray(wavelength_over_thickness, dtype=np.float64)
        out = np.array([exact_growth_rates(float(x), viscosity_contrast, loading=loading,
                                           layer_exponent=layer_exponent,
                                           matrix_exponent=matrix_exponent,
                                           matrix_depth=matrix_depth).q for x in w.ravel()])
        return out.reshape(w.shape) if w.ndim else float(out[0])
    if layer_exponent == 1.0 and matrix_exponent == 1.0:
        return thick_plate(wavelength_over_thickness, viscosity_contrast, loading)
    return power_law_thick_plate(wavelength_over_thickness, viscosity_contrast, layer_exponent,
                                 matrix_exponent, loading)


@dataclass(frozen=True)
class Dominant:
    """The fastest wavelength λ_d/h and its q.

    The largest q in shortening, the most negative in extension (the fastest neck). Made by
    :func:`dominant_wavelength`.

    Attributes
    ----------
    wavelength_over_thickness : float
        λ_d/h.
    q : float
        FOLDER's q at λ_d.
    """
    wavelength_over_thickness: float
    q: float


def dominant_wavelength(viscosity_contrast: float, *, loading: str = SHORTENING,
                        layer_exponent: float = 1.0, matrix_exponent: float = 1.0,
                        matrix_depth: float | None = None,
                        rate: Callable[[float], float] | None = None) -> Dominant:
    """The dominant wavelength of :func:`growth_rate`, or of ``rate``.

    A bounded scalar search around Biot's thin-plate estimate 2π(R/6)^{1/3}·h.

    Parameters
    ----------
    viscosity_contrast : float
        R = η_layer/η_matrix.
    loading : {"shortening", "extension"}, optional
        The fastest fold in shortening (default), the fastest neck in extension.
    layer_exponent, matrix_exponent : float, optional
        The stress exponents n_L, n_M (≥ 1; 1: Newtonian).
    matrix_depth : float, optional
        H, free-slip walls at y = ±H·h; None (default) for an unbounded matrix.
    rate : callable, optional
        A function of λ/h giving q, in place of :func:`growth_rate`.

    Returns
    -------
    Dominant
        λ_d/h and its q.

    Raises
    ------
    InputError
        An unknown loading, a contrast that is not positive.
    """

    check_loading(loading)
    R = _positive("viscosity_contrast", viscosity_contrast)
    if rate is None:
        def rate(w):
            return float(growth_rate(w, R, loading=loading, layer_exponent=layer_exponent,
                                     matrix_exponent=matrix_exponent,
                                     matrix_depth=matrix_depth))
    sign = -1.0 if loading == SHORTENING else 1.0       # minimise −q (folding) or q (necking)
    guess = 2.0 * math.pi * (R / 6.0) ** (1.0 / 3.0)
    low = max(0.2 * guess, 2.0 * math.sqrt(1.0 - 1.0 / layer_exponent) + 0.05, 0.5)
    res = minimize_scalar(lambda w: sign * rate(w), bounds=(low, 5.0 * guess), method="bounded",
                          options=dict(xatol=1e-6 * guess))
    return Dominant(float(res.x), float(rate(res.x)))
