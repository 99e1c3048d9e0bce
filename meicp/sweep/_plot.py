"""The phase diagram of a sweep: phase by two swept parameters (one panel per value of the
others; undecided points hollow), or the growth rate against one."""
from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import InputError
from ._run import RESULT_COLUMNS

#: the colour of each phase in the phase diagram (matplotlib colour names; "0.6" a grey)
PHASE_COLOURS = {"stable": "0.6", "folding": "tab:red", "boudinage": "tab:blue",
                 "other": "tab:olive", "undecided": "tab:purple", "error": "black"}

#: what each phase's legend entry says
PHASE_LABELS = {"stable": "stable (a proven bound λ < 0)", "folding": "folding (a growth mode)",
                "boudinage": "boudinage (a growth mode)", "other": "other growth mode",
                "undecided": "undecided (neither proven)", "error": "error (the point failed)"}

#: markers of the phase diagram: filled squares for proven phases, these for the rest
PHASE_MARKERS = {"undecided": "o", "error": "x"}

#: the units of the parameters the scenes share, for the axes of the phase diagram
UNITS = {"shortening": "strain", "extension": "strain", "shear": "shear strain γ",
         "stiffness_contrast": "layer/matrix stiffness", "viscosity_contrast":
         "layer/matrix viscosity", "nx": "points", "rows_layer": "rows", "wavelength":
         "length unit"}

#: the phase diagram draws at most this many panels (one per value of the other swept parameters)
MAX_PANELS = 12

def swept_names(rows: list[dict[str, Any]], names: Iterable[str]) -> list[str]:
    """The names among ``names`` whose value differs between rows."""
    return [k for k in names if len({json.dumps(r[k]) for r in rows}) > 1]

def axis_label(name: str) -> str:
    """A swept parameter's axis label: its name and its unit (UNITS) when the scenes share it.

    Parameters
    ----------
    name : str
        The parameter.

    Returns
    -------
    str
        E.g. "shortening (strain)"; the name alone for a parameter not in UNITS.
    """
    return f"{name} ({UNITS[name]})" if name in UNITS else name


def phase_diagram(rows: list[dict[str, Any]], path: str | Path, x: str | None = None,
                  y: str | None = None, title: str | None = None) -> Path:
    """Draw the phase of each point of a sweep by parameter, to a file.

    Over x and y the phase (stable, folding, boudinage, other; undecided points hollow, error
    points crosses; the fold or boudin wavelength written beside its point), one panel per
    combination of the other swept parameters; with only x swept, the growth rate against x.
    An axis with more than two values, all positive and spanning more than a factor 20, is
    logarithmic.

    Parameters
    ----------
    rows : list of dict
        The rows of :func:`sweep` (or of its CSV): the parameters and RESULT_COLUMNS.
    path : str or Path
        The file to write (format from its suffix, e.g. .png); its folder is made.
    x, y : str, optional
        The parameters of the axes. Default: the first and second swept parameters; y None
        when only one varies.
    title : str, optional
        The figure's title. Default: "phase by parameter".

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        No parameter varies across the rows; x or y is not a parameter of the sweep; or more
        than MAX_PANELS panels would be drawn.
    """
    from ..plot import new_axes, save_figure
    params = [k for k in rows[0] if k not in RESULT_COLUMNS]
    swept = swept_names(rows, params)
    if not swept:
        raise InputError("no parameter varies across the rows: nothing to draw.")
    x = x or swept[0]
    if y is None and len(swept) > 1:
        y = next(k for k in swept if k != x)
    for name in (x, y):
        if name is not None and name not in params:
            raise InputError(f"{name!r} is not a parameter of this sweep: choose from "
                             f"{', '.join(params)}.")
    others = [k for k in swept if k not in (x, y)]
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(", ".join(f"{k}={r[k]}" for k in others), []).append(r)
    if len(groups) > MAX_PANELS:
        raise InputError(f"{len(groups)} panels (one per value of {', '.join(others)}): at most "
                         f"{MAX_PANELS}; sweep fewer parameters or choose x and y.")
    ncol = min(3, len(groups))
    nrow = -(-len(groups) // ncol)
    # no pyplot, no backend
    fig, axes = new_axes(None, nrow, ncol, figsize=(max(4.6 * ncol, 7.5), 3.8 * nrow + 0.8))
    for ax, (label, group) in zip(axes, groups.items()):
        xs = np.array([float(r[x]) for r in group])
        if y is None:
            ys = np.array([r["growth_rate"] if np.isfinite(r["growth_rate"]) else 0.0
                           for r in group])
            ax.plot(xs, ys, color="0.7", lw=0.8, zorder=1, gid="guide")
            ax.set_ylabel("growth rate (1/time unit; 0: no growth)")
        else:
            ys = np.array([float(r[y]) for r in group])
            ax.set_ylabel(axis_label(y))
        for phase, colour in PHASE_COLOURS.items():
            sel = np.array([r["phase"] == phase for r in group])
            if not sel.any():
                continue
            marker = PHASE_MARKERS.get(phase, "s")
            if phase == "undecided":   # hollow: neither stability nor growth is proven here
                ax.scatter(xs[sel], ys[sel], s=70, marker=marker, facecolors="none",
                           edgecolors=colour, linewidths=1.5, label=PHASE_LABELS[phase], zorder=3)
            else:
                ax.scatter(xs[sel], ys[sel], s=70, c=colour, marker=marker,
                           label=PHASE_LABELS[phase], zorder=2,
                           edgecolors="none" if phase != "error" else None)
        if y is not None:
            numbered = False
            for r, xv, yv in zip(group, xs, ys):
                if r["phase"] in ("folding", "boudinage") and np.isfinite(r["wavelength"]):
                    ax.annotate(f"{r['wavelength']:.0f}", (xv, yv), textcoords="offset points",
                                xytext=(0, 7), ha="center", fontsize=6)
                    numbered = True
            if numbered:                          # the numbers get their own legend entry
                ax.plot([], [], ls="none", marker="$27$", ms=10, color="k",
                        label="number: wavelength of the fold or boudin (length unit)")
            if len({float(v) for v in ys}) > 2 and min(ys) > 0 and max(ys) / min(ys) > 20:
                ax.set_yscale("log")
        if len({float(v) for v in xs}) > 2 and min(xs) > 0 and max(xs) / min(xs) > 20:
            ax.set_xscale("log")
        ax.set_xlabel(axis_label(x))
        ax.set_title(label or "", fontsize=8)
    for ax in axes[len(groups):]:
        ax.axis("off")
    handles, labels = [], []                      # one legend for every panel, below them
    for ax in axes[:len(groups)]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 3), fontsize=8)
    fig.suptitle(title or "phase by parameter", fontsize=10)
    return save_figure(fig, path)
