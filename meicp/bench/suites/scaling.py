"""Suite "scaling" of `meicp bench`: seconds and memory against n, beside the floor (scaling.md,
scaling.png).

    meicp bench --suite scaling [--max-n 4000000] [--methods spg clarabel ipopt] --out DIR

Instances: the `lattice` scene (base and lid contact, side walls clamped) at 2·nx·ny ≈ 10², 10³,
…, 10⁶ unknowns, and 4·10⁶ when --max-n allows it and the memory budget does. Beside every
method, the floor measured in the same run: the fastest single extreme eigensolve of the same
pencil (A, B), no complementarity, to a relative residual ‖Ax − λBx‖∞ / (‖A‖₁ + |λ|‖B‖₁) ≤ 1e-10
(checked), among
  eigsh (SuperLU)   shift-invert Lanczos at an inertia-placed shift, SciPy's SuperLU
  eigsh (PARDISO)   the same with MKL PARDISO (the `fast` extra; skipped when absent)
  LOBPCG + AMG      meicp._amg.lowest_eigpair on (−A, B) with the scene's rigid-body modes.
Times are medians of the repeats after a warm-up below 10⁵ unknowns, one run from there (BLAS
and MKL on one thread). Memory: the peak resident set during the run, less what the process
held when it began (the problem itself), per unknown; Linux only (VmHWM, reset through
/proc/self/clear_refs before each run), elsewhere not measured.
A method or floor goes on to the next size while its time projected there, t·(n'/n)^1.15, stays
within the time budget, the process's peak memory during it projected there (linear in n, the
problem included) within the memory budget (--max-memory-gb, default 8), and (methods) it
succeeded. At 10⁶ unknowns spg peaked at 3.0 GB (1.8 kB per unknown above the problem): the
4·10⁶ point needs --max-n 4000000 --max-memory-gb 13.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ... import _amg as amg
from ... import scenes
from ..._linalg import largest_eigpair
from ..._problem import residual_formula
from ..._text import table as md_table
from ...factorize import available as available_backends
from ...factorize import forced
from .. import Instance, timed
from ..measure import Row, nnz, run_method

SIDES = [(10, 5), (32, 16), (100, 50), (316, 158), (1000, 500), (2000, 1000)]
QUICK_SIDES = [(10, 5), (32, 16)]
#: the default largest size: 10⁶ unknowns (the 4·10⁶ point only when --max-n asks for it)
DEFAULT_MAX_N = 1_000_000
FLOORS = ("eigsh (SuperLU)", "eigsh (PARDISO)", "LOBPCG + AMG")
FLOOR_TOL = 1e-10
#: the time of a run is projected to the next size as t·(n'/n)^GROWTH
GROWTH = 1.15
#: from this many unknowns a run is done once, with no warm-up
SINGLE_RUN_N = 100_000


def sizes(quick: bool, max_n: int | None = None):
    """Lattice (nx, ny) with 2·nx·ny ≈ 10², 10³, … unknowns, up to ``max_n``."""
    max_n = (DEFAULT_MAX_N if max_n is None else max_n)
    return [(nx, ny) for nx, ny in (QUICK_SIDES if quick else SIDES) if 2 * nx * ny <= max_n]


def _rss_kb(field: str) -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return float(line.split()[1])
    return float("nan")


class PeakMemory:
    """Peak resident memory of this process during a block, above what it held at the start
    (Linux; NaN elsewhere)."""

    def __enter__(self):
        try:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")                        # reset VmHWM to the current resident set
            self.before = _rss_kb("VmRSS")
        except OSError:
            self.before = float("nan")
        return self

    def __exit__(self, *exc):
        self.extra_bytes = 1024.0 * (_rss_kb("VmHWM")
                                     - self.before) if np.isfinite(self.before) else np.nan
        self.peak_bytes = 1024.0 * _rss_kb("VmHWM") if np.isfinite(self.before) else np.nan
        return False


def floor_pair(name: str, problem):
    """One extreme eigensolve of (A, B) by the floor ``name``, on one BLAS (and MKL) thread as
    meicp.solve runs: (λ, x), or None (no result)."""
    from threadpoolctl import threadpool_limits
    A, B = sp.csr_matrix(problem.A), sp.csr_matrix(problem.B)
    with threadpool_limits(limits=1, user_api="blas"):
        if name == "LOBPCG + AMG":
            found = amg.lowest_eigpair(-A, B, problem.near_null_space, rtol=FLOOR_TOL)
            return None if found is None else (-found[0], found[1])
        with forced("superlu" if name == "eigsh (SuperLU)" else "pardiso"):
            lam, x, _ = largest_eigpair(A, B, sparse=True)
    return lam, x


def eig_residual(problem, lam, x) -> float:
    """The one residual (conventions §2) of (λ, x) for the pencil with every dof free."""
    x = x / np.linalg.norm(x)
    w = lam * (problem.B @ x) - problem.A @ x
    s = problem.norm_A + abs(lam) * problem.norm_B
    return float(residual_formula(w, s, x, np.arange(problem.n), np.arange(0)))


def rows(methods, quick: bool, progress: bool = True, max_n: int | None = None,
         max_memory_gb: float = 8.0, budget: float | None = None):
    """(row, x) per (size, method or floor), in order, as each finishes."""
    from tqdm import tqdm
    budget = (10.0 if quick else 300.0) if budget is None else budget
    memory_budget = max_memory_gb * 1e9
    floors = [f for f in FLOORS if f != "eigsh (PARDISO)" or "pardiso" in available_backends()]
    active = {m: True for m in [*floors, *methods]}
    sides = sizes(quick, max_n)
    for k, (nx, ny) in enumerate(tqdm(sides, desc="scaling", disable=not progress)):
        p = scenes.build("lattice", nx=nx, ny=ny).problem()
        inst = Instance(f"lattice {nx}x{ny}", "scaling", p)
        single = p.n >= SINGLE_RUN_N
        repeats = 1 if (quick or single) else 3
        grow = (2 * sides[k + 1][0] * sides[k + 1][1] / p.n) if k + 1 < len(sides) else 1.0
        for m in [m for m in active if active[m]]:
            x = None
            with PeakMemory() as mem:
                if m in FLOORS:
                    row = _floor_row(m, inst, repeats, single)
                else:
                    row, x = run_method(inst, m, 1e-10, repeats, time_limit=budget,
                                        warmup=not single)
            row.memory_bytes = mem.extra_bytes
            yield row, x
            t_next = row.seconds * grow ** GROWTH
            # the problem too
            mem_next = (mem.peak_bytes if np.isfinite(mem.peak_bytes) else 0.0) * grow
            if not (row.success and t_next <= budget and mem_next <= memory_budget):
                active[m] = False
        del p, inst


def _floor_row(name, inst, repeats, single) -> Row:
    p = inst.problem
    try:
        seconds, pair = timed(lambda: floor_pair(name, p), repeats, warmup=not single)
    except Exception as exc:   # a floor's failure is recorded, the run goes on
        seconds, pair = float("nan"), None
        note, status = f"failed: {type(exc).__name__}: {exc}"[:200], "backend_error"
    else:
        note, status = "extreme eigenpair, no complementarity", ""
    row = Row(inst.name, "scaling", p.n, nnz(p), name, FLOOR_TOL, False, seconds=seconds,
              repeats=repeats, message=note, status=status)
    if pair is not None:
        row.lam, row.residual = pair[0], eig_residual(p, *pair)
        row.success = row.residual <= FLOOR_TOL
        row.status = "solved" if row.success else "max_iter"
    return row


def _floors_at(sc, n):
    return [r for r in sc if r.n == n and r.method in FLOORS and r.success
            and np.isfinite(r.seconds)]


def scaling_table(rows, methods) -> str:
    """Per lattice size: the floor (fastest extreme eigensolve) and each floor's seconds, then
    each method's seconds, ratio to the floor, residual and memory per unknown; then the log-log
    slopes fitted for n >= 1000."""
    sc = [r for r in rows if r.family == "scaling"]
    shown = [m for m in methods if any(r.method == m for r in sc)]
    floors = [f for f in FLOORS if any(r.method == f for r in sc)]
    lines = []
    for n in sorted({r.n for r in sc}):
        fl = _floors_at(sc, n)
        best = min(fl, key=lambda r: r.seconds) if fl else None
        line = dict(n=n, floor=f"{best.seconds:.3g} s ({best.method})" if best else "")
        for r in sc:
            if r.n != n or r.method not in (*floors, *shown):
                continue
            mem = f", {r.memory_bytes / r.n:.0f} B/unknown" if np.isfinite(r.memory_bytes) else ""
            if r.status == "refused":
                line[r.method] = "refused"
            elif not np.isfinite(r.seconds):
                line[r.method] = "failed"
            elif r.method in FLOORS:
                mark = "" if r.success else " ✗"
                line[r.method] = f"{r.seconds:.3g} s, res {r.residual:.0e}{mark}{mem}"
            else:
                ratio = f" ({r.seconds / best.seconds:.1f}×)" if best else ""
                line[r.method] = (f"{r.seconds:.3g} s{ratio}, res {r.residual:.0e}"
                                  f"{'' if r.success else ' ✗'}{mem}")
        lines.append(line)
    slopes = {m: _slope(sc, m) for m in [*floors, *shown]}
    fitted = ", ".join(f"{m} {v:.2f}" for m, v in slopes.items() if np.isfinite(v))
    legend = ("floor: the fastest extreme eigensolve of the same pencil in this run (residual <= "
              "1e-10, "
              "no complementarity). Methods: seconds (ratio to the floor), residual, peak memory "
              "above "
              "the problem per unknown; ✗: missed tol 1e-10; blank: not run (failed, or projected "
              "past "
              "the time or memory budget, at a smaller size). Slopes of log seconds against log n "
              "(n >= 1000, successful runs): " + (fitted
                                                  or "none (fewer than two such sizes)") + ".")
    return md_table(lines, ["n", "floor", *floors, *shown]) + "\n\n" + legend


def _slope(rows, method) -> float:
    rs = sorted([r for r in rows if r.method == method and np.isfinite(r.seconds) and r.n >= 1000
                 and r.success], key=lambda r: r.n)
    if len(rs) < 2:
        return np.nan
    return float(np.polyfit(np.log([r.n for r in rs]), np.log([r.seconds for r in rs]), 1)[0])


def tables(rows, methods) -> dict[str, str]:
    if not any(r.family == "scaling" for r in rows):
        return {}
    return {"scaling.md": scaling_table(rows, methods)}


def plots(out, rows, methods, colors):
    sc = [r for r in rows if r.family == "scaling" and np.isfinite(r.seconds)]
    if sc:
        _scaling_plot(out, sc, methods, colors)


def _scaling_plot(out, sc, methods, colors):
    """scaling.png: seconds against n, methods solid, floors dashed, the fastest floor in black."""
    from matplotlib.figure import Figure  # no pyplot: no backend needed to write a file

    from ...plot import save_figure
    fig = Figure(figsize=(7, 4.8), layout="tight")
    ax = fig.subplots()
    floor_colors = dict(zip(FLOORS, ("C5", "C8", "C9")))
    for i, m in enumerate([*methods, *FLOORS]):
        rs = sorted([r for r in sc if r.method == m and r.success], key=lambda r: r.n)
        if len(rs) < 2:
            continue
        style = dict(ls="--", color=floor_colors[m], marker="s", ms=3) if m in FLOORS else \
            dict(ls="-", color=colors.get(m, f"C{i}"), marker="o")
        slope = _slope(sc, m)
        label = f"{m} (slope {slope:.2f})" if np.isfinite(slope) else m
        ax.loglog([r.n for r in rs], [r.seconds for r in rs], label=label, **style)
    ns = sorted({r.n for r in sc if _floors_at(sc, r.n)})
    ax.loglog(ns, [min(r.seconds for r in _floors_at(sc, n)) for n in ns], color="k", lw=2.5,
              alpha=0.35,
              label="floor (fastest eigensolve)")
    ax.set_xlabel("unknowns n (lattice scene, base and lid contact)")
    ax.set_ylabel("seconds")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("scaling: slope fitted for n >= 1000")
    save_figure(fig, out / "scaling.png")
