"""What a mode does to a layer: folding or boudinage, and its wavelength (:func:`classify_mode`)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._errors import InputError
from ..assembly import MATERIAL_A, mean_spacing

if TYPE_CHECKING:
    from ..scenes import Scene

FOLDING, BOUDINAGE, OTHER, STABLE = "folding", "boudinage", "other", "stable"


@dataclass
class ModeShape:
    """What a mode does to the layer (material A; x is layer-parallel).

    Per layer column: ``normal`` (w, the mean layer-normal displacement), ``parallel`` (the mean
    layer-parallel displacement), ``stretch`` (its x-derivative, the layer-parallel strain) and
    ``thickening`` (∂u_y/∂y across the layer, negative where the layer thins).
    Made by :func:`classify_mode`.

    Attributes
    ----------
    kind : str
        "folding", "boudinage" or "other" (FOLDING, BOUDINAGE, OTHER).
    wavelength : float
        From the spacing of the profile's lobes, in the scene's length unit (nan for "other").
    sign_changes : int
        Sign changes of w (folding) or of the stretch (boudinage): one per half wavelength.
    normal_fraction : float
        The share of the layer's displacement energy in w.
    parallel_fraction : float
        The share in the mean layer-parallel displacement.
    thickening_fraction : float
        The share in the layer-normal displacement odd about the mid-line.
    thinning_correlation : float
        corr(stretch, thickening): < 0 when extension thins the layer.
    layer_fraction : float
        The largest |u| in the layer over the largest |u| anywhere.
    x : ndarray
        The column positions along the layer, (c,).
    normal, parallel, stretch, thickening : ndarray
        The profiles per column, (c,) (displacements in the mode's arbitrary scale).
    """
    kind: str                 # "folding", "boudinage" or "other"
    wavelength: float         # from the spacing of the profile's lobes (nan for "other")
    sign_changes: int         # of w (folding) or of the stretch (boudinage)
    normal_fraction: float    # share of the layer's displacement energy in w
    parallel_fraction: float  # share in the mean layer-parallel displacement
    thickening_fraction: float    # share in the layer-normal displacement odd about the mid-line
    thinning_correlation: float   # corr(stretch, thickening): < 0 when extension thins the layer
    layer_fraction: float     # largest |u| in the layer / largest |u| anywhere
    x: np.ndarray             # column positions along the layer
    normal: np.ndarray
    parallel: np.ndarray
    stretch: np.ndarray
    thickening: np.ndarray

    def __repr__(self) -> str:
        return (f"ModeShape({self.kind}, wavelength={self.wavelength:.4g}, sign changes="
                f"{self.sign_changes}, normal {self.normal_fraction:.2f}, parallel "
                f"{self.parallel_fraction:.2f}, thickening {self.thickening_fraction:.2f}, "
                f"corr(stretch, thickening) {self.thinning_correlation:.2f})")


def _lobes(x: np.ndarray, f: np.ndarray, floor: float = 1e-3):
    """Sign changes of f (entries below floor·max|f| ignored) and the wavelength from the lobes:
    twice the mean distance between the extremes of consecutive lobes; with one lobe, twice the
    span of the profile (a single half wave)."""
    big = np.abs(f) > floor * np.abs(f).max(initial=0.0)
    if not big.any():
        return 0, float("nan")
    xs, fs = x[big], f[big]
    edges = np.flatnonzero(np.diff(np.sign(fs)) != 0) + 1
    if edges.size == 0:
        return 0, 2.0 * float(np.ptp(x))
    peaks = [xs[seg][np.argmax(np.abs(fs[seg]))] for seg in np.split(np.arange(xs.size), edges)]
    return int(edges.size), 2.0 * float(np.mean(np.diff(peaks)))


def classify_mode(scene: Scene, x: ArrayLike, *, dominance: float = 0.5) -> ModeShape:
    """Folding or boudinage, from an eigenvector of the scene's problem (any regime).

    Folding: the mean layer-normal displacement w carries more than ``dominance`` of the layer's
    displacement energy (sign changes of w: one per half wavelength). Boudinage (pinch and
    swell): the mean layer-parallel displacement and the layer-normal displacement odd about the
    mid-line (the thickening, ∂u_y/∂y across the layer) carry it together, the stretch
    alternates in sign and the layer thins where it extends (corr(stretch, thickening) < 0): a
    thick layer's short necks move its interfaces apart more than they slide it along.
    Anything else is "other". The wavelength is twice the mean spacing of the lobes of w
    (folding) or of the stretch (boudinage).

    Parameters
    ----------
    scene : meicp.scenes.Scene
        A scene with a layer: a band of at least 4 points of material A in material B.
    x : array_like
        An eigenvector of the scene's problem on its kept dofs (as ``Solution.x``).
    dominance : float, optional
        The share of the layer's displacement energy that makes a mode a fold (or, taken
        by the parallel and thickening parts together, a boudin); default 0.5.

    Returns
    -------
    ModeShape
        The mode's kind, wavelength and layer profiles.

    Raises
    ------
    InputError
        The scene has no layer, or the mode is zero.
    """

    layer = scene.labels == MATERIAL_A
    if layer.sum() < 4 or layer.all():
        raise InputError(f"scene {scene.name!r} has no layer (a band of at least 4 points of "
                         "material A in material B): mode classification looks at the layer.")
    u = scene.expand(x).reshape(-1, 2)
    peak = np.abs(u).max()
    if peak == 0:
        raise InputError("the mode is zero: nothing to classify.")
    pts, ul = scene.points[layer], u[layer]
    a = mean_spacing(scene.points)
    col = np.round((pts[:, 0] - pts[:, 0].min()) / a).astype(np.int64)
    _, col = np.unique(col, return_inverse=True)
    count = np.bincount(col).astype(float)

    def mean(v):
        return np.bincount(col, v) / count

    xc = mean(pts[:, 0])
    eta = pts[:, 1] - mean(pts[:, 1])[col]                 # offset from the local mid-line
    w, m = mean(ul[:, 1]), mean(ul[:, 0])
    eta2 = np.bincount(col, eta * eta)
    thick = np.divide(np.bincount(col, eta * ul[:, 1]), eta2, out=np.zeros_like(w), where=eta2 > 0)
    stretch = np.gradient(m, xc) if xc.size > 1 else np.zeros_like(m)
    energy = float(np.sum(ul * ul))
    f_normal = float(np.sum(count * w * w)) / energy
    f_parallel = float(np.sum(count * m * m)) / energy
    f_thick = float(np.sum(eta2 * thick * thick)) / energy
    sd = np.std(stretch) * np.std(thick)
    corr = float(np.mean((stretch - stretch.mean()) * (thick - thick.mean()))
                 / sd) if sd > 0 else 0.0
    kind, changes, wavelength = OTHER, 0, float("nan")
    if f_normal > dominance:
        changes, wavelength = _lobes(xc, w)
        kind = FOLDING
    elif f_parallel + f_thick > dominance:
        changes, wl = _lobes(xc, stretch)
        if changes >= 1 and corr < 0:
            kind, wavelength = BOUDINAGE, wl
    return ModeShape(kind, wavelength, changes, f_normal, f_parallel, f_thick, corr,
                     float(np.abs(ul).max() / peak), xc, w, m, stretch, thick)
