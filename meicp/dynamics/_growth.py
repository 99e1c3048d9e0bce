"""Growth rates: of the θ-scheme for a mode of rate λ, and measured from a trajectory."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .._errors import InputError
from ._integrator import Trajectory, dof_vector


def scheme_growth_rate(rate: float, dt: float, theta: float) -> float:
    """The growth rate the θ-scheme produces for a mode of continuous rate λ (any regime).

    Started on a mode of rate λ, the scheme of :func:`simulate` stays on it and multiplies its
    amplitude by ρ = (1 + (1 − θ)λdt)/(1 − θλdt) per step, so the rate it shows is log(ρ)/dt:
    λ(1 + (λdt)²/12 + …) for θ = ½, λ(1 + λdt/2 + …) for θ = 1. A measured rate is compared
    with this, not with λ, to check the integration to round-off.

    Parameters
    ----------
    rate : float
        The continuous growth rate λ of the mode (``Scene.growth_rate`` of a solution).
    dt : float
        The time step.
    theta : float
        The θ of the scheme (``Trajectory.theta``).

    Returns
    -------
    float
        log(ρ)/dt, defined while ρ > 0: θλdt < 1 (the steps :func:`simulate` takes) and, for
        θ < 1, (1 − θ)λdt > −1.

    Examples
    --------
    >>> from meicp.dynamics import scheme_growth_rate
    >>> round(scheme_growth_rate(1.0, 0.1, 0.5), 6)      # trapezoidal: 1 + 0.01/12 + ...
    1.000835
    >>> round(scheme_growth_rate(1.0, 0.1, 1.0), 6)      # backward Euler: 1 + 0.1/2 + ...
    1.053605
    """
    x = rate * dt
    return float(np.log((1.0 + (1.0 - theta) * x) / (1.0 - theta * x)) / dt)


def mode_amplitude(traj: Trajectory, mode: ArrayLike,
                   weight: np.ndarray | sp.spmatrix | None = None,
                   reference: ArrayLike | None = None) -> np.ndarray:
    """The coordinate of a trajectory along a mode, at every stored time.

    a(t) = xᵀW(u(t) − u_ref) / xᵀWx in the W inner product: with the mass matrix (or the
    viscosity matrix in the viscous regime) a is the modal coordinate; with the identity, the
    least-squares coordinate.

    Parameters
    ----------
    traj : Trajectory
        The result of :func:`simulate`.
    mode : array_like
        The mode x over all 2n dofs (``Scene.expand`` of a solution).
    weight : ndarray or sparse matrix, optional
        W, 2n × 2n (the scene's ``mass`` or ``viscosity``). Default: the identity.
    reference : array_like, optional
        The reference u_ref over all 2n dofs, subtracted from u(t) first. Default: zero.

    Returns
    -------
    ndarray
        a(t), shape (nt,), one value per stored time ``traj.t``.

    Raises
    ------
    InputError
        ``mode`` or ``reference`` not a finite vector of length 2n.

    Examples
    --------
    See :func:`simulate`.
    """
    x = dof_vector(mode, traj.u.shape[1], "mode")
    if reference is None:
        U = traj.u
    else:
        U = traj.u - dof_vector(reference, traj.u.shape[1], "reference")
    Wx = x if weight is None else weight @ x
    return U @ Wx / (x @ Wx)


def measured_growth_rate(t: ArrayLike, amplitude: ArrayLike, t_from: float | None = None) -> float:
    """The growth rate of an amplitude: the least-squares slope of log|a(t)| against t.

    Parameters
    ----------
    t : array_like
        The times (``Trajectory.t``).
    amplitude : array_like
        The amplitude a(t), one value per time (:func:`mode_amplitude`); zeros are left out.
    t_from : float, optional
        Fit only the times t ≥ ``t_from`` (to let a start that is not a pure mode settle).
        Default: all times.

    Returns
    -------
    float
        The slope s of the fit log|a| ≈ s·t + c.

    Raises
    ------
    InputError
        Fewer than two times (from ``t_from`` on) with a nonzero amplitude.

    Examples
    --------
    >>> import numpy as np
    >>> from meicp.dynamics import measured_growth_rate
    >>> t = np.linspace(0.0, 2.0, 21)
    >>> round(measured_growth_rate(t, 3.0 * np.exp(0.7 * t)), 12)
    0.7
    """
    t = np.asarray(t, dtype=np.float64)
    a = np.abs(np.asarray(amplitude, dtype=np.float64))
    keep = (a > 0) & (t >= (t[0] if t_from is None else t_from))
    if keep.sum() < 2:
        raise InputError("a growth rate needs at least two times with a nonzero amplitude.")
    return float(np.polyfit(t[keep], np.log(a[keep]), 1)[0])
