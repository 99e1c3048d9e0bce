"""Reproduce the seed paper's figures and print the first 8×8 block of its adjacency matrix.

    python examples/seed_figures.py [--out DIR]     (default meicp-out)

Figure 1A/1B: 16 random points, every pair within range, then the reduction to <= 8 bonds.
Figure 2A: two layers of materials A (dots) over B (squares), interface bonds in black.
Equation (4): the first 8×8 block of the 32×32 adjacency matrix A of the 16 points: diagonal
blocks P, Q, R, S whose traces are the numbers of bonds, zero blocks for unconnected pairs.
"""
import argparse
from pathlib import Path

import numpy as np

from meicp import plot, scenes
from meicp.assembly import degrees

ap = argparse.ArgumentParser(description=__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--out", default="meicp-out",
                help="folder for the figures (default meicp-out)")
out = Path(ap.parse_args().out)
cell = scenes.build("seed-quad4")
sixteen = scenes.build("seed-16")
layers = scenes.build("two-layer")

print("The 4-node cell (seed Figures 2B, 3): bonds (1-based)", (cell.bonds + 1).tolist())
np.set_printoptions(precision=4, suppress=True, linewidth=120)
print("its adjacency matrix A (8×8):\n", cell.adjacency.toarray())

A = sixteen.adjacency.toarray()
print(f"\n16 points: {len(sixteen.in_range_pairs)} pairs in range, {len(sixteen.bonds)} bonds "
      "after the "
      f"reduction; degrees {degrees(16, sixteen.bonds).tolist()}")
print("first 8×8 block of the 32×32 adjacency matrix (seed equation (4)):\n", A[:8, :8])
for i in range(4):
    for j in range(i + 1, 4):
        if not A[2 * i:2 * i + 2, 2 * j:2 * j + 2].any():
            print(f"nodes {i + 1} and {j + 1} are not bonded: their 2×2 block is zero")
traces = [A[2 * i, 2 * i] + A[2 * i + 1, 2 * i + 1] for i in range(4)]
print("traces of the diagonal blocks P, Q, R, S:", np.round(traces, 12).tolist(),
      "= numbers of bonds", degrees(16, sixteen.bonds)[:4].tolist())

# each figure function returns a matplotlib Figure (pass ax= to draw into your own); save_figure
# writes it
for fig, name in ((plot.figure1(sixteen), "seed-16-figure1.png"),
                  (plot.figure2(layers), "two-layer-figure2.png"),
                  (plot.spy(sixteen), "seed-16-adjacency-spy.png")):
    print("wrote", plot.save_figure(fig, out / name))
