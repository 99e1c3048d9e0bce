"""The lattice's folding and necking growth rates against the continuum theory, one row per case.

    python -m meicp.bench.physics theory --out DIR [--rows 16] [--quick]

writes, in DIR:

- ``theory.csv``: one row per case, with the columns ``loading`` (shortening or extension),
  ``viscosity_contrast`` (R), ``layer_exponent``, ``matrix_exponent``,
  ``wavelength_over_thickness`` (λ/h), ``q_lattice`` (FOLDER's convention, dynamic part),
  ``q_theory``, ``rel_error``, ``rows_across_layer``, ``matrix_depth_over_wavelength``, and
  ``case`` (sweep, dominant, FOLDER check), ``tolerance``, ``passed``, ``growth_lattice`` and
  ``growth_theory`` (d ln A/dt in units of ε̇: (1 + q) in shortening, −(1 + q) in extension),
  ``grows`` (the lattice's mode grows), ``q_thin_plate`` (Biot; Fletcher 1974 for power-law
  layers), and for the dominant rows ``dominant_wavelength_theory``, ``q_max_theory`` and
  ``wavelength_rel_error``. The theory is Fletcher's (1977) thick plate for Newtonian
  folding, its necking counterpart (Johnson & Fletcher 1994), and the power-law thick plate of
  Fletcher (1974) and Smith (1977), all with an unbounded matrix (meicp.physics.growth_rate);
  the lattice's matrix is deepened until one more wavelength moves q by < 0.1 %.
- ``theory.md``: the summary per group, the calibration, the models with and without the
  continuum terms, the convergence in layer rows and matrix depth, the bounded matrix, and the
  full table; ``theory-*.csv`` for each of those tables.
- ``theory.png``: growth rate against λ/h, lattice points on the theory curves, per n and R.

Tolerances (FOLDER's own finite-element checks): 5 % Newtonian folding, 6 % power-law folding,
8 % necking. The lattice is the Bloch strip of the "fold-cell" scene with ``model="continuum"``
(meicp.physics.layer_growth_rate), which equals the fold cell of width λ/2.
"""
from __future__ import annotations

import logging
import math
import sys
import time
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .. import physics
from .._rows import RowWriter, claim_folder, replace_csv
from .._text import header, row
from ..assembly import AREA_RATE

log = logging.getLogger("meicp")

COLUMNS = ["loading", "viscosity_contrast", "layer_exponent", "matrix_exponent",
           "wavelength_over_thickness", "q_lattice", "q_theory", "rel_error",
           "rows_across_layer", "matrix_depth_over_wavelength", "case", "tolerance", "passed",
           "growth_lattice", "growth_theory", "grows", "q_thin_plate",
           "dominant_wavelength_theory", "q_max_theory", "wavelength_rel_error", "seconds"]
OUTPUTS = ["theory.csv", "theory.md", "theory.png", "theory-calibration.csv",
           "theory-models.csv", "theory-convergence.csv", "theory-bounded.csv"]

#: λ/h of the sweep rows, in units of the theory's dominant wavelength
SWEEP = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0)
#: FOLDER's own finite-element check points (Newtonian folding): (R, λ/h)
FOLDER_CHECKS = ((100.0, 16.0), (25.0, 10.0))
NEWTONIAN_CONTRASTS = (10.0, 25.0, 100.0, 1000.0)
POWER_LAW_CONTRASTS = (10.0, 100.0, 1000.0)
POWER_LAW_EXPONENTS = (3.0, 5.0)
DEPTH_TOL = 1e-3


def tolerance(loading: str, layer_exponent: float) -> float:
    """FOLDER's tolerance for a row: 5 % Newtonian folding, 6 % power-law folding, 8 % necking."""
    if loading == physics.EXTENSION:
        return 0.08
    return 0.05 if layer_exponent == 1.0 else 0.06


def groups() -> list[tuple[str, float, float, tuple[float, ...]]]:
    """(loading, n_layer, n_matrix, contrasts) of every group of cases."""
    out: list[tuple[str, float, float, tuple[float, ...]]] = []
    for loading in physics.LOADINGS:
        out.append((loading, 1.0, 1.0, NEWTONIAN_CONTRASTS))
        for n in POWER_LAW_EXPONENTS:
            for nm in (1.0, n):
                out.append((loading, n, nm, POWER_LAW_CONTRASTS))
    return out


def _growth(loading: str, q: float) -> float:
    return (1.0 + q) if loading == physics.SHORTENING else -(1.0 + q)


def _row(case: str, g: physics.LayerGrowth, seconds: float, **extra) -> dict:
    th = float(physics.growth_rate(g.wavelength_over_thickness, g.viscosity_contrast,
                                   loading=g.loading, layer_exponent=g.layer_exponent,
                                   matrix_exponent=g.matrix_exponent))
    thin = (float(physics.power_law_thin_plate(g.wavelength_over_thickness,
                                               g.viscosity_contrast, g.layer_exponent,
                                               g.matrix_exponent))
            if g.loading == physics.SHORTENING else "")
    tol = tolerance(g.loading, g.layer_exponent)
    rel = abs(g.q - th) / abs(th)
    out = dict(loading=g.loading, viscosity_contrast=g.viscosity_contrast,
               layer_exponent=g.layer_exponent, matrix_exponent=g.matrix_exponent,
               wavelength_over_thickness=round(g.wavelength_over_thickness, 6),
               q_lattice=g.q, q_theory=th, rel_error=rel, rows_across_layer=g.rows_across_layer,
               matrix_depth_over_wavelength=round(g.matrix_depth_over_wavelength, 4), case=case,
               tolerance=tol, passed="yes" if rel <= tol else "NO",
               growth_lattice=_growth(g.loading, g.q), growth_theory=_growth(g.loading, th),
               grows="yes" if g.growing else "no", q_thin_plate=thin, seconds=round(seconds, 2))
    out.update(extra)
    return out


def _cases(quick: bool):
    """(case, loading, R, n_layer, n_matrix, λ/h or None for the dominant row) in table order."""
    for loading, n, nm, contrasts in groups():
        if quick and n == 5.0:
            continue
        for R in (contrasts[::2] if quick else contrasts):
            th = physics.dominant_wavelength(R, loading=loading, layer_exponent=n,
                                             matrix_exponent=nm)
            for f in ((0.5, 1.0, 2.0) if quick else SWEEP):
                yield "sweep", loading, R, n, nm, f * th.wavelength_over_thickness, th
            yield "dominant", loading, R, n, nm, None, th
            if loading == physics.SHORTENING and n == 1.0:
                for r_check, w in FOLDER_CHECKS:
                    if r_check == R:
                        yield "FOLDER check", loading, R, n, nm, w, th


def table(out: Path, rows: int, quick: bool, bar) -> list[dict]:
    """The main table, written to out/theory.csv row by row as each case finishes."""
    writer = RowWriter(out / "theory.csv", COLUMNS)
    result = []
    try:
        for case, loading, R, n, nm, w, th in _cases(quick):
            t0 = time.perf_counter()
            kw: dict[str, Any] = dict(loading=loading, layer_exponent=n, matrix_exponent=nm,
                                      rows_across_layer=rows)
            extra: dict[str, Any] = {}
            if w is None:
                dom = physics.lattice_dominant_wavelength(R, guess=th.wavelength_over_thickness,
                                                          **kw)
                w = dom.wavelength_over_thickness
                extra = dict(dominant_wavelength_theory=round(th.wavelength_over_thickness, 6),
                             q_max_theory=th.q,
                             wavelength_rel_error=abs(w / th.wavelength_over_thickness - 1.0))
            g = physics.converged_depth(w, R, tol=DEPTH_TOL, **kw)
            r = _row(case, g, time.perf_counter() - t0, **extra)
            writer.write(r)
            result.append(r)
            bar.update()
            log.info("theory: %s %s R=%g n=%g/%g λ/h=%.4g: q %.5g (theory %.5g, %.2f %%)", case,
                     loading, R, n, nm, w, g.q, r["q_theory"], 100 * r["rel_error"])
    finally:
        writer.close()
    return result


def calibration(wavelengths=(4, 8, 16, 32)) -> list[dict]:
    """The lattice's measured shear, normal and bulk viscosity for the bond constants of the
    seed's model, the calibrated Newtonian model (with and without the area-rate term) and the
    power-law tangents n = 3 and 5, homogeneous and at plane-wave wavelengths L/a."""
    cases = [("seed's model: equal bonds", 1.0, 1.0, 0.0),
             ("calibrated, n = 1", 2.0, 1.0, 0.0),
             ("calibrated, n = 1, area rate 10⁵η (the model)", 2.0, 1.0, AREA_RATE),
             ("calibrated, n = 3 (tangent)", 2.0 / 3.0, 1.0, 0.0),
             ("calibrated, n = 5 (tangent)", 2.0 / 5.0, 1.0, 0.0)]
    out = []
    for label, ca, cd, kc in cases:
        for L in (math.inf, *wavelengths):
            p = physics.lattice_properties(ca, cd, area_rate=kc, wavelength=L)
            out.append(dict(bonds=label, axial=round(ca, 6), diagonal=cd, area_rate=kc,
                            wavelength_over_spacing="homogeneous" if math.isinf(L) else L,
                            shear=p.shear, normal=p.normal, bulk=p.bulk,
                            anisotropy=p.anisotropy, bulk_over_shear=p.bulk_over_shear))
    return out


def models(rows: int) -> list[dict]:
    """FOLDER's two Newtonian check points with and without each continuum ingredient."""
    out = []
    variants: list[tuple[str, str, int, float | None, dict[str, Any]]] = [
                ("seed's bonds, main's fold cell (2 rows, 12 matrix rows)", "bonds", 2, None,
                 dict(rows_matrix=12)),
                ("seed's bonds, refined (16 rows, 2 wavelengths of matrix)", "bonds", 16, None,
                 dict(matrix_depth=2.0)),
                ("continuum, no area-rate term (κ = 2η, compressible)", "continuum", rows, 0.0,
                 dict(matrix_depth=2.0)),
                ("continuum, area-rate term κ = 10³η", "continuum", rows, 1e3,
                 dict(matrix_depth=2.0)),
                ("continuum, area-rate term κ = 10⁵η (the model)", "continuum", rows, 1e5,
                 dict(matrix_depth=2.0)),
                ("continuum, area-rate term κ = 10⁵η, 4 rows", "continuum", 4, 1e5,
                 dict(matrix_depth=2.0))]
    for label, model, r, beta, kw in variants:
        for R, w in FOLDER_CHECKS:
            g = physics.layer_growth_rate(w, R, model=model, rows_across_layer=r, area_rate=beta,
                                          **kw)
            th = float(physics.growth_rate(w, R))
            out.append(dict(model=label, viscosity_contrast=R, wavelength_over_thickness=w,
                            rows_across_layer=r,
                            matrix_depth_over_wavelength=round(g.matrix_depth_over_wavelength, 3),
                            q_lattice=g.q, q_theory=th, rel_error=abs(g.q - th) / th))
    return out


def convergence(rows=(2, 4, 8, 16, 32), depths=(0.25, 0.5, 1.0, 2.0, 3.0),
                area_rates=(0.0, 1e2, 1e3, 1e4, 1e5, 1e6),
                production: int = physics.ROWS_ACROSS_LAYER) -> list[dict]:
    """q against the rows across h (matrix 2 wavelengths deep), against the matrix depth and
    against the area-rate term's κ/η (at the production rows), for FOLDER's check points and
    power-law folding and necking."""
    def g_area(v, study):
        return v if study == "area rate" else AREA_RATE

    S, E = physics.SHORTENING, physics.EXTENSION
    cases = [(S, 100.0, 1.0, 1.0, 16.0), (S, 25.0, 1.0, 1.0, 10.0), (S, 100.0, 3.0, 1.0, None),
             (E, 100.0, 3.0, 1.0, None), (E, 100.0, 5.0, 5.0, None)]
    out = []
    for loading, R, n, nm, w in cases:
        if w is None:
            w = physics.dominant_wavelength(R, loading=loading, layer_exponent=n,
                                            matrix_exponent=nm).wavelength_over_thickness
        th = float(physics.growth_rate(w, R, loading=loading, layer_exponent=n,
                                       matrix_exponent=nm))
        kw: dict[str, Any] = dict(loading=loading, layer_exponent=n, matrix_exponent=nm)
        for study, values in (("rows", rows), ("depth", depths), ("area rate", area_rates)):
            for v in values:
                if study == "rows":
                    g = physics.layer_growth_rate(w, R, rows_across_layer=v, matrix_depth=2.0,
                                                  **kw)
                elif study == "depth":
                    g = physics.layer_growth_rate(w, R, rows_across_layer=production,
                                                  matrix_depth=v, **kw)
                else:
                    g = physics.layer_growth_rate(w, R, rows_across_layer=production,
                                                  matrix_depth=2.0, area_rate=v, **kw)
                out.append(dict(study=study, area_rate=g_area(v, study), loading=loading,
                                viscosity_contrast=R,
                                layer_exponent=n, matrix_exponent=nm,
                                wavelength_over_thickness=round(w, 4),
                                rows_across_layer=g.rows_across_layer,
                                matrix_depth_over_wavelength=round(
                                    g.matrix_depth_over_wavelength, 4),
                                q_lattice=g.q, q_theory=th, rel_error=abs(g.q - th) / abs(th)))
    return out


def bounded(rows: int = physics.ROWS_ACROSS_LAYER) -> list[dict]:
    """Free-slip walls at H·h from the layer's centre against FOLDER's bounded matrix (the exact
    solution, meicp.physics.exact_growth_rates), and the thin plate beside the thick one."""
    out = []
    for loading, R, n in ((physics.SHORTENING, 100.0, 1.0), (physics.SHORTENING, 10.0, 1.0),
                          (physics.EXTENSION, 100.0, 3.0)):
        for H in (1.0, 2.0, 4.0):
            for w in (5.0, 10.0, 16.0, 30.0):
                m = int(round((H - 0.5) * rows))
                g = physics.layer_growth_rate(w, R, loading=loading, layer_exponent=n,
                                              rows_across_layer=rows, rows_matrix=m,
                                              boundary="free-slip")
                th = float(physics.growth_rate(w, R, loading=loading, layer_exponent=n,
                                               matrix_depth=H))
                inf = float(physics.growth_rate(w, R, loading=loading, layer_exponent=n))
                out.append(dict(loading=loading, viscosity_contrast=R, layer_exponent=n,
                                wall_distance_over_thickness=H, wavelength_over_thickness=w,
                                q_lattice=g.q, q_theory_bounded=th,
                                rel_error=abs(g.q - th) / abs(th), q_theory_unbounded=inf))
    return out


def _md(rows: list[dict], columns: list[str], digits: int = 4) -> str:
    def fmt(v):
        return f"{v:.{digits}g}" if isinstance(v, float) else str(v)
    return "\n".join([header(columns)] + [row([fmt(r.get(c, "")) for c in columns])
                                          for r in rows])


def summary(rows: list[dict]) -> list[dict]:
    """Per group (loading, n_layer, n_matrix): cases, the largest relative error, the tolerance,
    whether every row passes, and whether any lattice mode grows."""
    out = []
    keys = []
    for r in rows:
        key = (r["loading"], r["layer_exponent"], r["matrix_exponent"])
        if key not in keys:
            keys.append(key)
    for key in keys:
        sel = [r for r in rows if (r["loading"], r["layer_exponent"], r["matrix_exponent"]) == key]
        worst = max(sel, key=lambda r: r["rel_error"])
        out.append(dict(loading=key[0], layer_exponent=key[1], matrix_exponent=key[2],
                        contrasts=", ".join(sorted({f"{r['viscosity_contrast']:g}" for r in sel},
                                                   key=float)),
                        cases=len(sel), largest_rel_error=f"{100 * worst['rel_error']:.3f} %",
                        at=f"R = {worst['viscosity_contrast']:g}, λ/h = "
                           f"{worst['wavelength_over_thickness']:.4g}",
                        tolerance=f"{100 * worst['tolerance']:.0f} %",
                        all_pass="yes" if all(r["passed"] == "yes" for r in sel) else "NO",
                        modes_grow=", ".join(sorted({r["grows"] for r in sel}))))
    return out


def write_markdown(out: Path, rows, calib, mods, conv, bound, seconds: float, command: str):
    pct = {"rel_error"}

    def percent(items):
        return [{k: (f"{100 * v:.3f} %" if k in pct and isinstance(v, float) else v)
                 for k, v in r.items()} for r in items]
    dom = [r for r in rows if r["case"] != "sweep"]
    parts = [f"`{command}` ({seconds:.0f} s)\n",
             "## Summary (every row of theory.csv)\n",
             _md(summary(rows), ["loading", "layer_exponent", "matrix_exponent", "contrasts",
                                 "cases", "largest_rel_error", "at", "tolerance", "all_pass",
                                 "modes_grow"]),
             "\n## Dominant wavelengths and FOLDER's check points\n",
             _md(percent(dom), ["case", "loading", "viscosity_contrast", "layer_exponent",
                                "matrix_exponent", "wavelength_over_thickness",
                                "dominant_wavelength_theory", "q_lattice", "q_theory",
                                "q_max_theory", "rel_error", "growth_lattice", "grows"], 5),
             "\n## Calibration: the lattice's effective viscosities (theory-calibration.csv)\n",
             _md(calib, ["bonds", "axial", "diagonal", "area_rate", "wavelength_over_spacing",
                         "shear", "normal", "bulk", "anisotropy", "bulk_over_shear"], 5),
             "\n## With and without the continuum terms (theory-models.csv)\n",
             _md(percent(mods), ["model", "viscosity_contrast", "wavelength_over_thickness",
                                 "rows_across_layer", "matrix_depth_over_wavelength",
                                 "q_lattice", "q_theory", "rel_error"], 5),
             "\n## Convergence in layer rows, matrix depth and the area-rate term "
             "(theory-convergence.csv)\n",
             _md(percent(conv), ["study", "area_rate", "loading", "viscosity_contrast",
                                 "layer_exponent", "matrix_exponent", "wavelength_over_thickness",
                                 "rows_across_layer", "matrix_depth_over_wavelength",
                                 "q_lattice", "q_theory", "rel_error"], 6),
             "\n## Bounded matrix: free-slip walls at H·h (theory-bounded.csv)\n",
             _md(percent(bound), ["loading", "viscosity_contrast", "layer_exponent",
                                  "wall_distance_over_thickness", "wavelength_over_thickness",
                                  "q_lattice", "q_theory_bounded", "rel_error",
                                  "q_theory_unbounded"], 5),
             "\n## Every case (theory.csv)\n",
             _md(percent(rows), ["case", "loading", "viscosity_contrast", "layer_exponent",
                                 "matrix_exponent", "wavelength_over_thickness", "q_lattice",
                                 "q_theory", "rel_error", "rows_across_layer",
                                 "matrix_depth_over_wavelength", "q_thin_plate", "grows"], 5)]
    (out / "theory.md").write_text("\n".join(parts) + "\n")


def main(out, *, rows: int = physics.ROWS_ACROSS_LAYER, quick: bool = False,
         overwrite: bool = False) -> Path:
    """Run the whole theory benchmark into ``out`` (see the module docstring)."""
    from .. import plot
    command = ("python -m meicp.bench.physics theory --out DIR"
               + (f" --rows {rows}" if rows != physics.ROWS_ACROSS_LAYER else "")
               + (" --quick" if quick else ""))
    out = claim_folder(out, OUTPUTS, overwrite)
    t0 = time.perf_counter()
    total = sum(1 for _ in _cases(quick))
    with tqdm(total=total, desc="theory table", unit="case",
              disable=not sys.stderr.isatty()) as bar:
        rows_ = table(out, rows, quick, bar)
    calib = calibration()
    replace_csv(calib, out / "theory-calibration.csv", list(calib[0]))
    mods = models(rows)
    replace_csv(mods, out / "theory-models.csv", list(mods[0]))
    conv = convergence(production=rows) if not quick else convergence(
        rows=(4, 8), depths=(0.5, 1.0), area_rates=(1e3, 1e5), production=rows)
    replace_csv(conv, out / "theory-convergence.csv", list(conv[0]))
    bound = bounded(rows)
    replace_csv(bound, out / "theory-bounded.csv", list(bound[0]))
    fig = plot.theory_growth(rows_)
    plot.save_figure(fig, out / "theory.png")
    seconds = time.perf_counter() - t0
    write_markdown(out, rows_, calib, mods, conv, bound, seconds, command)
    print((out / "theory.md").read_text().split("\n## Calibration")[0])
    print(f"theory: {len(rows_)} cases in {seconds:.0f} s; tables and figure in {out}")
    return out
