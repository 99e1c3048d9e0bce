"""Growth rates from time integration, checked against the complementarity eigenvalue.

    python examples/growth_from_time_integration.py [--out meicp-out/dynamics] [--quick] [--no-gif]

For each regime an unstable scene (pre-stressed by shortening) is solved as an MEiCP; its largest
eigenvalue gives the growth rate λ (√μ in the elastic regime) and its eigenvector x a mode whose
contact set is consistent (x_C >= 0 where the body lifts off, w_C >= 0 where it presses).
Equation (1) is then integrated by meicp.dynamics.simulate from the equilibrium u = 0 plus
ε·x (and, with inertia, the velocity λ·ε·x of the growing mode), for a sequence of time steps.
The measured growth rate of the mode amplitude is compared with λ, and with the rate the scheme
itself must produce, log((1 + (1 − θ)λdt)/(1 − θλdt))/dt. Further runs: the elastic scene from
rest (u0 = ε·x, v0 = 0) and from a random perturbation in the cone, and the same scene without
shortening (stable: the perturbation does not grow). Writes the table (Markdown) to stdout and
the figures (growth on a log axis, a frame sequence and a GIF of the deforming mesh) to --out.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import meicp
from meicp import dynamics as dyn
from meicp import plot, scenes
from meicp._polish import polish
from meicp._text import table

EPS = 1e-6
#: (label, scene name, parameters, λ·dt sequence or fixed dt sequence, run length in 1/λ)
CASES = [
    ("elastic", "lattice", dict(nx=20, ny=3, shortening=0.4, lid=False, regime="elastic"),
     dict(lam_dt=(0.8, 0.4, 0.2, 0.1)), 10.0),
    ("visco-elastic", "lattice",
     dict(nx=12, ny=2, shortening=0.4, lid=False, regime="visco-elastic"),
     dict(lam_dt=(0.8, 0.4, 0.2, 0.1)), 10.0),
    # the seed's 16 points, base and lid; the contact-free instability (rate 45) is 150× faster
    # than the contact mode, and it bounds the step (dt < 1/45) for a convex QP
    ("viscous", "seed-16", dict(shortening=0.3, regime="viscous"),
     dict(dt=(0.02, 0.01, 0.005, 0.0025)), 6.0),
]


def mode_of(name, params):
    scene = scenes.build(name, **params)
    problem = scene.problem()
    sol = meicp.solve(problem)
    lam = scene.growth_rate(sol)
    if not (sol.success and lam > 0):
        raise SystemExit(f"{name} {params}: expected an unstable scene, got {sol}")
    xc = sol.x[problem.comp_idx]
    return scene, sol, lam, scene.expand(sol.x), int((xc > 1e-9).sum()), xc.size


def weight(scene):
    return scene.viscosity if scene.regime == "viscous" else scene.mass


def run_case(label, name, params, steps, length, quick):
    scene, sol, lam, x, lifted, n_contact = mode_of(name, params)
    dts = (np.array(steps["lam_dt"]) / lam) if "lam_dt" in steps else np.array(steps["dt"])
    if quick:
        dts = dts[:2]
    rows, curves, last_err, checks = [], [], None, []
    for dt in dts:
        v0 = None if scene.regime == "viscous" else lam * EPS * x
        t0 = time.perf_counter()
        tr = dyn.simulate(scene, EPS * x, v0, length / lam, dt)
        seconds = time.perf_counter() - t0
        a = dyn.mode_amplitude(tr, x, weight(scene))
        rate = dyn.measured_growth_rate(tr.t, a)
        err = (rate - lam) / lam
        rows.append({"regime": label, "scene": f"{name} ({scene.boundary.n_kept} dofs, "
                                               f"{lifted}/{n_contact} contact dofs lift)",
                     "scheme": tr.scheme.split(" (")[0], "dt": dt, "λ·dt": lam * dt,
                     "steps": tr.steps,
                     "measured rate": rate, "predicted λ": lam, "relative error": err,
                     "observed order": (np.log2(last_err / err) if last_err else ""),
                     "scheme's rate − measured": dyn.scheme_growth_rate(lam, dt, tr.theta) - rate,
                     "QP solves": tr.qp_solves, "seconds": seconds})
        checks.append(min(tr.gap().min(), tr.normal_reaction().min()))
        last_err = err
        curves.append(dict(t=tr.t, amplitude=a, label=f"{label}, dt = {dt:.3g}"))
    return scene, sol, lam, x, rows, curves, tr, min(checks)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="meicp-out/dynamics", help="folder for the figures")
    ap.add_argument("--quick", action="store_true", help="two time steps per regime")
    ap.add_argument("--no-gif", action="store_true", help="skip the animation")
    args = ap.parse_args(argv)
    out = Path(args.out)

    all_rows, figures, worst = [], [], np.inf
    for label, name, params, steps, length in CASES:
        scene, sol, lam, x, rows, curves, tr, check = run_case(label, name, params, steps,
                                                               length, args.quick)
        all_rows += rows
        worst = min(worst, check)
        fig = plot.plot_growth(curves, rate=lam, eps=EPS,
                               title=f"{label}: {name}, mode amplitude against ε·e^(λt)")
        figures.append(plot.save_figure(fig, out / f"growth-{label}.png"))
        if label == "elastic":
            elastic = (scene, sol, lam, x, tr)
    columns = ["regime", "scene", "scheme", "dt", "λ·dt", "steps", "measured rate", "predicted λ",
               "relative error", "observed order", "scheme's rate − measured"]
    print(table(all_rows, columns))
    print(f"\nsmallest gap sign·u_C or reaction sign·R_C over every run and step: {worst:.3g} (>= "
          "0: no "
          f"penetration, no tension); Clarabel calls per run: "
          f"{sorted({r['QP solves'] for r in all_rows})}, wall time per run "
          f"{min(r['seconds'] for r in all_rows):.2f}-{max(r['seconds'] for r in all_rows):.2f} s")

    # the elastic scene: from rest, from a random perturbation, and without shortening
    scene, sol, lam, x, tr = elastic
    dt, T = 0.2 / lam, 14.0 / lam
    rest = dyn.simulate(scene, EPS * x, None, T, dt)
    a_rest = dyn.mode_amplitude(rest, x, scene.mass)
    rate_rest = dyn.measured_growth_rate(rest.t, a_rest, t_from=T / 2)
    b = scene.boundary
    z = np.random.default_rng(0).standard_normal(b.n_kept)
    z[~b.free_reduced] = np.abs(z[~b.free_reduced])            # in the cone: no penetration
    u_rand = EPS * b.expand(z) / np.linalg.norm(z)
    dt_rand = 0.05 / lam                                       # scheme error 2e-4: see the table
    rand = dyn.simulate(scene, u_rand, None, 3 * T, dt_rand)
    m_norm = np.sqrt(np.einsum("ij,ij->i", rand.u, (scene.mass @ rand.u.T).T))
    rate_rand = dyn.measured_growth_rate(rand.t, m_norm, t_from=2 * T)
    # where did it go? polish its final shape into a complementarity eigenpair of the scene
    problem = scene.problem()
    z_end = b.sign * rand.u[-1, b.kept]
    mu_end = float(z_end @ (problem.A @ z_end) / (z_end @ (problem.B @ z_end)))
    polished = polish(problem, mu_end, z_end)
    mu_pol, x_pol = polished[:2] if polished is not None else (mu_end, z_end)
    res_pol = meicp.residual(problem, mu_pol, x_pol)
    stable_params = {**CASES[0][2], "shortening": 0.0}
    stable_scene = scenes.build("lattice", **stable_params)
    stable_sol = meicp.solve(stable_scene.problem())
    xs = stable_scene.expand(stable_sol.x)
    stable = dyn.simulate(stable_scene, EPS * xs, None, 2 * T, dt)
    K = stable_scene.stiffness
    k_norm = np.sqrt(np.einsum("ij,ij->i", stable.u, (K @ stable.u.T).T))
    print(f"\nelastic {scene.name}, λ = {lam:.6g}, dt = {dt:.4g}:")
    print(f"  from rest (u0 = ε·x, v0 = 0): rate over the second half {rate_rest:.6g} "
          f"(relative error {(rate_rest - lam) / lam:.2e})")
    print(f"  from a random perturbation in the cone (dt = {dt_rand:.4g}): M-norm rate over the "
          "last "
          f"third {rate_rand:.6g} (relative to λ {(rate_rand - lam) / lam:.2e}). Its final shape, "
          f"polished, is another complementarity eigenpair, μ = {mu_pol:.6g} (residual "
          f"{res_pol:.1e}; "
          f"the largest is μ = {sol.lam:.6g}): √μ = {np.sqrt(mu_pol):.6g}, measured/√μ − 1 = "
          f"{rate_rand / np.sqrt(mu_pol) - 1:.1e}")
    print(f"  without shortening (stable, largest μ = {stable_sol.lam:.4g} < 0): K-norm of the "
          f"perturbation at most {k_norm.max() / k_norm[0]:.12f} × its start")
    fig = plot.plot_growth(
        [dict(t=tr.t, amplitude=dyn.mode_amplitude(tr, x, scene.mass),
              label="mode + growing velocity"),
         dict(t=rest.t, amplitude=a_rest, label="mode, from rest"),
         dict(t=rand.t, amplitude=m_norm, label="random perturbation (M-norm)"),
         dict(t=stable.t,
              amplitude=np.sqrt(np.einsum("ij,ij->i", stable.u,
                                          (stable_scene.mass @ stable.u.T).T)),
              label="no shortening: stable (M-norm)")],
        rate=lam, eps=EPS, deviation=False,
        title=f"elastic {scene.name}: growth from several starts (λ = {lam:.4g})")
    figures.append(plot.save_figure(fig, out / "growth-elastic-starts.png"))
    fig = plot.plot_frames(scene, tr, frames=6,
                           title=f"{scene.name}, elastic, shortening 0.4: the mode grows "
                                 f"(one magnification for all frames)")
    figures.append(plot.save_figure(fig, out / "frames-elastic.png"))
    if not args.no_gif:
        plot.animate(scene, tr, out / "mesh-elastic.gif", frames=40)
        figures.append(out / "mesh-elastic.gif")
    print(f"\nfigures written to {out.resolve()}:")
    for p in figures:
        print(f"  {p}")


if __name__ == "__main__":
    main()
