"""Suite "peer": every method on the public EiCP sets (meicp/data/peer: RANDEICP, NEP and the
quadratic RANDQEICP on its symmetric 2n reduction) beside the toolbox they come from.

Per instance, interleaved (meicp.bench.measure.instance_rows): the peer's row, every method from
its own default start, the baselines, then the certified bound. The peer's row is the toolbox's
BDCA run through Octave in this run (method "peer-bdca", ``PeerRows(toolbox=PeerToolbox(DIR))``:
wall and CPU seconds timed inside Octave, a warm-up then the median of the repeats) or, without
a toolbox, its stored figures (method "peer-bdca (stored)", the machine and date they came from
in the row's message). Either way λ and the residual are meicp's: ``meicp.residual`` of the
toolbox's x on meicp's instance. The bound row (method "largest") is ``meicp.largest`` once per
instance under a time limit: its ``upper_bound`` (proven) and ``certified``.

A peer row's ``success`` is residual ≤ PEER_TOL = 1e-6 (its own stopping rule is a step
tolerance, tolx 1e-8); the methods are held to 1e-10, so the comparison favours the peer.
Tables: peer.md; plots: performance-profile.png (the peer included; it is also a point of
work-precision.png, see meicp/bench/results.py).
"""
from __future__ import annotations

import time

import numpy as np

from ... import _compiled as compiled
from ... import peer
from ..._errors import MEiCPError
from ..._largest import largest
from ..._polish import polish
from ..._problem import residual
from ..._text import table
from .. import Instance
from ..measure import PEER_METHODS, Row, nnz, shifted_geomean

#: the families of this suite's rows
FAMILIES = ("RANDEICP", "NEP", "RANDQEICP")
PEER_RUN, PEER_STORED = PEER_METHODS
PEER_TOL = 1e-6
BOUND_METHOD = "largest"
BOUND_TIME_LIMIT = 10.0   # seconds of meicp.largest per instance (--bound-time-limit)


def instances(quick: bool) -> list[Instance]:
    """The public instances (with --quick three of them). The compiled kernels are loaded first
    (meicp._compiled), as they are in a session that has solved many problems."""
    compiled.load()
    if not peer.available():
        try:
            peer.data_dir()
        except peer.PeerDataMissing as exc:
            print(f"meicp bench: the peer suite is skipped: {exc}")
        return []
    names = peer.names()
    if quick:
        names = ["RANDEICP_-1_1_50", "NEP_lop163", "RANDQEICP_0.05_50"]
    out = []
    for name in names:
        inst = peer.load(name)
        out.append(Instance(name, inst.family, inst.problem, inst.shift, inst.x0, inst.peer))
    return out


class PeerRows:
    """The peer's row and the bound row of each peer instance (``before`` and ``after`` of
    measure.instance_rows). ``toolbox``: anything with ``run(name, repeats=...)`` → a
    meicp.bench.peer_toolbox.PeerRun and a ``machine`` string (a PeerToolbox), or None for the
    stored figures. ``bound_time_limit``: seconds of meicp.largest per instance, None: no bound."""

    def __init__(self, toolbox=None, repeats: int = 3,
                 bound_time_limit: float | None = BOUND_TIME_LIMIT):
        self.toolbox = toolbox
        self.repeats = max(int(repeats), 1)
        self.bound_time_limit = bound_time_limit
        self._machine = None

    def before(self, inst: Instance):
        if inst.family not in FAMILIES:
            return
        yield self._toolbox_row(inst) if self.toolbox is not None else (_stored_row(inst), None)

    def after(self, inst: Instance):
        if inst.family in FAMILIES and self.bound_time_limit is not None:
            yield bound_row(inst, self.bound_time_limit)

    def _toolbox_row(self, inst: Instance):
        p = inst.linear
        row = Row(inst.name, inst.family, p.n, nnz(p), PEER_RUN, PEER_TOL, False)
        try:
            if self._machine is None:
                self._machine = self.toolbox.machine
            run = self.toolbox.run(inst.name, repeats=self.repeats)
        except MEiCPError as exc:   # Octave failed or timed out on this instance: a result too
            row.message, row.status = f"failed: {exc}"[:300], "backend_error"
            return row, None
        x = np.asarray(run.x, dtype=float)
        lam = run.lam + inst.shift           # the stored (shifted) problem's λ
        ref = polish(p, lam, x, max_faces=16)   # None: no face to polish on (then λ itself)
        lam_ref = ref[0] if ref is not None else lam
        row.seconds, row.cpu_seconds = run.seconds, run.cpu_seconds
        row.setup_seconds = run.setup_seconds
        row.iterations, row.repeats = run.iterations, len(run.walls)
        row.residual = residual(p, lam, x)
        row.success = bool(row.residual <= PEER_TOL)
        row.lam, row.lam_ref = run.lam, lam_ref - inst.shift
        row.lam_error = abs(lam - lam_ref) / max(1.0, abs(lam_ref))
        row.status = "solved" if row.success else "stalled"
        capped = " (stopped at 10⁴ iterations)" if run.capped else ""
        row.message = f"this run: {self._machine}{capped}"
        return row, x


def _stored_row(inst: Instance) -> Row:
    p = inst.linear
    row = Row(inst.name, inst.family, p.n, nnz(p), PEER_STORED, PEER_TOL, False)
    f = peer.peer_figures().get(inst.name)
    if f is None:
        row.message, row.status = "refused: no stored figures for this instance", "refused"
        return row
    row.seconds, row.iterations = f["seconds"], f["iterations"]
    row.lam, row.residual = f["lam"], f["residual"]
    row.cpu_seconds = f["cpu_seconds"] if f["cpu_seconds"] is not None else float("nan")
    row.repeats = f["repeats"] or 0
    row.success = bool(row.residual <= PEER_TOL)
    row.status = "solved" if row.success else "stalled"
    row.message = f"stored figures: {f['machine']}; {f['date']}"
    return row


def bound_row(inst: Instance, time_limit: float):
    """meicp.largest once (no warm-up) within ``time_limit``: its λ, proven upper bound and
    certificate, unshifted."""
    p = inst.linear
    row = Row(inst.name, inst.family, p.n, nnz(p), BOUND_METHOD, 1e-10, False)
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        sol = largest(p, time_limit=time_limit)
    except MEiCPError as exc:
        row.message, row.status = f"refused: {exc}", "refused"
        return row, None
    row.seconds, row.cpu_seconds = time.perf_counter() - wall, time.process_time() - cpu
    row.repeats, row.iterations = 1, sol.nit
    row.lam, row.residual, row.success = sol.lam - inst.shift, sol.residual, sol.success
    row.upper_bound, row.certified = sol.upper_bound - inst.shift, bool(sol.certified)
    row.message = f"time limit {time_limit:g} s; {sol.message}"[:300]
    row.status = sol.status
    return row, sol.x


def _peer_methods(rows) -> list[str]:
    return [m for m in PEER_METHODS if any(r.method == m for r in rows)]


def performance_profile(rows, methods, family_filter=FAMILIES):
    """{method: (τ grid, ρ(τ))} over instances where at least one method succeeded; the peer's
    rows take part beside the methods' (polished, tol 1e-10) rows."""
    methods = [*methods, *_peer_methods(rows)]
    by_inst = {}
    for r in rows:
        if r.family in family_filter and r.method in methods \
                and (r.polish or r.method in PEER_METHODS):
            by_inst.setdefault(r.instance, {})[r.method] = r.seconds if r.success else np.inf
    ratios = {m: [] for m in methods}
    for res in by_inst.values():
        best = min(res.values())
        if not np.isfinite(best):
            continue
        for m in methods:
            ratios[m].append(res.get(m, np.inf) / best)
    tau = np.logspace(0, 3, 200)
    return {m: (tau, np.array([(np.array(v) <= t).mean() if v else 0.0 for t in tau])) for m,
            v in ratios.items()}


def _allowance(b: float) -> float:
    """The allowance of "λ is at least b": 1e-9 relative to b."""
    return 1e-9 * max(1.0, abs(b))


def peer_table(rows, methods) -> str:
    main = [r for r in rows if r.family in FAMILIES and r.polish and r.tol == 1e-10
            and r.method in methods]
    peers = {r.instance: r for r in rows if r.family in FAMILIES and r.method in PEER_METHODS}
    bounds = {r.instance: r for r in rows if r.family in FAMILIES and r.method == BOUND_METHOD}
    lines = []
    for inst in dict.fromkeys(r.instance for r in rows if r.family in FAMILIES):
        got, bound_row = peers.get(inst), bounds.get(inst)
        pr = got if got is not None and np.isfinite(got.seconds) else None   # the peer ran
        br = bound_row if bound_row is not None and bound_row.status != "refused" else None
        n = next(r.n for r in rows if r.instance == inst)
        line = dict(instance=inst, n=n, peer_s=pr.seconds if pr else "-",
                    peer_cpu_s=pr.cpu_seconds if pr else "-",
                    peer_it=pr.iterations if pr else "-",
                    peer_lam=f"{pr.lam:.10g}" if pr else "-",
                    peer_residual=pr.residual if pr else "-",
                    upper_bound=f"{br.upper_bound:.10g}" if br else "-",
                    certified=("yes" if br.certified else "no") if br else "-")
        for r in main:
            if r.instance != inst:
                continue
            if r.status == "refused":
                line[r.method] = "refused"
                continue
            speed = pr.seconds / r.seconds if pr is not None and r.seconds > 0 else np.nan
            at_peer = pr is None or r.lam >= pr.lam - _allowance(pr.lam)
            ok = "✓" if r.success and r.residual <= 1e-12 and at_peer else "✗"
            top = " ★" if (br is not None and br.certified and r.success
                           and r.lam >= br.upper_bound - _allowance(br.upper_bound)) else ""
            line[r.method] = (f"{r.seconds:.3g} s ({speed:.0f}×), {r.iterations} it, "
                              f"λ {r.lam:.10g}, res {r.residual:.1e} {ok}{top}")
        lines.append(line)
    out = table(lines,
                ["instance", "n", "peer_s", "peer_cpu_s", "peer_it", "peer_lam", "peer_residual",
                 "upper_bound", "certified", *methods])
    per = []
    for fam in dict.fromkeys(r.family for r in main):
        for m in methods:
            rs = [r for r in main if r.family == fam and r.method == m and r.status != "refused"]
            if not rs:
                continue
            with_peer = [r for r in rs if r.instance in peers
                         and np.isfinite(peers[r.instance].seconds)]
            certified = [r for r in rs if r.instance in bounds and bounds[r.instance].certified]
            fast = sum(1 for r in with_peer if r.success and r.residual <= 1e-12
                       and r.seconds * 10 <= peers[r.instance].seconds)
            at_peer = sum(1 for r in with_peer if r.success and r.lam >= peers[r.instance].lam
                          - _allowance(peers[r.instance].lam))
            at_bound = sum(1 for r in certified if r.success and r.lam
                           >= bounds[r.instance].upper_bound
                           - _allowance(bounds[r.instance].upper_bound))
            per.append(dict(family=fam, method=m, instances=len(rs),
                            success=f"{np.mean([r.success for r in rs]):.0%}",
                            residual_le_1e12=f"{np.mean([r.residual <= 1e-12 for r in rs]):.0%}",
                            lam_ge_peer=f"{at_peer}/{len(with_peer)}",
                            lam_at_certified_bound=f"{at_bound}/{len(certified)}",
                            shifted_geomean_s=shifted_geomean([r.seconds for r in rs]),
                            peer_shifted_geomean_s=shifted_geomean(
                                [peers[r.instance].seconds for r in with_peer]),
                            cpu_shifted_geomean_s=shifted_geomean(
                                [r.cpu_seconds for r in with_peer]),
                            peer_cpu_shifted_geomean_s=shifted_geomean(
                                [peers[r.instance].cpu_seconds for r in with_peer]),
                            at_least_10x_faster=f"{fast}/{len(with_peer)}"))
    return (_peer_note(peers.values(), bounds.values()) + "\n\n" +
            table(per,
                  ["family", "method", "instances", "success", "residual_le_1e12", "lam_ge_peer",
                        "lam_at_certified_bound", "shifted_geomean_s", "peer_shifted_geomean_s",
                        "cpu_shifted_geomean_s", "peer_cpu_shifted_geomean_s",
                   "at_least_10x_faster"])
            + "\n\n" + out)


def _peer_note(peer_rows, bound_rows) -> str:
    peer_rows, bound_rows = list(peer_rows), list(bound_rows)
    sources = sorted({r.message.split(" (stopped")[0] for r in peer_rows if r.status != "refused"
                      and r.message.startswith(("this run", "stored"))})
    limits = sorted({f"{r.family}: {r.message.split(';')[0]}" for r in bound_rows
                     if r.message.startswith("time limit")})
    run_here = any(r.method == PEER_RUN for r in peer_rows)
    return ("✓: residual ≤ 1e-12 and λ at least the peer's; ★: λ reaches the proven upper bound of "
            "an "
            "instance meicp.largest certified (the largest λ, proven). Every method runs from its "
            "own "
            "default start. Times are medians after a warm-up. The peer (BDCA toolbox, its "
            "published "
            "settings) was " + ("run in this run, interleaved with the methods, timed inside Octave"
                                if run_here else "NOT run: these are its STORED figures "
                                "(meicp/data/peer/peer_figures.csv)")
            + "; " + " | ".join(sources) + ". peer_residual is meicp's residual of its x. "
                                           "upper_bound, "
            "certified: meicp.largest once per instance (" + (", ".join(limits) or "not run")
            + ").")


def tables(rows, methods) -> dict[str, str]:
    return {"peer.md": peer_table(rows, methods)} if any(r.family in FAMILIES for r in rows) else {}


def plots(out, rows, methods, colors):
    if any(r.family in FAMILIES for r in rows):
        _profile_plot(out, rows, methods, colors)


def _profile_plot(out, rows, methods, colors):
    from matplotlib.figure import Figure  # no pyplot: no backend needed to write a file

    from ...plot import save_figure
    prof = performance_profile(rows, methods)
    fig = Figure(figsize=(6.5, 4.5), layout="tight")
    ax = fig.subplots()
    for m, (tau, rho) in prof.items():
        ax.step(tau, rho, where="post", color=colors.get(m, "k"), label=m,
                ls="--" if m in PEER_METHODS else "-")
    ax.set_xscale("log", base=2)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("τ (time / best time)")
    ax.set_ylabel("fraction of peer instances solved within τ")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title("Dolan–Moré performance profile, peer sets")
    save_figure(fig, out / "performance-profile.png")
