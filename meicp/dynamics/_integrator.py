r"""Time evolution of equation (1) with unilateral contact: :func:`simulate`.

    traj = meicp.dynamics.simulate(scene, u0, v0, t_end, dt)
    traj.t  (nt,)      traj.u  (nt, 2n)  over all dofs in the seed's order (u1x, u1y, u2x, ...)

The equation
------------
Equation (1) of the seed, with C the viscosity matrix (the seed's B) and R the contact reactions:

    M ü + C u̇ + K u = F + R,        fixed dofs u_D = 0,
    contact dofs:  g = sign·u_C ≥ 0,   ρ = sign·R_C ≥ 0,   gᵀρ = 0,   R = 0 on free dofs.

``sign`` orients each obstacle (+1 a base under the point, −1 a lid above it). The regime of the
scene picks the terms: "elastic" drops C, "visco-elastic" keeps everything, "viscous" drops the
inertia (M = 0: C u̇ + K u = F + R, the geological limit). The scenes carry no external load: their
pre-stress is already in K (geometric stiffness), so u = 0 is the equilibrium and u is the
perturbation of equation (1)'s u = u⁰ + α(t) v. A load F (constant or a function of t) can be given.

Unknowns: fixed dofs are eliminated and the rest flipped by the contact signs, z = D·u_kept
(meicp/assembly/_boundary.py), so every matrix is the reduced D·M_kept·D and every constraint
reads z_C ≥ 0 with reaction r_C ≥ 0.

The scheme: the θ-method (θ = ½: trapezoidal = Newmark average acceleration)
-------------------------------------------------------------------------------
Inertial regimes, state (z, ż), step Δ = z₊ − z, θ ∈ [½, 1]:

    z₊ − z = dt·(θ ż₊ + (1 − θ) ż)
    M (ż₊ − ż)/dt + C (z₊ − z)/dt + K (z + θΔ) = f̄ + r̄,    f̄ = f(t + θ dt)

where r̄ is the mean reaction over the step (an impulse divided by dt). Eliminating ż₊ gives one
linear system per step in z₊ with the **step matrix**

    S = M/dt² + θ C/dt + θ² K,      S z₊ = b + θ r̄,   b = (S − θK) z + M ż/dt + θ f̄,

and ż₊ = (z₊ − z)/(θ dt) − (1 − θ)/θ · ż, except that a contact dof which ends the step on its
obstacle (z₊,i = 0) ends it at rest, ż₊,i = 0: an inelastic impact (restitution 0). Without that
projection the trapezoidal rule keeps such a dof's velocity alternating in sign (ż₊ = −ż while
z stays 0) for ever, with reactions that swing by 2Mż/(θ dt). The mass matrix is lumped
(diagonal), so the projection only removes kinetic energy. For linear systems without contact
θ = ½ is exactly Newmark's average-acceleration rule (second order, A-stable). Viscous regime
(M = 0, first order, default θ = 1: backward Euler):

    S = C/dt + θ K,      S z₊ = b + r̄,   b = (C/dt − (1 − θ) K) z + f̄.


Each step's complementarity problem and how it is solved: meicp/dynamics/_contact.py.

Why the constraint is on displacements, not velocities
------------------------------------------------------
The MEiCP constrains displacements (v_C ≥ 0, w_C ≥ 0), so a mode with its contact set is a
solution of this discrete problem too: started on a mode, the scheme stays on it and grows by
exactly ρ = (1 + (1 − θ)λdt)/(1 − θλdt) per step (see :func:`meicp.dynamics.scheme_growth_rate`),
with the reactions proportional to the eigenvector's w. A velocity-level (Moreau–Jean) scheme would
let contact dofs drift into the obstacle by O(dt) and would not have that property. Displacement
constraints never penetrate, and they keep the scheme energy-stable: multiplying the step by Δ gives
the discrete energy law (E = ½żᵀMż + ½zᵀKz; ½zᵀKz in the viscous regime; ż̃₊ the velocity before the
impact projection)

    E₊ − E = −ΔᵀCΔ/dt − (θ − ½)(‖ż̃₊ − ż‖²_M + ‖Δ‖²_K) − zᵀr̄ + Δᵀf̄ − ½ Σ_{z₊,i = 0} M_ii ż̃²₊,i

(viscous: −ΔᵀCΔ/dt − (θ − ½)‖Δ‖²_K − zᵀr̄ + Δᵀf̄). The contact work −zᵀr̄ ≤ 0 because z₊ᵀr̄ = 0,
z ≥ 0 and r̄ ≥ 0. So contact only removes energy, and with θ = ½, no viscosity, no contact and no
load E is conserved to round-off (not merely to the scheme's order). What this costs: impacts
are inelastic by construction (no restitution coefficient), and the time step of an unstable
scene is limited by the contact-free growth rate, because S must be positive definite on all
kept dofs, not only on the cone z_C ≥ 0, for the step to be a convex QP.

Over 400 lines: one concern, the time integration: the scheme, its derivation and energy law
(this docstring), the checks of its input, and :func:`simulate` with the numpydoc sections of
its many parameters. The step's QP and the growth rates are rooms of their own.
"""
from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._errors import InputError
from .._linalg import is_spd
from ..assembly import Regime
from ..assembly import regime as regime_of
from ..factorize import SingularMatrix, factorize
from ._contact import ContactQP

if TYPE_CHECKING:
    from ..scenes import Scene

#: runs of at least this many steps show a progress bar on a terminal when progress=None
PROGRESS_MIN_STEPS = 1000
#: refuse to store more floats than this (about 1.6 GB); use save_every
MAX_STORED = 2 * 10**8


@dataclass
class Trajectory:
    """The result of :func:`simulate`: the stored states, reactions and energies of a run.

    Arrays over all 2n dofs are in the seed's order (u1x, u1y, u2x, ...); nt is the number of
    stored times (every ``save_every``-th step, and t₀).

    Attributes
    ----------
    t : ndarray
        The stored times, (nt,), from 0.
    u : ndarray
        The displacements, (nt, 2n).
    v : ndarray or None
        The velocities, (nt, 2n); None in the viscous regime (a first-order system has no
        velocity state).
    reaction : ndarray
        ``reaction[k]`` is the mean contact reaction over the step ending at ``t[k]``, (nt, 2n):
        row 0 is zero (no step ends at t₀), and so is every dof off the contact set (reactions
        at fixed dofs are not computed).
    elastic : ndarray
        ½uᵀKu at every stored time, (nt,).
    kinetic : ndarray or None
        ½vᵀMv at every stored time, (nt,); None in the viscous regime. The energies exclude
        the work of external loads.
    contact : ndarray of int
        The contact dofs (global numbers).
    contact_sign : ndarray
        Their obstacle signs (+1 a base under the point, −1 a lid above it).
    regime : str
        The regime integrated ("elastic", "visco-elastic" or "viscous").
    scheme : str
        The scheme in words, e.g. "trapezoidal (Newmark average acceleration)".
    dt : float
        The time step.
    theta : float
        The θ of the scheme.
    steps : int
        The steps taken (every ``save_every``-th is stored).
    qp_solves : int
        The steps that needed Clarabel (the others were settled by the active-set iteration
        from the last step's set).
    """
    t: np.ndarray
    u: np.ndarray
    v: np.ndarray | None
    reaction: np.ndarray
    elastic: np.ndarray
    kinetic: np.ndarray | None
    contact: np.ndarray
    contact_sign: np.ndarray
    regime: str
    scheme: str
    dt: float
    theta: float
    steps: int
    qp_solves: int

    @property
    def energy(self) -> np.ndarray:
        """½vᵀMv + ½uᵀKu (½uᵀKu in the viscous regime) at every stored time."""
        return self.elastic if self.kinetic is None else self.elastic + self.kinetic

    def gap(self) -> np.ndarray:
        """The gaps sign·u at the contact dofs: never negative (no penetration).

        Returns
        -------
        ndarray
            (nt, |C|), columns in the order of ``contact``.
        """
        return self.u[:, self.contact] * self.contact_sign

    def normal_reaction(self) -> np.ndarray:
        """The normal reactions sign·R at the contact dofs: never negative (no tension).

        Returns
        -------
        ndarray
            (nt, |C|), columns in the order of ``contact``; row k the mean over the step ending
            at ``t[k]``.
        """
        return self.reaction[:, self.contact] * self.contact_sign

    def __repr__(self) -> str:
        return (f"Trajectory({self.scheme}, regime={self.regime!r}, dt={self.dt:g}, "
                f"steps={self.steps}, "
                f"stored={self.t.size}, qp_solves={self.qp_solves})")


# -- input checks -----------------------------------------------------------------------------
def dof_vector(x: ArrayLike | None, n: int, name: str) -> np.ndarray:
    """x as a float vector over all n dofs, finite; InputError naming ``name`` otherwise."""
    if x is None:
        raise InputError(f"{name} is required: a vector of length 2n = {n} (all dofs, u1x, u1y, "
                         "...).")
    try:
        v = np.array(x, dtype=np.float64).ravel()
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a real vector: {exc}") from None
    if v.size != n:
        raise InputError(f"{name} must have length 2n = {n} (all dofs, u1x, u1y, ...), got "
                         f"{v.size}.")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} has NaN or Inf entries: every entry must be finite.")
    return v


def _positive(x, name: str, allow_zero: bool = False) -> float:
    try:
        x = float(x)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {x!r}.") from None
    ok = np.isfinite(x) and (x >= 0 if allow_zero else x > 0)
    if not ok:
        raise InputError(f"{name} must be a finite number {'>= 0' if allow_zero else '> 0'}, got "
                         f"{x}.")
    return x


def _matrix(scene, attr: str, regime: str):
    M = getattr(scene, attr, None)
    if M is None:
        raise InputError(f"the {regime} regime needs the scene's {attr} matrix, and the scene has "
                         "none.")
    return M


def _load(force, n: int):
    """The load as a function t → checked vector over all dofs (or None)."""
    if force is None:
        return None
    if callable(force):
        def f(t):
            return dof_vector(force(t), n, f"force({t:g})")
        return f
    F = dof_vector(force, n, "force")
    return lambda t: F


def _reduce(boundary, x):
    return boundary.sign * x[boundary.kept]


def _expand_rows(boundary, Z):
    out = np.zeros((Z.shape[0], boundary.n_dofs))
    out[:, boundary.kept] = Z * boundary.sign
    return out


def _is_symmetric(S) -> bool:
    D = S - S.T
    return (abs(D).max() if D.nnz else 0.0) <= 1e-12 * abs(S).max()


def _spd_factor(S, regime: Regime, dt, theta):
    """The factorisation of S (meicp.factorize, symmetric LDLᵀ) after checking that S is symmetric
    positive definite: its inertia says so for the cost of the factorisation the first step needs
    anyway."""
    if not _is_symmetric(S):
        raise InputError("the step matrix is not symmetric (a nonsymmetric K, e.g. friction): the "
                         "step is then no convex QP and simulate does not handle it.")
    try:
        factor = factorize(S, "symmetric")
    except SingularMatrix:                     # exactly singular
        factor = None
    if factor is None:
        spd = False
    elif factor.inertia is not None:
        spd = factor.inertia[1:] == (0, 0)
    else:
        spd = is_spd(S)
    if not spd:
        what = "C/dt + θK" if regime.first_order else "M/dt² + θC/dt + θ²K"
        rate = ("s the largest eigenvalue of (−K, C)" if regime.first_order
                else "s² the largest eigenvalue of (−K, M)")
        raise InputError(
            f"the step matrix {what} (dt = {dt:g}, θ = {theta:g}) is not positive definite on the "
            "kept dofs, so the contact step is no convex QP. K is unstable and the step is too "
            f"long: reduce dt until θ·s·dt < 1 ({rate}, contact ignored); or the model is a "
            "mechanism (fix more dofs).")
    return factor


# -- the integrator ------------------------------------------------------------------------------
def simulate(scene: Scene, u0: ArrayLike, v0: ArrayLike | None, t_end: float, dt: float, *,
             force: ArrayLike | Callable[[float], ArrayLike] | None = None,
             theta: float | None = None, regime: str | Regime | None = None,
             save_every: int = 1, progress: bool | None = None,
             reuse_active_set: bool = True) -> Trajectory:
    """Integrate M ü + C u̇ + K u = F + R with unilateral contact from (u0, v0) to ``t_end``.

    Each step is one convex QP over the contact cone (:class:`ContactQP`); the scheme, its
    energy law and why the constraint is on displacements are in the module docstring.

    Parameters
    ----------
    scene : Scene
        The model (``meicp.scenes.build(...)`` or a ``meicp.scenes.Scene``): its boundary,
        stiffness and the matrices its regime needs (mass, viscosity).
    u0 : array_like
        The displacement at t = 0 over all 2n dofs: zero at fixed dofs, and not penetrating
        (sign·u ≥ 0 at every contact dof).
    v0 : array_like or None
        The velocity at t = 0 over all 2n dofs (zero at fixed dofs); None means at rest. The
        viscous regime takes none (its velocity follows from u).
    t_end : float
        The last time, ≥ 0, rounded up to a whole number of steps.
    dt : float
        The time step, > 0. An unstable scene needs θ·s·dt < 1, s its fastest contact-free
        growth rate, for the step to be a convex QP.
    force : array_like or callable, optional
        The load F: a 2n vector, or a function t → 2n vector (evaluated at t_k + θ·dt, and once
        at t = 0 to check it). Values at fixed dofs are taken by the supports. Default: none
        (the scenes' pre-stress is already in K).
    theta : float, optional
        The θ of the scheme, in [½, 1]. Default: ½ (trapezoidal, Newmark average
        acceleration) with inertia, 1 (backward Euler) in the viscous regime.
    regime : {"elastic", "visco-elastic", "viscous"} or Regime, optional
        Overrides the scene's regime.
    save_every : int, optional
        Store every ``save_every``-th step (default every step).
    progress : bool, optional
        Show a progress bar (tqdm). Default None: a bar on a terminal for runs of at least
        PROGRESS_MIN_STEPS steps.
    reuse_active_set : bool, optional
        Start each contact step from the last step's active set (default). False sends every
        step to Clarabel first (the same answer, slower; for checks).

    Returns
    -------
    Trajectory
        The stored times, states, reactions and energies.

    Raises
    ------
    InputError
        Before the first step: ``scene`` not a scene, or without the matrix its regime needs;
        an unknown regime; dt, t_end, theta or save_every out of range; u0, v0 or the force not
        a finite vector of length 2n; u0 or v0 nonzero at a fixed dof, or u0 penetrating; a v0
        in the viscous regime; a run that would store more than MAX_STORED floats; a step
        matrix that is not symmetric, or not positive definite (dt too long for an unstable K,
        or a mechanism).
    SolverError
        Clarabel failed on a step's QP (numerical; try a smaller dt).

    Examples
    --------
    Started on a growth mode (the MEiCP solution of an unstable scene), the run stays on it and
    grows at exactly the scheme's rate for λ:

    >>> import meicp
    >>> from meicp import dynamics
    >>> scene = meicp.scenes.build("lattice", nx=8, ny=2, shortening=0.4, lid=False)
    >>> sol = meicp.solve(scene.problem())
    >>> lam, x = scene.growth_rate(sol), scene.expand(sol.x)
    >>> traj = dynamics.simulate(scene, 1e-6 * x, 1e-6 * lam * x, 5 / lam, 0.1 / lam)
    >>> traj
    Trajectory(trapezoidal (Newmark average acceleration), regime='elastic', dt=..., steps=50, ...)
    >>> rate = dynamics.measured_growth_rate(traj.t, dynamics.mode_amplitude(traj, x, scene.mass))
    >>> abs(rate - dynamics.scheme_growth_rate(lam, traj.dt, traj.theta)) < 1e-9 * lam
    True
    >>> bool(traj.gap().min() >= 0 and traj.normal_reaction().min() >= 0)
    True
    """
    if not all(hasattr(scene, a) for a in ("boundary", "stiffness")):
        raise InputError("simulate takes a scene (meicp.scenes.build(...) or meicp.scenes.Scene), "
                         f"got {type(scene).__name__}: it needs the boundary and the stiffness "
                         "matrix.")
    r = regime_of(regime or getattr(scene, "regime", ""))
    regime = r.name
    boundary = scene.boundary
    n = boundary.n_dofs
    dt = _positive(dt, "dt")
    t_end = _positive(t_end, "t_end", allow_zero=True)
    viscous = r.first_order
    theta = (1.0 if viscous else 0.5) if theta is None else float(theta)
    if not (0.5 <= theta <= 1.0):
        raise InputError("theta must lie in [0.5, 1] (0.5 trapezoidal, 1 backward Euler), got "
                         f"{theta}.")
    save_every = int(save_every)
    if save_every < 1:
        raise InputError(f"save_every must be a positive integer, got {save_every}.")
    u0 = dof_vector(u0, n, "u0")
    v0 = None if v0 is None else dof_vector(v0, n, "v0")
    if viscous and v0 is not None and np.any(v0):
        raise InputError("the viscous regime is first order: the velocity follows from u "
                         "(C u̇ = F + R − K u); pass v0=None.")
    if v0 is None:
        v0 = np.zeros(n)
    for name, x in (("u0", u0), ("v0", v0)):
        if np.any(x[boundary.fixed]):
            bad = boundary.fixed[x[boundary.fixed] != 0][:5].tolist()
            raise InputError(f"{name} is nonzero at fixed dofs {bad}: fixed dofs stay at 0; "
                             "set those entries to 0.")
    z0, zd0 = _reduce(boundary, u0), _reduce(boundary, v0)
    contact = np.flatnonzero(~boundary.free_reduced)
    gap0 = z0[contact]
    if np.any(gap0 < -1e-12 * np.abs(z0).max(initial=0.0)):
        k = contact[int(np.argmin(gap0))]
        raise InputError(f"u0 penetrates an obstacle at dof {int(boundary.kept[k])} "
                         f"(sign·u = {gap0.min():.3g}): start from a state with sign·u >= 0 at "
                         "every contact dof.")
    z0[contact] = np.maximum(gap0, 0.0)
    load = _load(force, n)
    if load is not None:
        load(0.0)                                  # a bad load function fails here, not mid-run
    steps = int(np.ceil(t_end / dt - 1e-9)) if t_end > 0 else 0
    stored = steps // save_every + 1
    if stored * n * 3 > MAX_STORED:
        raise InputError(f"{steps} steps of {n} dofs would store {stored * n * 3:.2e} floats: "
                         "raise save_every or shorten the run.")

    K = boundary.reduce(scene.stiffness)
    if viscous:
        C = boundary.reduce(_matrix(scene, "viscosity", regime))
        S = (C / dt + theta * K).tocsr()
        G = (C / dt - (1.0 - theta) * K).tocsr()              # b = G z + f̄
        M = None
    else:
        M = boundary.reduce(_matrix(scene, "mass", regime))
        S = M / dt**2 + theta**2 * K
        if r.viscosity:
            S = S + theta / dt * boundary.reduce(_matrix(scene, "viscosity", regime))
        S = sp.csr_matrix(S)
        G = (S - theta * K).tocsr()                           # b = G z + (M/dt) ż + θ f̄
        Mdt = (M / dt).tocsr()
    lu = _spd_factor(S, r, dt, theta)
    qp = ContactQP(S, contact, reuse_active_set, lu)
    # first guess: the dofs that start on their obstacle
    qp.active = z0[contact] == 0.0

    Z = np.empty((stored, boundary.n_kept))
    Zd = None if viscous else np.empty_like(Z)
    Y = np.zeros((stored, contact.size))
    Z[0] = z0
    if Zd is not None:
        Zd[0] = zd0
    z, zd = z0, zd0
    qp_solves = 0
    show = progress
    if show is None:
        show = steps >= PROGRESS_MIN_STEPS and sys.stderr.isatty()
    bar = None
    if show:
        from tqdm import tqdm  # only for long runs on a terminal
        bar = tqdm(total=steps, desc=f"simulate ({regime})", unit="step")
    for k in range(1, steps + 1):
        f = _reduce(boundary, load((k - 1 + theta) * dt)) if load is not None else None
        if viscous:
            b = G @ z if f is None else G @ z + f
        else:
            b = G @ z + Mdt @ zd
            if f is not None:
                b += theta * f
        z_new, y, used = qp.solve(b)
        qp_solves += used
        if not viscous:
            zd = (z_new - z) / (theta * dt) - (1.0 - theta) / theta * zd
            zd[contact[z_new[contact] == 0.0]] = 0.0       # on the obstacle: impact, restitution 0
        z = z_new
        if k % save_every == 0:
            j = k // save_every
            Z[j] = z
            Y[j] = y if viscous else y / theta               # y = θ·r̄ with inertia
            if Zd is not None:
                Zd[j] = zd
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()

    t = np.arange(stored) * (save_every * dt)
    elastic = 0.5 * np.einsum("ij,ij->i", Z, (K @ Z.T).T)
    kinetic = None if Zd is None else 0.5 * np.einsum("ij,ij->i", Zd, (M @ Zd.T).T)
    R = np.zeros_like(Z)
    R[:, contact] = Y
    if viscous:
        scheme = "backward Euler" if theta == 1 else f"θ-method (θ = {theta:g})"
    else:
        scheme = ("trapezoidal (Newmark average acceleration)" if theta == 0.5
                  else f"θ-method (θ = {theta:g})")
    return Trajectory(t=t, u=_expand_rows(boundary, Z),
                      v=None if viscous else _expand_rows(boundary, Zd),
                      reaction=_expand_rows(boundary, R), elastic=elastic, kinetic=kinetic,
                      contact=boundary.kept[contact], contact_sign=boundary.sign[contact],
                      regime=regime, scheme=scheme, dt=dt, theta=theta, steps=steps,
                      qp_solves=int(qp_solves))
