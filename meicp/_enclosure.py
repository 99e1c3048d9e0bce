"""Rigorous enclosures of every eigenvalue of a small dense pencil, and of its simple eigenvectors.

    enc = enclose(A, B)
    enc.values, enc.radius, enc.component, enc.real, enc.vector_radius

A computed eigendecomposition A·V ≈ B·V·D (LAPACK's ggev) is only a proposal. With the exact
residual R = A·V − B·V·D of the computed V and D (its rounding bounded entrywise), the pencil's
eigenvalues are exactly those of D + G, G = (BV)⁻¹R, since (BV)⁻¹A·V = D + G is similar to
B⁻¹A. Gershgorin's theorem on D + G by rows puts every eigenvalue in a disc around some d_k of
radius g_k = Σ_j |G_kj| (the shift of the centre included), and a connected union of m discs
holds exactly m eigenvalues: a disc apart from the others holds exactly one (Bauer–Fike in
the ∞-norm, per eigenvalue). |G| is bounded without trusting an inverse: Y ≈ (BV)⁻¹ and
F = I − Y·BV give, when ‖F‖∞ ≤ φ < 1, (BV)⁻¹ = (I − F)⁻¹Y, so |(BV)⁻¹| ≤ |Y| + φ/(1 − φ)·‖Y‖∞
entrywise. Products are bounded as in meicp._proofs (Higham's γ_k, complex products counted
twice over); the only assumption is IEEE double with round-to-nearest.

A disc apart from the others with a real centre holds a real eigenvalue (the pencil is real:
a non-real one would bring its conjugate into the same disc), and its eigenvector x, scaled so
that its coordinate along v_k in the basis V is 1, satisfies |z_j| ≤ g_j/(|d_j − d_k| − g_k)
for its other coordinates, hence |x − v_k| ≤ |V|·ε entrywise: the signs of x are proven where
|v_k| exceeds that. A disc that does not meet the real axis holds no real eigenvalue. Where the
decomposition is ill-conditioned (a defective or nearly multiple eigenvalue) the discs merge:
the merged union still holds its count of eigenvalues, somewhere in it, and nothing sharper is
claimed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ._linalg import dense, real_eigenvalues
from ._proofs import SUM_SLACK, UNDERFLOW, gamma


@dataclass
class Enclosure:
    """Every eigenvalue of (A, B) lies in the union of the discs (values[k], radius[k]); a
    connected union of m discs (one ``component`` label) holds exactly m of them. ``real``:
    the disc is apart from the others with a real centre (its eigenvalue is real and simple);
    ``off_axis``: the disc does not meet the real axis. ``vectors``: the computed eigenvectors
    (columns, largest entry 1), ``vector_radius[:, k]``: |x − vectors[:, k]| entrywise for the
    exact eigenvector x of a ``real`` disc (inf otherwise). ``ok`` is False when nothing was
    proven (then every radius is inf)."""
    values: np.ndarray
    radius: np.ndarray
    component: np.ndarray
    real: np.ndarray
    off_axis: np.ndarray
    vectors: np.ndarray
    vector_radius: np.ndarray
    ok: bool

    def component_top(self) -> np.ndarray:
        """Per eigenvalue, the largest real part in its component's union of discs."""
        top = self.values.real + self.radius
        out = np.empty_like(top)
        for c in np.unique(self.component):
            members = self.component == c
            out[members] = top[members].max()
        return out

    def component_meets_axis(self) -> np.ndarray:
        """Per eigenvalue, whether some disc of its component meets the real axis."""
        meets = ~self.off_axis
        out = np.empty_like(meets)
        for c in np.unique(self.component):
            members = self.component == c
            out[members] = meets[members].any()
        return out


def _failed(n: int, vals=None, V=None) -> Enclosure:
    vals = np.full(n, np.nan, dtype=complex) if vals is None else vals
    V = np.full((n, n), np.nan, dtype=complex) if V is None else V
    return Enclosure(vals, np.full(n, np.inf), np.zeros(n, dtype=np.int64),
                     np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), V,
                     np.full((n, n), np.inf), False)


def enclose(A: np.ndarray, B: np.ndarray, symmetric: bool = False) -> Enclosure:
    """Enclose every eigenvalue of the dense pencil (A, B) (B nonsingular; see the module
    docstring), and the eigenvector of each simple real one. ``symmetric``: A symmetric and B
    positive definite, so that LAPACK's eigh proposes (real) V and D; the proof is the same."""
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    n = A.shape[0]
    if n == 0:
        return _failed(0)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        return _failed(n)
    try:
        if symmetric:
            vals, V = sla.eigh(A, B, check_finite=False)
            vals, V = vals.astype(complex), V.astype(complex)
        else:
            vals, V = sla.eig(A, B, check_finite=False)
    except (sla.LinAlgError, ValueError):
        return _failed(n)
    if not (np.all(np.isfinite(vals)) and np.all(np.isfinite(V))):
        return _failed(n, vals, V)
    # columns scaled by their entry of largest modulus: that entry is exactly 1 (a complex
    # division is one more rounding of V, which is just another computed V: nothing to bound)
    top = np.argmax(np.abs(V), axis=0)
    V = V / V[top, np.arange(n)]
    V[top, np.arange(n)] = 1.0
    if np.all(vals.imag == 0) and np.all(V.imag == 0):
        V = V.real.astype(complex)
    absA, absB, absV, absD = np.abs(A), np.abs(B), np.abs(V), np.abs(vals)
    # complex products carry at most twice the real roundings: γ of twice the terms, plus some
    g = gamma(2 * n + 8)
    BV = B @ V
    R = A @ V - BV * vals
    BVabs = absB @ absV
    R_bound = (np.abs(R) + 2 * g * (absA @ absV + BVabs * absD)) * SUM_SLACK + UNDERFLOW
    try:
        Y = np.linalg.inv(BV)
    except np.linalg.LinAlgError:
        return _failed(n, vals, V)
    if not np.all(np.isfinite(Y)):
        return _failed(n, vals, V)
    absY = np.abs(Y)
    F = np.eye(n) - Y @ BV
    F_bound = (np.abs(F) + 2 * g * (absY @ np.abs(BV)) + 2 * g * (absY @ BVabs)) * SUM_SLACK
    phi = float(F_bound.sum(axis=1).max()) * SUM_SLACK
    if not phi < 0.5:
        return _failed(n, vals, V)
    c = phi / (1.0 - phi) * float(absY.sum(axis=1).max()) * SUM_SLACK
    # row sums of |G| <= (|Y| + c·11ᵀ)·R_bound·1
    radius = ((absY @ R_bound).sum(axis=1) + c * float(R_bound.sum())) * SUM_SLACK ** 2
    if not np.all(np.isfinite(radius)):
        return _failed(n, vals, V)
    component = _components(vals, radius)
    sizes = np.bincount(component)[component]
    off_axis = np.abs(vals.imag) > radius * SUM_SLACK
    real = (sizes == 1) & (vals.imag == 0) & np.all(V.imag == 0, axis=0)
    vector_radius = np.full((n, n), np.inf)
    for k in np.flatnonzero(real):
        gap = np.abs(vals - vals[k]) * (1 - 4 * np.finfo(float).eps) - radius[k]
        others = np.arange(n) != k
        eps = np.zeros(n)
        eps[others] = radius[others] / gap[others]
        if not (np.all(gap[others] > 0) and eps.max(initial=0.0) < 1.0):
            real[k] = False
            continue
        vector_radius[:, k] = (absV @ eps) * SUM_SLACK ** 2
    return Enclosure(vals, radius, component, real, off_axis, V, vector_radius, True)


def _components(vals: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Labels of the connected unions of the discs (vals[k], radius[k]); discs whose distance
    is within rounding of the sum of their radii count as touching."""
    n = vals.size
    dist = np.abs(vals[:, None] - vals[None, :]) * (1 - 4 * np.finfo(float).eps)
    touch = dist <= (radius[:, None] + radius[None, :])
    label = np.arange(n)
    for _ in range(n):             # label propagation: at most n rounds on n discs
        new = np.where(touch, label[None, :], n).min(axis=1)
        if np.array_equal(new, label):
            break
        label = new
    return np.unique(label, return_inverse=True)[1]


def real_eigenpairs(A, B, vals, vecs, radius=None) -> tuple[np.ndarray, np.ndarray]:
    """The real eigenpairs of the dense pencil (A, B) to try as solutions: every eigenvalue that
    :func:`real_eigenvalues` keeps, the exactly real ones with their computed vectors, the others
    (a real eigenvalue split by rounding into λ ± iε) at λ = Re μ with the right singular vector
    of A − λB for its smallest singular value (for a Jordan block of size 2 that singular value
    is about ε², so the pair is exact to round-off); one pair per conjugate pair. Returns
    (λ, X) with unit columns; each pair is still to be judged by the residual."""
    vals = np.asarray(vals)
    keep = real_eigenvalues(vals, radius)
    exact = keep & (vals.imag == 0)
    lams = [vals[exact].real]
    cols = [np.real(vecs[:, exact])]
    near = np.flatnonzero(keep & (vals.imag > 0) | keep & (vals.imag < 0)
                          & ~np.isin(np.conj(vals), vals[keep & (vals.imag > 0)]))
    for k in near:
        lam = float(vals[k].real)
        try:
            _, _, vh = np.linalg.svd(dense(A) - lam * dense(B))
        except np.linalg.LinAlgError:
            continue
        lams.append(np.array([lam]))
        cols.append(vh[-1][:, None])
    X = np.hstack(cols) if cols else np.zeros((vals.size, 0))
    norms = np.linalg.norm(X, axis=0)
    norms[norms == 0] = 1.0
    return np.concatenate(lams), X / norms
