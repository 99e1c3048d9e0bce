"""From a handful of points to a verified eigenpair, one object at a time.

    python examples/from_points_to_eigenpair.py [--out DIR]     (default meicp-out)

1. points and materials   2. bonds (KD-tree, <= 8 per node)   3. the seed's adjacency matrix
4. stiffness K and mass M   5. boundary conditions: fixed, free and contact dofs
6. the canonical MEiCP(A = −K, B = M, F)   7. solve, and check the answer by the residual alone
8. the mode drawn over the mesh
"""
import argparse
from pathlib import Path

import numpy as np

import meicp
from meicp import plot
from meicp.assembly import (
                             Boundary,
                             adjacency_matrix,
                             bonds,
                             canonical_problem,
                             dof,
                             jittered_lattice,
                             mass_matrix,
                             point_masses,
                             stiffness_matrix,
)
from meicp.scenes import Scene

ap = argparse.ArgumentParser(description=__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--out", default="meicp-out",
                help="folder for the figures (default meicp-out)")
out = Path(ap.parse_args().out)
np.set_printoptions(precision=3, suppress=True, linewidth=110)

# 1. six points in two rows, one material (label 0 = A)
points = jittered_lattice(3, 2, spacing=1.0, jitter=0.1, seed=1)
labels = np.zeros(len(points), dtype=int)
print("1. points\n", points)

# 2. bonds: every pair closer than 1.5, then shortest first while both ends have < 8
b = bonds(points, radius=1.5)
print("2. bonds (i, j), 0-based:\n", b)

# 3. the seed's adjacency matrix: O = [[c², cs], [cs, s²]] per bond
Adj = adjacency_matrix(points, b)
print("3. adjacency matrix (12×12), symmetric:", abs(Adj - Adj.T).max() == 0, "\n", Adj.toarray())

# 4. stiffness (springs k = 1) and masses (density 1 × a³)
K = stiffness_matrix(points, b, 1.0)
M = mass_matrix(point_masses(points, labels, [1.0]))
print("4. K annihilates a rigid translation:", np.abs(K @ np.tile([1.0, 0.0], 6)).max())

# 5. point 0 pinned, point 2 on a vertical guide, point 1 rests on the base (u_y >= 0)
boundary = Boundary(len(points), fixed=[dof(0, "x"), dof(0, "y"), dof(2, "x")],
                    contact=[dof(1, "y")])
print("5.", boundary)

# 6. the elastic regime: (λ²M + K)v = w, i.e. MEiCP(A = −K, B = M) with eigenvalue μ = λ²
problem = canonical_problem("elastic", boundary, K, mass=M, name="six points")
print("6.", problem)

# 7. solve, then recompute the residual from (λ, x) alone
sol = meicp.solve(problem, method="auto")
print("7.", sol)
check = meicp.residual(problem, sol.lam, sol.x)
print(f"   residual recomputed: {check:.2e}; x_C = {sol.x[problem.comp_idx]}, w_C = "
      f"{sol.w[problem.comp_idx]}")
assert check <= 1e-10 and np.all(sol.x[problem.comp_idx] >= 0) \
    and np.all(sol.w[problem.comp_idx] >= -1e-12)
print(f"   μ = {sol.lam:.6g} < 0: stable, unilateral frequency ω = {np.sqrt(-sol.lam):.6g}")

# 8. the mode over the mesh (the Scene wrapper knows how to draw itself)
scene = Scene("six points", points, labels, 1.5, fixed=boundary.fixed, contact=boundary.contact)
print("8. wrote", plot.save_figure(plot.mode(scene, sol.x), out / "six-points-mode.png"))
