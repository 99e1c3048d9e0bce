"""meicp.largest measured: never a wrong certificate (random problems against exact enumeration),
and what it certifies on the seed scenes and the public sets.

    python -m meicp.bench.certify --count 10000 [--seed 0] [--out rows.csv]
    python -m meicp.bench.certify --public [--quadratic] [--scip] [--time-limit 120]

Random problems (families cycled by seed; n = 3…7): symmetric A with B = SSᵀ/n + I or a positive
diagonal, no free set or 30 % free; the same with small integer entries (A_ij ∈ {−2, …, 2},
B = I or diag(1, 2): ties, multiple eigenvalues on faces, degenerate supports); nonsymmetric A
(B symmetric positive definite), no free set or 30 % free; quadratic (λ²M + λC + K)v = w with
M, C positive definite and K symmetric indefinite. The exact λ come from meicp.spectrum (every
face). A bound is wrong when an exact λ exceeds it, a certificate when an exact λ exceeds the
certified λ by more than its δ; both with an allowance of 1e-12 in units of ‖A‖₁/‖B‖₁ + |λ|
(enumeration's own round-off; tol is 1e-10). Every other round of the families runs without
the DNN bound (column ``bounds``), so that branch and bound carries the certificates there.
``--seed`` offsets the seeds, so that a long run goes in pieces; ``--out`` appends every row to a
CSV.

``--public``: meicp.largest on every seed scene (default parameters) and every RANDEICP/NEP
instance (and RANDQEICP with ``--quadratic``), one table per family (split at n = 200 unknowns,
of the 2n linearization for RANDQEICP) and one per instance; ``--scip`` runs SCIP (the extra
meicp[global], the formulation of meicp.bench._scip) on each instance right after meicp, with
the same time limit, beside it in both tables; λ and the bound unshifted (the quadratic's own
λ on RANDQEICP). The gap is (bound − λ)/(‖A‖₁/‖B‖₁ + |λ|) of the instance as distributed, the
scale of tol: certified means gap ≤ tol = 1e-10 (for SCIP: status optimal, its dual bound within
δ of its λ or its own tolerances). BLAS on one thread (largest's default); ``--time-limit`` per
instance.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from .._formulations.enumerate import spectrum
from .._largest import certify_gap, largest
from .._problem import MEiCP, QuadraticMEiCP
from .._text import table
from ..instances import random_symmetric

FAMILIES = ("symmetric", "symmetric-free", "integer", "integer-free", "nonsymmetric",
            "nonsymmetric-free", "quadratic")


def instance(seed: int):
    rng = np.random.default_rng(seed)
    family = FAMILIES[seed % len(FAMILIES)]
    n = int(rng.integers(3, 8))
    free = (rng.random(n) < 0.3) if family.endswith("free") else None
    if family.startswith("symmetric"):
        return family, random_symmetric(n, rng, 0.3 if free is not None else 0.0,
                                        "spd" if rng.random() < 0.5 else "diag")
    if family.startswith("integer"):
        R = rng.integers(-2, 3, (n, n)).astype(float)
        A = np.triu(R) + np.triu(R, 1).T
        B = np.eye(n) if rng.random() < 0.5 else np.diag(rng.integers(1, 3, n).astype(float))
        return family, MEiCP(A, B, free)
    if family.startswith("nonsymmetric"):
        A = rng.standard_normal((n, n))
        S = rng.standard_normal((n, n))
        return family, MEiCP(A, S @ S.T / n + np.eye(n), free)
    m = int(rng.integers(2, 5))
    S1, S2 = rng.standard_normal((m, m)), rng.standard_normal((m, m))
    K = rng.standard_normal((m, m))
    return family, QuadraticMEiCP(S1 @ S1.T / m + np.eye(m), S2 @ S2.T / m + 0.1 * np.eye(m),
                                  (K + K.T) / 2)


def bounds_used(seed: int) -> str:
    """Every other round of the families runs without the DNN bound, so that the branch and
    bound (and its proven exclusions) carries the certificates there."""
    return "no DNN" if (seed // len(FAMILIES)) % 2 else "all"


def check(seed: int, tol: float = 1e-10) -> dict:
    family, p = instance(seed)
    exact = spectrum(p.linearized() if isinstance(p, QuadraticMEiCP) else p)
    top = max((s.lam for s in exact), default=-np.inf)
    mode = bounds_used(seed)
    sol = largest(p, tol=tol, starts=2, seed=seed, dnn=mode == "all")
    slack = certify_gap(p, top if np.isfinite(top) else 0.0, 1e-12)
    wrong_bound = bool(top > sol.upper_bound + slack)
    wrong_cert = bool(sol.certified and top > sol.lam + certify_gap(p, sol.lam, tol) + slack)
    # no solution at all, and none possible: the bound −inf is the proof of that answer
    none = bool(not sol.success and sol.upper_bound == -np.inf)
    return dict(seed=seed, family=family, bounds=mode, n=p.n, top=top, lam=sol.lam,
                bound=sol.upper_bound,
                certified=bool(sol.certified or none), wrong_bound=wrong_bound,
                wrong_certificate=wrong_cert or bool(none and np.isfinite(top)),
                found_top=bool(sol.success and abs(sol.lam - top) <= certify_gap(p, top, 1e-8))
                or bool(not np.isfinite(top) and not sol.success))     # none exists, none found


def run(count: int, seed: int = 0, out: Path | None = None, progress: int = 500):
    rows = []
    t0 = time.perf_counter()
    writer = None
    handle = None
    if out is not None:
        new = not out.exists()
        handle = out.open("a", newline="")
    try:
        for k in range(count):
            row = check(seed + k)
            rows.append(row)
            if handle is not None:
                if writer is None:
                    writer = csv.DictWriter(handle, fieldnames=list(row))
                    if new:
                        writer.writeheader()
                writer.writerow(row)
            if progress and (k + 1) % progress == 0:
                bad = sum(r["wrong_bound"] or r["wrong_certificate"] for r in rows)
                print(f"certify: {k + 1}/{count} (seeds {seed}…{seed + k}), "
                      f"{time.perf_counter() - t0:.0f} s, wrong: {bad}", file=sys.stderr,
                      flush=True)
                if handle is not None:
                    handle.flush()
    finally:
        if handle is not None:
            handle.close()
    return summary(rows), rows


def summary(rows):
    out = []
    for fam in FAMILIES:
        for mode in ("all", "no DNN"):
            r = [x for x in rows if x["family"] == fam and x["bounds"] == mode]
            if not r:
                continue
            out.append(dict(family=fam, bounds=mode, problems=len(r),
                            certified=f"{np.mean([_true(x['certified']) for x in r]):.1%}",
                            found_largest=f"{np.mean([_true(x['found_top']) for x in r]):.1%}",
                            proven_bound=f"{np.mean([_proven(x['bound']) for x in r]):.1%}",
                            wrong_bounds=sum(_true(x["wrong_bound"]) for x in r),
                            wrong_certificates=sum(_true(x["wrong_certificate"]) for x in r)))
    return out


def _proven(value) -> bool:
    """A bound was proven: below +inf (−inf proves that there is no solution)."""
    return bool(float(value) < np.inf)


def _true(v) -> bool:
    return v is True or v == "True" or v == 1


# -- the seed scenes and the public sets -----------------------------------------------------------
#: the families are split at this many unknowns (of the linearization, for RANDQEICP)
SPLIT = 200
#: the shift of the shifted geometric mean of seconds (the MIP benchmarks' convention)
SHIFT = 1.0


def public_cases(quadratic: bool = False, names=None):
    """(family, instance, build, shift) of every seed scene and public instance."""
    from .. import peer, scenes
    cases = [("seed scenes", name, lambda name=name: scenes.build(name).problem(), 0.0)
             for name in scenes.names()]
    for name in peer.names():
        fam = name.split("_")[0]
        if fam == "RANDQEICP" and not quadratic:
            continue
        inst = peer.load(name)
        size = 2 * inst.quadratic.n if inst.quadratic is not None else inst.n
        fam = f"{fam} n {'≤' if size <= SPLIT else '>'} {SPLIT}"
        cases.append((fam, name, lambda inst=inst: inst.quadratic or inst.problem,
                      0.0 if inst.quadratic is not None else inst.shift))
    if names:
        cases = [c for c in cases if c[1] in names]
    return cases


def public(time_limit: float = 120.0, quadratic: bool = False, names=None, scip: bool = False):
    """meicp.largest on every seed scene and public instance (and SCIP beside it, interleaved,
    with the same time limit): (per-family rows, per-instance rows)."""
    from . import _scip
    rows = []
    for fam, name, build, shift in public_cases(quadratic, names):
        p = build()
        t = time.perf_counter()
        sol = largest(p, time_limit=time_limit)
        seconds = time.perf_counter() - t
        lin = p.linearized() if isinstance(p, QuadraticMEiCP) else p
        unit = certify_gap(lin, sol.lam if sol.success else 0.0, 1.0)
        gap = (sol.upper_bound - sol.lam) / unit if sol.success else math.nan
        row = dict(family=fam, instance=name, n=lin.n, C=lin.comp_idx.size,
                   lam=f"{sol.lam - shift:.10g}", bound=f"{sol.upper_bound - shift:.10g}",
                   gap=gap, certified="yes" if sol.certified else "no", seconds=seconds,
                   how="; ".join(sol.extras.get("bounds", [])))
        if scip:
            found = _scip.scip_largest(p, time_limit, certify_gap(lin, sol.lam, 1e-10)
                                       if sol.success else 0.0)
            sgap = (found["bound"] - found["lam"]) / unit if np.isfinite(found["lam"]) else math.inf
            row.update(scip_lam=f"{found['lam'] - shift:.10g}",
                       scip_bound=f"{found['bound'] - shift:.10g}", scip_gap=sgap,
                       scip_certified="yes" if found["status"] == "optimal" else "no",
                       scip_seconds=found["seconds"], scip_status=found["status"])
        rows.append(row)
        print(row, file=sys.stderr, flush=True)
    return families(rows, scip), rows


def families(rows, scip: bool = False):
    """One row per family: certified, median and largest gap, median and largest seconds; with
    SCIP, its certified count and the shifted geometric means (shift SHIFT s) of both where both
    certify, and their ratio."""
    fams = []
    for fam in dict.fromkeys(r["family"] for r in rows):
        r = [x for x in rows if x["family"] == fam]
        gaps = np.array([x["gap"] for x in r], dtype=float)
        out = dict(family=fam, instances=len(r),
                   certified=f"{sum(x['certified'] == 'yes' for x in r)}/{len(r)}",
                   median_gap=float(np.nanmedian(gaps)) if np.any(np.isfinite(gaps)) else math.nan,
                   max_gap=float(np.nanmax(gaps)) if np.any(np.isfinite(gaps)) else math.nan,
                   median_s=float(np.median([x["seconds"] for x in r])),
                   max_s=float(np.max([x["seconds"] for x in r])))
        if scip:
            both = [x for x in r if x["certified"] == "yes" and x["scip_certified"] == "yes"]
            ours = shifted_geomean([x["seconds"] for x in both])
            theirs = shifted_geomean([x["scip_seconds"] for x in both])
            out.update(scip_certified=f"{sum(x['scip_certified'] == 'yes' for x in r)}/{len(r)}",
                       both=len(both), sgm_meicp_s=ours, sgm_scip_s=theirs,
                       speedup=theirs / ours if both else math.nan)
        fams.append(out)
    return fams


def shifted_geomean(seconds, shift: float = SHIFT) -> float:
    """exp(mean(log(t + shift))) − shift (NaN for none)."""
    if not len(seconds):
        return math.nan
    return float(np.exp(np.mean(np.log(np.asarray(seconds, dtype=float) + shift))) - shift)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, help="append every row to this CSV")
    ap.add_argument("--progress", type=int, default=500, help="report every this many problems")
    ap.add_argument("--summarise", type=Path, nargs="*", help="only summarise these CSVs of rows")
    ap.add_argument("--public", action="store_true", help="the seed scenes and the public sets")
    ap.add_argument("--quadratic", action="store_true", help="with --public: RANDQEICP too")
    ap.add_argument("--scip", action="store_true",
                    help="with --public: SCIP beside meicp.largest on every instance, the same "
                         "time limit (the extra meicp[global]; skipped, saying so, without it)")
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--names", nargs="*")
    args = ap.parse_args(argv)
    t = time.perf_counter()
    if args.public:
        from . import _scip
        scip = args.scip and _scip.available()
        if args.scip and not scip:
            print("SCIP comparison skipped: pyscipopt is not installed "
                  '(pip install "meicp[global]")\n')
        fams, rows = public(args.time_limit, args.quadratic, args.names, scip)
        print(table(fams, list(fams[0])))
        print()
        columns = ["family", "instance", "n", "C", "lam", "bound", "gap", "certified", "seconds"]
        if scip:
            columns += ["scip_lam", "scip_bound", "scip_gap", "scip_certified", "scip_seconds"]
        print(table(rows, columns))
        print(f"{len(rows)} problems in {time.perf_counter() - t:.0f} s")
        return
    if args.summarise:
        rows = [r for path in args.summarise for r in csv.DictReader(path.open())]
        out = summary(rows)
    else:
        out, rows = run(args.count, args.seed, args.out, args.progress)
    print(table(out, ["family", "bounds", "problems", "certified", "found_largest", "proven_bound",
                      "wrong_bounds", "wrong_certificates"]))
    bad = [r for r in rows if _true(r["wrong_bound"]) or _true(r["wrong_certificate"])]
    print(f"{len(rows)} problems in {time.perf_counter() - t:.0f} s; wrong bounds or certificates: "
          f"{len(bad)}")
    for r in bad[:20]:
        print(r)


if __name__ == "__main__":
    main()
