"""The files of ``meicp bench``: results.csv/.json/.npz, the tables and the plots of the suites
that ran (see meicp/bench/runner.py for the list).

results.csv is written row by row as each finishes (:class:`RowLog`: appended and flushed), so
an interrupted or crashed run leaves every finished row on disk; the JSON, the npz, the tables
and the plots are written at the end (of the finished rows, after an interruption too). A folder
that already holds a run's files is refused unless ``overwrite``, which removes them first: one
folder never mixes two runs.
"""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .._rows import RowWriter, claim_folder
from .._text import table
from . import machine
from .measure import BASELINES, COLUMNS, PEER_METHODS, Row, shifted_geomean
from .suites import SUITES

#: every file a run may write (the suites' tables and plots included)
OUTPUT_FILES = ("results.csv", "results.json", "results.npz", "summary.md", "peer.md", "scaling.md",
                "work-precision.png", "performance-profile.png", "scaling.png", "small.md",
                "small.png")


def prepare(out: Path, overwrite: bool = False) -> Path:
    """The output folder, made; one that holds a run's files is refused (before any work),
    unless ``overwrite``, which removes those files."""
    return claim_folder(out, OUTPUT_FILES, overwrite)


class RowLog:
    """results.csv written as the rows come (appended and flushed), the rows and xs kept."""

    def __init__(self, out: Path):
        self.path = Path(out) / "results.csv"
        self.rows: list[Row] = []
        self.xs: dict[str, np.ndarray] = {}
        self._csv = RowWriter(self.path, COLUMNS)

    def add(self, row, x=None):
        if x is not None:
            self.xs[f"x{len(self.rows)}"] = x
        self.rows.append(row)
        d = asdict(row)
        self._csv.write({k: d[k] for k in COLUMNS})

    def close(self):
        self._csv.close()


def write(out: Path, rows, xs, methods, echo: bool = True):
    """results.json (every field of every row, the machine), results.npz (the x of each row that
    has one, keyed x<row index>), and the suites' tables and plots; results.csv is RowLog's."""
    data = [asdict(r) for r in rows]
    x_of_row = {int(key[1:]): key for key in xs}
    for i, d in enumerate(data):
        d["x_key"] = x_of_row.get(i)
    with open(out / "results.json", "w") as f:
        json.dump(dict(machine=machine(), rows=data), f, indent=1, default=float)
    np.savez_compressed(out / "results.npz", **xs)
    # each table and plot only when its suite ran (a scaling-only run writes no empty peer table)
    texts = {}
    if any(r.family != "scaling" for r in rows):
        texts["summary.md"] = summary_table(rows, methods)
    for suite in SUITES.values():
        if hasattr(suite, "tables"):
            texts.update(suite.tables(rows, methods))
    for name, text in texts.items():
        (out / name).write_text(text)
    plots(out, rows, methods)
    if echo:
        print("\n\n".join(texts.values()))


def summary_table(rows, methods) -> str:
    """One row per family and method that ran (median residual, shifted geometric mean of the
    seconds, median time over one eigsh of the same pencil); a method refused on every instance
    of a family gets no row, only a note under the table (why, on how many)."""
    main = [r for r in rows if r.polish and r.tol == 1e-10 and r.family != "scaling"]
    eigsh = {r.instance: r.seconds for r in rows
             if r.method == "eigsh" and r.family != "scaling"}
    per, refused = [], []
    for fam in dict.fromkeys(r.family for r in main):
        for m in methods:
            rs = [r for r in main if r.family == fam and r.method == m]
            ran = [r for r in rs if r.status != "refused"]
            if len(ran) < len(rs):
                why = next(r.message for r in rs if r.status == "refused")
                refused.append(f"- {m} refused {len(rs) - len(ran)}/{len(rs)} {fam} instances "
                               f"({why.removeprefix('refused: ')[:120]})")
            if not ran:
                continue
            ratio = [r.seconds / eigsh[r.instance] for r in ran if r.instance in eigsh]
            per.append(dict(family=fam, method=m, ran=f"{len(ran)}/{len(rs)}",
                            success=f"{np.mean([r.success for r in ran]):.0%}",
                            median_residual=float(np.median([r.residual for r in ran])),
                            shifted_geomean_s=shifted_geomean([r.seconds for r in ran]),
                            median_time_over_eigsh=(float(np.median(ratio)) if ratio
                                                    else "-")))
    text = table(per, ["family", "method", "ran", "success", "median_residual",
                       "shifted_geomean_s", "median_time_over_eigsh"])
    return text + ("\n\n" + "\n".join(refused) if refused else "")


def plots(out: Path, rows, methods):
    """The work-precision plot and the plots of the suites that ran."""
    colors = {m: f"C{i % 10}" for i,
              m in enumerate(dict.fromkeys([*methods, *BASELINES, *PEER_METHODS]))}
    wp = [r for r in rows if not r.polish and r.method in methods and r.family != "scaling"
          and np.isfinite(r.seconds)]
    if wp:
        # the peer: one point (its own stopping rule), over the same instances
        on = {r.instance for r in wp}
        peer = [r for r in rows if r.method in PEER_METHODS and r.instance in on
                and np.isfinite(r.seconds)]
        _work_precision(out, wp, methods, colors, peer)
    for suite in SUITES.values():
        if hasattr(suite, "plots"):
            suite.plots(out, rows, methods, colors)


def _work_precision(out, wp, methods, colors, peer=()):
    from matplotlib.figure import Figure  # no pyplot: no backend needed to write a file

    from ..plot import save_figure
    fig = Figure(figsize=(11, 4.2), layout="tight")
    axes = fig.subplots(1, 2)
    for ax, key, label in ((axes[0], "residual", "residual"),
                           (axes[1], "lam_error", "eigenvalue error")):
        for m in methods:
            rs = [r for r in wp if r.method == m]
            tols = sorted({r.tol for r in rs}, reverse=True)
            pts = [(np.median([max(getattr(r, key), 1e-17) for r in rs if r.tol == t]),
                    np.median([r.seconds for r in rs if r.tol == t])) for t in tols]
            if pts:
                ax.loglog(*zip(*pts), "o-", color=colors[m], label=m)
        for m in PEER_METHODS:
            rs = [r for r in peer if r.method == m and np.isfinite(getattr(r, key))]
            if rs:
                ax.loglog(np.median([max(getattr(r, key), 1e-17) for r in rs]),
                          np.median([r.seconds for r in rs]), "*", ms=14, color=colors[m], label=m)
        ax.set_xlabel(f"achieved {label} (median over instances)")
        ax.set_ylabel("seconds (median)")
        ax.invert_xaxis()
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.suptitle("work-precision: tolerance 1e-4 … 1e-12, polish off"
                 + (" (★ the peer toolbox, its own stopping rule)" if peer else ""))
    save_figure(fig, out / "work-precision.png")
