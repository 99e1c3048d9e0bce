"""Growth rates: of the θ-scheme for a mode of rate λ, and measured from a trajectory."""
from __future__ import annotations

import numpy as np

from .._errors import InputError
from ._integrator import Trajectory, dof_vector


def scheme_growth_rate(rate: float, dt: float, theta: float) -> float:
    """The growth rate the θ-scheme produces for a mode of continuous rate λ (any regime):
    log(ρ)/dt with ρ = (1 + (1 − θ)λdt)/(1 − θλdt); λ(1 + (λdt)²/12 + …) for θ = ½,
    λ(1 + λdt/2 + …) for θ = 1."""
    x = rate * dt
    return float(np.log((1.0 + (1.0 - theta) * x) / (1.0 - theta * x)) / dt)


def mode_amplitude(traj: Trajectory, mode, weight=None, reference=None) -> np.ndarray:
    """a(t) = xᵀW(u(t) − u_ref) / xᵀWx: the coordinate of u along the mode x (2n dofs), in the
    W inner product (default identity; the mass matrix gives the modal coordinate)."""
    x = dof_vector(mode, traj.u.shape[1], "mode")
    if reference is None:
        U = traj.u
    else:
        U = traj.u - dof_vector(reference, traj.u.shape[1], "reference")
    Wx = x if weight is None else weight @ x
    return U @ Wx / (x @ Wx)


def measured_growth_rate(t, amplitude, t_from: float | None = None) -> float:
    """Least-squares slope of log|a(t)| over t >= t_from (default: all times)."""
    t = np.asarray(t, dtype=np.float64)
    a = np.abs(np.asarray(amplitude, dtype=np.float64))
    keep = (a > 0) & (t >= (t[0] if t_from is None else t_from))
    if keep.sum() < 2:
        raise InputError("a growth rate needs at least two times with a nonzero amplitude.")
    return float(np.polyfit(t[keep], np.log(a[keep]), 1)[0])
