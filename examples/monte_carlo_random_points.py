"""Monte Carlo over random point sets: how often does a compressed random body buckle?

    python examples/monte_carlo_random_points.py [--samples 300] [--shortenings 0 0.05 0.1 0.2]
                                                  [OUT_DIR]

Each sample is the seed's 16-point body (scene "seed-16": 16 random points in the unit square,
bonded within 0.6, pinned, on a guide, on a base and under a lid) drawn from its own seed, in the
elastic regime under pure shear. Its problem is MEiCP(A = −K − G, B = M) with μ = λ², and a
growing mode (buckling) is a solution with μ > 0. Every sample at every shortening is solved in
one ``meicp.solve_batch`` call, each answer judged by the one residual; the figure shows the
share of samples with μ > 0 against the shortening, and the spread of μ at the largest one.

spg answers with the largest μ its start set finds; a few samples are checked against the exact
spectrum (meicp.spectrum, every face) at the end. For a proof per sample use meicp.stability.
"""
import argparse
import time
from pathlib import Path

import numpy as np

import meicp
from meicp import plot, scenes

ap = argparse.ArgumentParser(description=__doc__,
                             formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("--out", default="meicp-out", help="folder for the figure (default meicp-out)")
ap.add_argument("--samples", type=int, default=300, help="random point sets per shortening")
ap.add_argument("--shortenings", type=float, nargs="+", default=[0.0, 0.05, 0.1, 0.15, 0.2])
args = ap.parse_args()
out = Path(args.out)

# 1. the problems: every sample at every shortening (assembly is most of the time here)
t = time.perf_counter()
problems = [scenes.build("seed-16", seed=k, shortening=s).problem()
            for s in args.shortenings for k in range(args.samples)]
built = time.perf_counter() - t
print(f"1. {len(problems)} problems of n = {problems[0].n} built in {built:.1f} s")

# 2. all of them at once; spg is what "auto" would use beyond enumeration's small sizes
t, cpu = time.perf_counter(), time.process_time()
sols = meicp.solve_batch(problems, method="spg")
solved, cpu = time.perf_counter() - t, time.process_time() - cpu
assert all(s.success for s in sols), "every answer is judged: residual <= tol"
print(f"2. solve_batch: {solved:.2f} s ({cpu:.2f} s of CPU), {1e3 * solved / len(sols):.2f} ms "
      f"per problem, largest residual {max(s.residual for s in sols):.1e}")

# 3. the share of buckling samples (μ above round-off) at each shortening
mu = np.array([s.lam for s in sols]).reshape(len(args.shortenings), args.samples)
scale = np.array([p.norm_A / p.norm_B for p in problems]).reshape(mu.shape)
buckles = mu > 1e-9 * scale
share = buckles.mean(axis=1)
err = np.sqrt(share * (1 - share) / args.samples)
for s, f, e in zip(args.shortenings, share, err):
    print(f"   shortening {s:5.3f}: {f:6.1%} ± {e:.1%} of the samples buckle")

# 4. a few answers against every solution (exact face enumeration)
checked = range(0, len(problems), max(1, len(problems) // 10))
top = sum(abs(sols[k].lam - meicp.spectrum(problems[k])[-1].lam) <= 1e-8 * (1 + abs(sols[k].lam))
          for k in checked)
print(f"4. spg found the largest μ on {top} of {len(checked)} samples checked exactly")

# 5. the figure
from matplotlib.figure import Figure  # noqa: E402  (only this step draws)

fig = Figure(figsize=(10, 4), layout="tight")
left, right = fig.subplots(1, 2)
left.errorbar(args.shortenings, 100 * share, yerr=100 * err, fmt="o-", capsize=3,
              label=f"{args.samples} random point sets each (±1 standard error)")
left.set_xlabel("pure-shear shortening (dimensionless)")
left.set_ylabel("samples with a growing mode μ > 0 (%)")
left.set_ylim(0, 100)
left.grid(True, alpha=0.3)
left.legend(loc="upper left")
left.set_title("Share of random 16-point bodies that buckle")
right.hist(mu[-1], bins=40, color="C1", label=f"shortening {args.shortenings[-1]:g}")
right.axvline(0.0, color="k", lw=0.8, label="μ = 0: neutral")
right.set_xlabel("largest μ = λ² found (units of k/m; elastic regime)")
right.set_ylabel("number of samples")
right.grid(True, alpha=0.3)
right.legend()
right.set_title("Spread of the largest μ")
print("5. wrote", plot.save_figure(fig, out / "monte-carlo-buckling.png"))
