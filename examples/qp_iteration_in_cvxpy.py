"""The MEiCP as a sequence of convex QPs, written in CVXPY: a walk-through.

    python examples/qp_iteration_in_cvxpy.py [--out DIR]     (default meicp-out)

Problem: find λ and x ≠ 0 with w = λBx − Ax, w_F = 0, 0 ≤ x_C ⟂ w_C ≥ 0 (A symmetric, B SPD).
Idea (formulations/qp.md): pick σ above every eigenvalue of the pencil (A, B), so that
H = σB − A is positive definite, and repeat

    x_{k+1} = argmin  ½ xᵀHx − xᵀ(B x_k)   subject to  x_C ≥ 0.

A direction that this step keeps (x_{k+1} = c·x_k) is a solution, with λ = σ − 1/c.
The library's methods 'cvxpy' and 'clarabel' run this iteration (plus a shift that follows the
Rayleigh quotient and a line search); the last part checks that they take the same steps.
"""
import argparse
from pathlib import Path

import cvxpy as cp
import numpy as np

import meicp
from meicp import plot, scenes
from meicp._formulations import qp, qp_cvxpy
from meicp._linalg import largest_eigpair

ap = argparse.ArgumentParser(description=__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--out", default="meicp-out",
                help="folder for the figure of the iteration (default meicp-out)")
out = Path(ap.parse_args().out)

# 1. A small problem: the seed's 16 points, unilateral vibration modes (A = −K, B = M);
#    22 free dofs and 7 contact dofs (base and lid).
problem = scenes.build("seed-16").problem()
A, B, C = problem.A, problem.B, problem.comp_idx
print(problem)

# 2. The shift: the QP is convex exactly when σ > λ_max(A, B); just above it converges fastest.
lam_max, v_max, _ = largest_eigpair(A, B)
sigma = lam_max + 1e-3 * (abs(lam_max) + problem.norm_A / problem.norm_B)
# Scaled to unit size (the direction of the minimiser, all the iteration uses, is unchanged), so
# that the interior point method's tolerances act as relative ones: unscaled, this problem's
# ‖A‖ ≈ 1500 leaves the steps accurate to ~1e-7 only and the iteration stalls there.
h_scale, b_scale = problem.norm_A + abs(sigma) * problem.norm_B, problem.norm_B
H = (sigma * B - A).tocsc() / h_scale
print(f"λ_max(A, B) = {lam_max:.6g}, σ = {sigma:.6g}")

# 3. One CVXPY model for every step: the iterate enters through a Parameter, affinely, so the
#    problem is DPP and CVXPY compiles it once; later solves only substitute the new value.
x = cp.Variable(problem.n)
b = cp.Parameter(problem.n)                       # b = B x_k (scaled)
step = cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(H)) - b @ x), [x[C] >= 0])
print("DPP:", step.is_dpp())

# 4. The iteration from the projected top eigenvector.
xk = np.maximum(v_max, 0.0) if v_max[C].sum() >= 0 else np.maximum(-v_max, 0.0)
xk[problem.free_idx] = (v_max if v_max[C].sum() >= 0 else -v_max)[problem.free_idx]
xk /= np.linalg.norm(xk)
history = []                                      # (step, residual) of the iteration written here
for k in range(1, 61):
    b.value = B @ xk / b_scale
    step.solve(solver=cp.CLARABEL, warm_start=True, presolve_enable=False,
               tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    x_next = x.value * b_scale / h_scale          # the unscaled minimiser
    c = (x_next @ xk) / (xk @ xk)                 # x_next ≈ c·x_k near a fixed point
    x_next = x_next / np.linalg.norm(x_next)
    lam = (x_next @ (A @ x_next)) / (x_next @ (B @ x_next))   # Rayleigh quotient
    res = meicp.residual(problem, lam, x_next)
    history.append((k, res))
    if k % 5 == 0 or res < 1e-9:
        print(f"step {k:2d}: λ = {lam:.10f}   σ − 1/c = {sigma - 1 / c:.10f}   "
              f"residual = {res:.1e}")
    xk = x_next
    if res < 1e-9:
        break

# 5. The same iteration in the library: method 'cvxpy' (this model, plus the Rayleigh-quotient
#    shift and the line search) and method 'clarabel' (Clarabel called directly).
direct = qp.run(problem, tol=1e-9, record=True)
modelled = qp_cvxpy.run(problem, tol=1e-9, record=True)
gap = np.abs(direct.extras["iterates"] - modelled.extras["iterates"]).max()
print(f"\n'clarabel': {direct.nit} QPs, λ = {direct.lam:.12f}, "
      f"{direct.extras['seconds_per_qp'] * 1e3:.2f} ms per QP")
print(f"'cvxpy':    {modelled.nit} QPs, λ = {modelled.lam:.12f}, "
      f"{modelled.extras['seconds_per_qp'] * 1e3:.2f} ms per QP "
      f"(+ {modelled.stats.setup_seconds:.2f} s to compile)")
print(f"largest difference between their iterates: {gap:.1e}")

# 6. meicp.solve judges every result with the one residual and polishes it on its face.
sol = meicp.solve(problem, method="cvxpy")
print(sol)

# 7. The residual of each step: the iteration written here and method 'clarabel' (its iterates,
#    judged by the same residual), before the polish that ends the library's solve.
fig, (ax,) = plot.new_axes(None, figsize=(9, 4))
steps, residuals = np.array(history).T
ax.semilogy(steps, residuals, "o-", ms=3, label="the CVXPY iteration written here")
library = [meicp.residual(problem, problem.rayleigh(x_k), x_k) for x_k in direct.extras["iterates"]]
ax.semilogy(np.arange(len(library)), library, "s--", ms=3,
            label="method 'clarabel' (its iterates, before the polish)")
ax.axhline(1e-9, color="0.5", lw=0.8, ls=":", label="the tolerance of this walk-through (1e-9)")
ax.set_xlabel("QP step k (count)")
ax.set_ylabel("residual of (λ_k, x_k) (scale-free)")
plot.legend_beside(ax)
ax.set_title(f"{problem.name}: the QP iteration converges linearly", fontsize=9)
print("wrote", plot.save_figure(fig, out / "qp-iteration.png"))
