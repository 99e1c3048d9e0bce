"""Time evolution of equation (1) with unilateral contact, and growth rates checked against λ.

    traj = meicp.dynamics.simulate(scene, u0, v0, t_end, dt)
    traj.t  (nt,)      traj.u  (nt, 2n)  over all dofs in the seed's order (u1x, u1y, u2x, ...)

One module per concern: :mod:`._integrator` (the θ-method and :func:`simulate`, with the scheme
and its energy law in its docstring), :mod:`._contact` (each step's convex QP over the contact
cone), :mod:`._growth` (the scheme's growth rate for a mode and the rate measured from a
trajectory). The figures of a trajectory are in meicp.plot (``plot_growth``, ``plot_frames``,
``animate``).
"""
from ._contact import ContactQP
from ._growth import measured_growth_rate, mode_amplitude, scheme_growth_rate
from ._integrator import Trajectory, simulate

__all__ = ["ContactQP", "Trajectory", "measured_growth_rate", "mode_amplitude",
           "scheme_growth_rate",
           "simulate"]
