"""Folding and boudinage of a competent layer in a soft matrix: a teaching walk-through.

    python examples/folding_and_boudinage.py [--out DIR] [--no-progress]

It takes minutes on the project's shared 2-core machine (README), most of it the bisection (one
verdict per step, on which the bar moves) and the continuum growth rates of step 6;
docs/tutorials/folding-and-boudinage.md is a one-minute version on a narrower layer.

1. The "layer-in-matrix" scene (Kelvin–Voigt bonds, a layer 100× stiffer and 1000× more viscous
   than the matrix, between a rigid base and lid) is stable at rest and folds past a critical
   layer-parallel shortening, found by bisection and checked against the buckling EiCP.
2. The fastest mode past it, classified from the eigenvector (folding: w dominant, one sign
   change per half wavelength), drawn over the mesh.
3. Extension and simple shear: what they do to the same body.
4. The three regimes on a small copy of the scene: one threshold, three growth rates.
5. The viscous limit: Biot's fold growth-rate curve of the seed's bond model, its maximum and
   how it moves with the viscosity contrast (theory: L_d ∝ c^(1/3)).
6. Quantitatively: the continuum model (calibrated bonds, the area-rate term, the base stress on
   the perturbed interfaces) against Fletcher's thick plate, where the seed's model is 20-30 %
   off; a power-law layer necks in extension (boudinage), a Newtonian one does not.
7. Simple shear: a layer folds in the shortening field and necks in the extension field, and
   one layer turns from the one into the other as γ grows.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from tqdm import tqdm

import meicp
import meicp.scenes
from meicp import physics, plot
from meicp._text import growth_text

#: the bar's steps: the bisection's evaluations (about BISECTION_STEPS; one step each, so that
#: the bar moves while it runs); 2 modes; 4 loads + 2 buckling EiCPs; 1 + 2×3 solves; 2 curves;
#: 4 continuum rates + 1 neck mode; 4 shear points + 1 sequence
BISECTION_STEPS = 16
AFTER_BISECTION = 2 + 6 + 7 + 2 + 5 + 5
STEPS = BISECTION_STEPS + AFTER_BISECTION
bar = tqdm(disable=True)                        # replaced by the real bar when run as a script


def line(text=""):
    bar.write(text)                             # above the progress bar, never through it


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    line("1. Critical shortening of layer-in-matrix (default parameters)")
    line(meicp.scenes.describe("layer-in-matrix").splitlines()[0])
    t = time.perf_counter()

    def layer_at(shortening):                   # the bisection's scenes: a bar step each
        if evaluations[0]:
            bar.update()
        evaluations[0] += 1
        bar.set_postfix_str(f"bisection at s = {shortening:.5f}")
        return meicp.scenes.build("layer-in-matrix", shortening=shortening)
    evaluations = [0]
    crit = physics.critical_shortening(layer_at, rtol=1e-3)
    bar.set_postfix_str("")
    bar.update()
    bar.total = bar.n + AFTER_BISECTION         # the bisection took as many steps as it took
    bar.refresh()
    line(f"   bisection: {crit}  ({time.perf_counter() - t:.1f} s)")
    for s, lam in crit.evaluations:
        line(f"     s = {s:.5f}  largest λ = {lam:+.5f}  {'unstable' if lam >= 0 else 'stable'}")
    line(f"   buckling EiCP (A = −G₁, B = K_e): s_cr = "
         f"{physics.critical_shortening_eicp('layer-in-matrix'):.5f}")

    line("\n2. The modes at rest and past the threshold")
    for s in (0.0, 1.25 * crit.value):
        scene = meicp.scenes.build("layer-in-matrix", shortening=s)
        sol = meicp.solve(scene.problem())
        shape = physics.classify_mode(scene, sol.x)
        rate = scene.growth_rate(sol)
        bar.update()
        line(f"   s = {s:.4f}: largest λ = {sol.lam:+.5f} (residual {sol.residual:.1e}), "
             f"growth rate {growth_text(rate, 4)}; {shape}")
        fig = plot.layer_mode(scene, sol.x, shape,
                              title=f"layer-in-matrix, shortening {s:.4f}: λ = {sol.lam:+.4f}")
        path = plot.save_figure(fig, out / f"layer-in-matrix-s{s:.3f}.png")
        line(f"   figure: {path}")

    line("\n3. Extension and simple shear")
    for load in (dict(extension=0.1), dict(extension=0.3), dict(shear=0.2), dict(shear=0.5)):
        scene = meicp.scenes.build("layer-in-matrix", **load)
        sol = meicp.solve(scene.problem())
        shape = physics.classify_mode(scene, sol.x)
        phase = shape.kind if sol.lam >= 0 else "stable"
        bar.update()
        line(f"   {load}: largest λ = {sol.lam:+.5f} → {phase} (leading mode: {shape.kind})")
    line("   Extension never gives boudinage here: with linear (Newtonian / Hookean) bonds a "
         "stretched\n"
         "   layer is stabilised; pinch-and-swell needs a softening or power-law rheology.")
    # by the buckling EiCP: bisection would need every stable sheared state solved to 1e-10,
    # and on some (γ ≈ 0.1–0.25) the leading modes are nearly degenerate and spg stalls near
    # residual 1e-8 (see the report)
    for parameter in ("shear", "extension"):
        value = physics.critical_shortening_eicp("layer-in-matrix", parameter=parameter)
        bar.update()
        line(f"   critical {parameter}: {value:.4f} (buckling EiCP)")
    line("   (simple shear folds the layer once γ ≈ 0.29: its shortening axis is at 45° to the "
         "layer;\n"
         "   the critical extension lies far outside the small-strain range)")

    line("\n4. The three regimes on a small copy (nx = 6, 2 + 2 + 2 rows; |C| = 8)")
    small = dict(nx=6, rows_below=2, rows_above=2)
    s_small = physics.critical_shortening_eicp("layer-in-matrix", **small)
    bar.update()
    line(f"   critical shortening {s_small:.5f}, the same in every regime")
    for s in (0.8 * s_small, 1.5 * s_small):
        rates = []
        for regime in ("elastic", "viscous", "visco-elastic"):
            scene = meicp.scenes.build("layer-in-matrix", shortening=s, regime=regime, **small)
            method = "enumerate" if regime == "visco-elastic" else "auto"
            sol = meicp.solve(scene.problem(), method=method)
            bar.update()
            rates.append(f"{regime} λ = {sol.lam:+.4g} (growth rate "
                         f"{growth_text(scene.growth_rate(sol), 4)})")
        line(f"   s = {s:.4f}: " + "; ".join(rates))

    line("\n5. Viscous limit: Biot's growth-rate curve of a viscous layer (2 rows) in a viscous "
         "matrix")
    curves = []
    for c, wl, rows in ((100, range(10, 60, 2), 16), (1000, range(24, 110, 4), 24)):
        curve = physics.fold_growth_curve(wl, viscosity_contrast=c, rows_matrix=rows)
        bar.update()
        h_eff = curve.dominant_wavelength / physics.biot_dominant_wavelength(1.0, c)
        line(f"   c = {c}: lattice L_d = {curve.dominant_wavelength:.1f}, q_max = "
             f"{curve.largest_rate:.2f}·ε̇; Biot's L_d = 2πh(c/6)^(1/3) matches for h = {h_eff:.2f}")
        curves.append((c, curve, h_eff))
    fig = biot_figure(curves)
    line(f"   figure: {plot.save_figure(fig, out / 'biot-growth-curves.png')}")

    line("\n6. Quantitatively: the continuum model against the theory (FOLDER's q: "
         "d ln A/dt = ±(1 + q)·ε̇)")
    for R, w in ((100.0, 16.0), (25.0, 10.0)):
        seed_model = physics.layer_growth_rate(w, R, model="bonds", rows_across_layer=8,
                                               matrix_depth=1.5)
        cont = physics.layer_growth_rate(w, R, rows_across_layer=8, matrix_depth=1.5)
        theory = float(physics.growth_rate(w, R))
        bar.update()
        line(f"   R = {R:g}, λ = {w:g}h: Fletcher q = {theory:.3f}; continuum lattice "
             f"{cont.q:.3f} ({cont.q / theory - 1:+.2%}); the seed's bonds {seed_model.q:.3f} "
             f"({seed_model.q / theory - 1:+.1%})")
    for n in (1.0, 3.0):
        d = physics.dominant_wavelength(100.0, loading="extension", layer_exponent=n)
        g = physics.layer_growth_rate(d.wavelength_over_thickness, 100.0, loading="extension",
                                      layer_exponent=n, rows_across_layer=8, matrix_depth=1.5)
        bar.update()
        line(f"   extension, n = {n:g}, R = 100, λ = {d.wavelength_over_thickness:.3g}h: q = "
             f"{g.q:.3f} (theory {d.q:.3f}); the neck's d ln A/dt = {g.pinch:+.3f}·ε̇ → "
             f"{'boudinage' if g.growing else 'no neck grows'}")
    cell = meicp.scenes.build("fold-cell", model="continuum", wavelength=48, rows_layer=4,
                              rows_matrix=24, loading="extension", stress_exponent=(3.0, 1.0))
    neck = physics.layer_modes(cell)[0]
    shape = physics.classify_mode(cell, neck.x)
    bar.update()
    line(f"   the 2D cell's fastest mode in extension (n = 3): d ln A/dt = {neck.lam:+.3f}·ε̇, "
         f"{shape}")
    fig = plot.layer_mode(cell, neck.x, shape,
                          title=f"a power-law layer (n = 3) in extension: its neck, "
                                f"d ln A/dt = {neck.lam:+.3f}·ε̇")
    line(f"   figure: {plot.save_figure(fig, out / 'power-law-neck.png')}")

    line("\n7. Simple shear: a layer at θ to the shear plane (R₀ = 100, Newtonian matrix)")
    for angle, n in ((135.0, 1.0), (135.0, 3.0), (45.0, 1.0), (45.0, 3.0)):
        pt = physics.shear_point(angle, n, rows_across_layer=4)
        bar.update()
        line(f"   θ = {angle:g}° ({pt.base.loading} field), n = {n:g}: {pt.verdict}, fastest "
             f"d ln A/dt = {pt.rate:+.3f}·γ̇ at λ = {pt.wavelength_over_thickness:.3g}h")
    steps = physics.shear_sequence(150.0, [0.0, 1.0, 2.5, 4.0], 5.0, rows_across_layer=4)
    bar.update()
    line("   one layer from θ₀ = 150° (n = 5): " + "; ".join(
        f"γ = {s.shear_strain:g}, θ = {s.angle:.0f}°: {s.point.verdict}" for s in steps))
    line("   (the whole diagram and the sequence: python -m meicp.bench.physics shear --out DIR)")


def biot_figure(curves):
    """The lattice's growth-rate curves against Biot's thin-plate theory: ``curves`` holds
    (viscosity contrast, meicp.physics fold growth curve, effective thickness h)."""
    fig, (ax,) = plot.new_axes(None, figsize=(8, 4.2))   # no pyplot: no backend needed
    for (c, curve, h_eff), colour in zip(curves, ("tab:blue", "tab:red", "tab:green")):
        ax.plot(curve.wavelengths, curve.rates, "o-", ms=3, color=colour,
                label=f"lattice, contrast c = {c}")
        theory = physics.biot_growth_rate(curve.wavelengths, h_eff, c)
        ax.plot(curve.wavelengths, theory, "--", color=colour,
                label=f"Biot's thin plate, c = {c}, h = {h_eff:.2f}")
    ax.set_xlabel("fold wavelength (lattice spacings)")
    ax.set_ylabel("growth rate / shortening rate (ratio)")
    plot.legend_beside(ax)
    ax.set_title("viscous folding: growth rate against wavelength, lattice and theory",
                 fontsize=9)
    return fig


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="meicp-out/folding",
                    help="folder for the figures (default meicp-out/folding)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar (on stderr)")
    args = ap.parse_args()
    bar = tqdm(total=STEPS, unit="step", desc="folding and boudinage", disable=args.no_progress)
    with bar:
        main(Path(args.out))
