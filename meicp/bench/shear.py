"""Folding and boudinage in the same direction: a layer under simple shear, on the lattice.

    python -m meicp.bench.physics shear --out DIR [--quick]

writes, in DIR:

- ``shear-phase.csv`` and ``shear-phase.png``: the (θ, n) phase diagram of a layer (effective
  contrast R₀ = 100 at the matrix's strain rate, Newtonian matrix) at angles θ to the shear
  plane and layer stress exponents n, with a verdict at every point (stable, folding or
  boudinage: the kind of the fastest growing lattice mode, meicp.physics.classify_mode) and
  the fastest mode's λ/h and d ln A/dt (units of γ̇);
- ``shear-sequence.csv``, ``shear-sequence.png`` and ``shear-sequence.gif``: one layer
  (θ₀ = 150°, n = 5) followed as γ grows, its orientation cot θ = cot θ₀ + γ, analysed at
  each increment at its current orientation and thickness (the kinematic approximation of
  meicp.physics._shear: no re-linearisation at the deformed configuration);
- ``shear.md``: the tables.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .. import physics
from .._rows import claim_folder, replace_csv
from .._text import header, row

OUTPUTS = ["shear-phase.csv", "shear-phase.png", "shear-sequence.csv", "shear-sequence.png",
           "shear-sequence.gif", "shear.md"]
ANGLES = tuple(np.arange(7.5, 180.0, 7.5))
EXPONENTS = (1.0, 2.0, 3.0, 4.0, 5.0)
CONTRAST = 100.0
ANGLE0, SEQUENCE_EXPONENT = 150.0, 5.0
STRAINS = tuple(np.round(np.arange(0.0, 8.0001, 0.1), 6))


def _point_row(p: physics.ShearPoint) -> dict:
    return dict(angle=p.base.angle, layer_exponent=p.stress_exponent,
                stretching=round(p.base.stretching, 6), field=p.base.loading,
                effective_contrast=round(p.base.viscosity_contrast, 4),
                tilt_degrees=round(p.base.tilt, 3), verdict=p.verdict, rate=p.rate,
                wavelength_over_thickness=p.wavelength_over_thickness, fold_rate=p.fold_rate,
                neck_rate=p.neck_rate)


def main(out, *, quick: bool = False, overwrite: bool = False) -> Path:
    """Run the phase diagram and the sequence into ``out`` (module docstring)."""
    from .. import plot
    out = claim_folder(out, OUTPUTS, overwrite)
    t0 = time.perf_counter()
    angles = ANGLES[::3] if quick else ANGLES
    exps = (1.0, 3.0) if quick else EXPONENTS
    strains = STRAINS[::8] if quick else STRAINS
    bar = tqdm(total=len(angles) * len(exps) + 2 * len(strains), unit="analysis",
               desc="simple shear", disable=not sys.stderr.isatty())
    points = []
    for n in exps:
        for a in angles:
            points.append(physics.shear_point(float(a), n, viscosity_contrast=CONTRAST))
            bar.update()
    phase_rows = [_point_row(p) for p in points]
    replace_csv(phase_rows, out / "shear-phase.csv", list(phase_rows[0]))
    plot.save_figure(plot.shear_phase_diagram(points), out / "shear-phase.png")
    t_phase = time.perf_counter() - t0
    steps = []
    for g in strains:
        angle = float(physics.layer_orientation(ANGLE0, g))
        steps.append(physics.ShearStep(float(g), angle,
                                       float(1.0 / physics.layer_stretch(ANGLE0, g)),
                                       physics.shear_point(angle, SEQUENCE_EXPONENT,
                                                           viscosity_contrast=CONTRAST)))
        bar.update()
    stretch = physics.layer_stretch(ANGLE0, np.array([s.shear_strain for s in steps]))
    fold0 = steps[0].point.wavelength_over_thickness
    necks = [i for i, s in enumerate(steps) if s.point.base.loading == physics.EXTENSION
             and np.isfinite(s.point.wavelength_over_thickness)]
    best = max(necks, key=lambda i: steps[i].point.neck_rate)
    neck0 = steps[best].point.wavelength_over_thickness / stretch[best] ** 2
    amps = physics.track_amplitudes(steps, ANGLE0, fold0, neck0, viscosity_contrast=CONTRAST)
    bar.update(len(strains))
    bar.close()
    seq_rows = [dict(shear_strain=s.shear_strain, angle=round(s.angle, 4),
                     thickness=round(s.thickness, 5), **{k: v for k, v in _point_row(s.point)
                                                         .items() if k != "angle"},
                     followed_fold_wavelength=amps.fold_wavelength[i],
                     followed_fold_rate=amps.fold_rate[i],
                     followed_fold_log_amplitude=amps.fold_log_amplitude[i],
                     followed_neck_wavelength=amps.neck_wavelength[i],
                     followed_neck_rate=amps.neck_rate[i],
                     followed_neck_log_amplitude=amps.neck_log_amplitude[i])
                for i, s in enumerate(steps)]
    replace_csv(seq_rows, out / "shear-sequence.csv", list(seq_rows[0]))
    plot.save_figure(plot.shear_sequence(steps, amps), out / "shear-sequence.png")
    plot.animate_shear(steps, amps, out / "shear-sequence.gif")
    seconds = time.perf_counter() - t0
    command = "python -m meicp.bench.physics shear --out DIR" + (" --quick" if quick else "")
    counts = {k: sum(p.verdict == k for p in points) for k in ("folding", "boudinage", "stable",
                                                              "other")}
    cols = ["angle", "layer_exponent", "field", "effective_contrast", "tilt_degrees", "verdict",
            "rate", "wavelength_over_thickness", "fold_rate", "neck_rate"]
    seq_cols = ["shear_strain", "angle", "thickness", "field", "verdict", "rate",
                "wavelength_over_thickness", "followed_fold_rate", "followed_fold_log_amplitude",
                "followed_neck_rate", "followed_neck_log_amplitude"]

    def md(rows, columns):
        return "\n".join([header(columns)] + [row([f"{r[c]:.4g}" if isinstance(r[c], float)
                                                   else str(r[c]) for c in columns])
                                              for r in rows])
    first_neck = next((s.shear_strain for s in steps if s.point.verdict == "boudinage"),
                      math.nan)
    last_fold = max((s.shear_strain for s in steps if s.point.verdict == "folding"),
                    default=math.nan)
    text = [f"`{command}` ({seconds:.0f} s: the phase diagram {t_phase:.0f} s)\n",
            f"Phase diagram: {len(points)} points, R₀ = {CONTRAST:g}, Newtonian matrix: "
            + ", ".join(f"{v} {k}" for k, v in counts.items() if v) + ".\n",
            md(phase_rows, cols),
            f"\nSequence: θ₀ = {ANGLE0:g}°, n = {SEQUENCE_EXPONENT:g}; folding up to γ = "
            f"{last_fold:.2f}, boudinage from γ = {first_neck:.2f} (θ = 90° at γ = "
            f"{1 / math.tan(math.radians(180 - ANGLE0)):.3f}).\n",
            md(seq_rows, seq_cols)]
    (out / "shear.md").write_text("\n".join(text) + "\n")
    print("\n".join(text[:2] + text[3:4]))
    print(f"shear: {len(points)} points and {len(steps)} increments in {seconds:.0f} s; in {out}")
    return out
