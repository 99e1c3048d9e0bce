"""Figures of scenes, modes and trajectories: the seed's Figures 1A/1B and 2A, a block spy plot of
the adjacency matrix, eigenmodes drawn over the mesh, and a trajectory of meicp.dynamics (growth
curves, frames of the deforming mesh, an animation).

Every function draws into ``ax`` (an Axes, or a sequence of Axes for a figure of several
panels) or, without it, into a new ``matplotlib.figure.Figure``, and returns the figure; writing
a file is the caller's choice (``save_figure``). New figures are made without pyplot, so they
need no backend and importing this module selects none: in a notebook or a GUI, pass an Axes of
your own (``fig, ax = plt.subplots()``) or display the returned figure.

Every figure explains itself (tests/test_figures.py holds them to it): axes labelled with their
unit, a title that says what is shown, a legend entry for every kind of mark, placed beside or
below the data (``legend_beside``), tight margins in the file (``save_figure``). A mark that the
labels explain instead (a zero line, block outlines) carries the gid GUIDE.

Over 400 lines: one room, the figures of the model and its solutions, sharing the drawing of
meshes, materials, boundaries and legends; each function is short, and most of the length is
the labels and legends that make a figure readable and the numpydoc sections of the public
functions (about a third of the lines)."""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from numpy.typing import ArrayLike

from ._errors import InputError
from .assembly import MATERIAL_A

if TYPE_CHECKING:
    import scipy.sparse as sp

    from .dynamics import Trajectory
    from .physics import Amplitudes, ModeShape, ShearPoint, ShearStep
    from .scenes import Scene

#: the axis labels of a drawing in the plane: scenes are in their own length unit (the lattice
#: spacing of the lattice scenes, the box of the seed's random points)
X_LABEL, Y_LABEL = "x (length unit of the scene)", "y (length unit of the scene)"
#: the colours of the bonds by the materials at their ends (deformed meshes, figure 2)
BOND_COLOURS = {"A": "tab:red", "B": "cornflowerblue", "A–B": "tab:purple"}
#: an artist with this gid is a guide (a zero line, a block outline) that the axis labels or
#: the title explain, not a kind of data that needs a legend entry
GUIDE = "guide"


def new_axes(ax: Any, nrows: int = 1, ncols: int = 1, *,
             figsize: tuple[float, float] = (7, 4.5), what: str = "this figure",
             **subplots: Any) -> tuple[Any, list[Axes]]:
    """The figure and the nrows·ncols Axes to draw in: the caller's ``ax``, or a new Figure.

    The caller's ``ax`` is one Axes when one panel is drawn, else a sequence of exactly that
    many; a new Figure has constrained layout (so that a legend beside the axes keeps its room;
    no pyplot) and ``fig.subplots(nrows, ncols, **subplots)``.

    Parameters
    ----------
    ax : Axes or sequence of Axes or None
        The caller's Axes, or None for a new figure (anything else: InputError; hence typed
        Any, as it is checked here).
    nrows, ncols : int, optional
        The panels' grid.
    figsize : tuple of float, optional
        A new figure's size, inches (width, height).
    what : str, optional
        The drawing's name, for the error message.
    **subplots
        More keyword arguments of ``Figure.subplots`` (sharex, height_ratios, ...).

    Returns
    -------
    fig : Figure
        ``ax``'s figure (a SubFigure when the caller's Axes lie in one), or the new one.
    axes : list of Axes
        nrows·ncols Axes, row by row.

    Raises
    ------
    InputError
        ``ax`` is not one Axes or a sequence of as many Axes as there are panels.
    """
    count = nrows * ncols
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        return fig, list(fig.subplots(nrows, ncols, squeeze=False, **subplots).ravel())
    is_sequence = isinstance(ax, (Sequence, np.ndarray)) and not isinstance(ax, str)
    axes = [ax] if isinstance(ax, Axes) else list(np.ravel(ax)) if is_sequence else None
    if axes is None or len(axes) != count or not all(isinstance(a, Axes) for a in axes):
        got = type(ax).__name__ if axes is None else f"{len(axes)} item(s)"
        raise InputError(f"{what} draws {count} panel(s): pass ax= as "
                         f"{'one Axes' if count == 1 else f'a sequence of {count} Axes'} (or leave "
                         "it "
                         f"out for a new figure), got {got}.")
    return axes[0].figure, axes


def plane_figsize(points: ArrayLike, width: float = 9.0, extra: float = 1.0,
                  ncols: int = 1) -> tuple[float, float]:
    """A figure size for a drawing of ``points`` at equal aspect in ``ncols`` panels side by side.

    ``width`` wide, as tall as the points' extent needs (within 2.2 … 1.2·width inches) plus
    ``extra`` for titles and legend.

    Parameters
    ----------
    points : array_like
        The points drawn, (n, 2).
    width : float, optional
        The figure's width, inches.
    extra : float, optional
        Inches added to the height for titles and legend.
    ncols : int, optional
        The panels side by side.

    Returns
    -------
    tuple of float
        (width, height) in inches.
    """
    span = np.ptp(points, axis=0) + 1e-12
    tall = 0.8 * (width / ncols) * span[1] / span[0]
    return width, float(np.clip(tall + extra, 2.2, 1.2 * width))


def legend_beside(ax: Axes, *, below: bool | np.bool_ = False, **kwargs: Any) -> Legend:
    """A legend outside the data: to the right of the Axes, or below them; it never covers a point.

    ``below`` (for wide drawings) puts it under the figure when the Axes are the figure's only
    ones and it has a layout engine; otherwise the legend goes to the right.

    Parameters
    ----------
    ax : Axes
        The Axes whose labelled artists the legend lists.
    below : bool, optional
        Put it below rather than to the right.
    **kwargs
        More keyword arguments of ``legend`` (fontsize 8 by default).

    Returns
    -------
    Legend
        The legend (the figure's when below, else the Axes').
    """
    kwargs.setdefault("fontsize", 8)
    handles, labels = ax.get_legend_handles_labels()
    if below and len(ax.figure.axes) == 1 and ax.figure.get_layout_engine() is not None:
        return ax.figure.legend(handles, labels, loc="outside lower center",
                                ncol=min(len(handles), 3) or 1, **kwargs)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)


def _plane(ax):
    ax.set_aspect("equal")
    ax.set_xlabel(X_LABEL)
    ax.set_ylabel(Y_LABEL)


def _segments(points, pairs):
    return np.stack([points[pairs[:, 0]], points[pairs[:, 1]]], axis=1)


def _bond_kinds(scene, pairs) -> dict[str, np.ndarray]:
    """The bonds by the materials at their ends ("A", "B", "A–B"), only the kinds present."""
    ends = scene.labels[pairs]
    a = ends == MATERIAL_A
    kinds = {"A": a.all(axis=1), "B": (~a).all(axis=1), "A–B": a.any(axis=1) & ~a.all(axis=1)}
    return {k: sel for k, sel in kinds.items() if sel.any()}


def _draw_bonds(ax, scene, points, pairs=None, *, width: float = 0.9, what: str = "bonds"):
    """The bonds at ``points``, coloured by the materials at their ends, each kind labelled."""
    pairs = scene.bonds if pairs is None else pairs
    kinds = _bond_kinds(scene, pairs)
    for kind, sel in kinds.items():
        label = (f"{what}, material {kind}" if kind != "A–B"
                 else f"{what} between A and B (interface)")
        ax.add_collection(LineCollection(_segments(points, pairs[sel]), colors=BOND_COLOURS[kind],
                                         linewidths=width * (1.6 if kind == "A" else 0.8),
                                         label=label))


def _draw_points(ax, scene, numbers: bool):
    pts, lab = scene.points, scene.labels
    a = lab == MATERIAL_A
    ax.scatter(pts[a, 0], pts[a, 1], s=30, marker="o", c="tab:red", zorder=3,
               label="point of material A")
    if (~a).any():
        ax.scatter(pts[~a, 0], pts[~a, 1], s=30, marker="s", c="tab:blue", zorder=3,
                   label="point of material B")
    if numbers and len(pts) <= 60:
        for k, (x, y) in enumerate(pts):
            ax.annotate(str(k + 1), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    _plane(ax)


def figure1(scene: Scene, *, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """Seed Figure 1: (A) every pair within range and the ones dropped, (B) the bonds kept.

    (A) draws the pairs the reduction drops in dashed orange; (B) the bonds kept, at most
    ``max_bonds`` per point. Point numbers (1-based) are written beside up to 60 points.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The point model.
    ax : sequence of two Axes, optional
        Where to draw (default: a new figure).

    Returns
    -------
    Figure
        The figure drawn in.
    """
    pairs, kept = scene.in_range_pairs, scene.bonds
    fig, axes = new_axes(ax, 1, 2, figsize=plane_figsize(scene.points, 11.0, 1.8, ncols=2),
                         what="figure1")
    deg_range = np.bincount(pairs.ravel(), minlength=scene.n_points)
    deg = np.bincount(kept.ravel(), minlength=scene.n_points)
    def keys(p):
        p = np.sort(p, axis=1).astype(np.int64)
        return p[:, 0] * scene.n_points + p[:, 1]
    dropped = ~np.isin(keys(pairs), keys(kept))
    left, right = axes
    left.add_collection(LineCollection(_segments(scene.points, pairs[~dropped]), colors="0.45",
                                       linewidths=0.8, label="pair within range, kept"))
    if dropped.any():
        left.add_collection(LineCollection(_segments(scene.points, pairs[dropped]),
                                           colors="tab:orange", linewidths=1.2,
                                           linestyles="dashed",
                                           label="pair within range, dropped"))
    _draw_points(left, scene, numbers=True)
    left.set_title(f"(A) {len(pairs)} pairs within range {scene.radius:g}, up to {deg_range.max()}"
                   f" per point; {dropped.sum()} dropped", fontsize=9)
    right.add_collection(LineCollection(_segments(scene.points, kept), colors="0.45",
                                        linewidths=0.8, label="bond kept"))
    _draw_points(right, scene, numbers=True)
    right.set_title(f"(B) {len(kept)} bonds after the reduction to <= {scene.max_bonds} per "
                    f"point (up to {deg.max()})", fontsize=9)
    handles, labels = [], []
    for panel in axes:
        for h, lab in zip(*panel.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    if ax is None:                                # the caller's figure keeps the caller's title
        fig.suptitle(f"{scene.name}: {scene.n_points} material points, every pair within range "
                     f"(A) and the bonds kept (B)", fontsize=10)
    return fig


def reduction_drops(scene: Scene) -> int:
    """How many pairs within range the reduction to ``max_bonds`` per point drops.

    :func:`figure1` has nothing to show when none.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The point model.

    Returns
    -------
    int
        The number of pairs within range that are not bonds.
    """
    return int(len(scene.in_range_pairs) - len(scene.bonds))


def figure2(scene: Scene, *, ax: Axes | Sequence[Axes] | None = None) -> Figure:
    """Seed Figure 2A: two materials in contact, the interface's bonds in black.

    The other bonds are dashed; fixed and contact dofs marked. The legend is below the mesh.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        A scene of two materials.
    ax : Axes, optional
        Where to draw (default: a new figure).

    Returns
    -------
    Figure
        The figure drawn in.
    """
    fig, (ax,) = new_axes(ax, figsize=plane_figsize(scene.points, 9.0, 1.6), what="figure2")
    inter = scene.interface_bonds()
    seg = _segments(scene.points, scene.bonds)
    ax.add_collection(LineCollection(seg[~inter], colors="0.6", linewidths=0.7,
                                     linestyles="dashed", label="bond within one material"))
    ax.add_collection(LineCollection(seg[inter], colors="k", linewidths=1.4,
                                     label="bond between A and B (interface)"))
    _draw_points(ax, scene, numbers=False)
    _draw_boundary(ax, scene)
    legend_beside(ax, below=True)
    ax.set_title(f"{scene.name}: materials A and B, {inter.sum()} interface bonds of "
                 f"{len(inter)}", fontsize=10)
    return fig


def _draw_boundary(ax, scene):
    b = scene.boundary
    fixed_pts = np.unique(b.fixed // 2)
    contact_pts = np.unique(b.contact // 2)
    pts = scene.points
    if fixed_pts.size:
        ax.scatter(pts[fixed_pts, 0], pts[fixed_pts, 1], s=90, marker="x", c="k", zorder=4,
                   label="point with a fixed dof")
    if contact_pts.size:
        ax.scatter(pts[contact_pts, 0], pts[contact_pts, 1], s=90, marker="^", facecolors="none",
                   edgecolors="tab:green", zorder=4, label="point with a contact dof")


def spy(scene: Scene, matrix: sp.spmatrix | sp.sparray | None = None, *,
        ax: Axes | Sequence[Axes] | None = None, title: str | None = None) -> Figure:
    """Spy plot of the adjacency matrix (or ``matrix``): a dot per stored nonzero.

    The 2×2 node blocks are outlined up to 80 rows.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The point model (its adjacency matrix is the default).
    matrix : scipy sparse matrix or array, optional
        Another 2n × 2n matrix of the scene (sparse: its stored nonzeros are counted).
    ax : Axes, optional
        Where to draw (default: a new figure).
    title : str, optional
        The title (default: the matrix's name, size and nonzeros).

    Returns
    -------
    Figure
        The figure drawn in.
    """
    M = scene.adjacency if matrix is None else matrix
    n = M.shape[0]
    fig, (ax,) = new_axes(ax, figsize=(5.5, 5.8), what="spy")
    ax.spy(M, markersize=max(0.5, 120 / n), precision=0)
    if n <= 80:
        for k in range(0, n + 1, 2):
            ax.axhline(k - 0.5, color="0.85", lw=0.4, gid=GUIDE)
            ax.axvline(k - 0.5, color="0.85", lw=0.4, gid=GUIDE)
    ax.set_xlabel("column (dof index: 2i for x, 2i+1 for y of point i, 0-based)", fontsize=8)
    ax.set_ylabel("row (dof index, as the columns)", fontsize=8)
    blocks = ", grey lines: the 2×2 block of each pair of points" if n <= 80 else ""
    ax.set_title(title or f"adjacency matrix of {scene.name}: {n}×{n}, {M.nnz} nonzeros "
                          f"(dots){blocks}", fontsize=9)
    return fig


def _magnified(scene, u, share: float, amplitude):
    """The magnification that draws the largest displacement as ``share`` of the body's smaller
    extent (a mode of a long layer stays within its height)."""
    extent = np.ptp(scene.points, axis=0)
    span = max(extent[extent > 1e-12].min() if (extent > 1e-12).any() else 1.0, 1e-12)
    peak = np.abs(u).max()
    return amplitude if amplitude is not None else (share * span / peak if peak > 0 else 0.0)


def _draw_mode(ax, scene, u, amp, *, arrow_width: float, arrow_alpha: float = 1.0):
    """The rest mesh (grey), the deformed mesh coloured by material, the displacement arrows and
    the boundary, every kind labelled for the legend."""
    pts = scene.points
    ax.add_collection(LineCollection(_segments(pts, scene.bonds), colors="0.82", linewidths=0.5,
                                     label="bonds at rest"))
    _draw_bonds(ax, scene, pts + amp * u, width=0.8, what=f"bonds deformed ×{amp:.3g}")
    ax.quiver(pts[:, 0], pts[:, 1], u[:, 0], u[:, 1], angles="xy", scale_units="xy",
              scale=1 / amp if amp else 1, width=arrow_width, color="tab:orange",
              alpha=arrow_alpha, zorder=3, label=f"displacement of a point (arrow, ×{amp:.3g})")
    _draw_boundary(ax, scene)
    _plane(ax)
    ax.autoscale_view()


def mode(scene: Scene, x: ArrayLike, *, ax: Axes | Sequence[Axes] | None = None,
         title: str | None = None, amplitude: float | None = None) -> Figure:
    """An eigenmode over the mesh: the rest state in grey and the deformed bonds.

    The deformed bonds are coloured by the materials at their ends (a layer shows as its own
    colour), with an arrow per point and the fixed (✕) and contact (△) points; the legend
    beside the mesh.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The point model.
    x : array_like
        The mode on the scene's kept dofs (as ``Solution.x``).
    ax : Axes, optional
        Where to draw (default: a new figure).
    title : str, optional
        The title (default: the scene's name and the magnification).
    amplitude : float, optional
        The magnification of the displacements (default: the largest drawn as a tenth of the
        body's smaller extent).

    Returns
    -------
    Figure
        The figure drawn in.
    """
    u = scene.expand(x).reshape(-1, 2)
    amp = _magnified(scene, u, 0.1, amplitude)
    fig, (ax,) = new_axes(ax, figsize=plane_figsize(scene.points, 10.0, 1.0), what="mode")
    _draw_mode(ax, scene, u, amp, arrow_width=0.003 if len(u) < 200 else 0.0015)
    legend_beside(ax, below=np.ptp(scene.points[:, 0]) > 2 * np.ptp(scene.points[:, 1]))
    ax.set_title(title or f"{scene.name}: a mode, displacements magnified ×{amp:.3g}",
                 fontsize=9)
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 130) -> Path:
    """Write a figure to ``path`` with tight margins, making its folder.

    The format comes from the suffix (PNG at 130 dpi by default); the margins are the
    drawing's bounding box, a legend beside it included. A figure of pyplot's is closed after,
    so that a loop of figures does not pile up.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str or Path
        The file to write.
    dpi : int, optional
        Dots per inch of a raster format.

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.08)
    if getattr(fig.canvas, "manager", None) is not None:      # made by pyplot: release it
        import matplotlib.pyplot as plt
        plt.close(fig)
    return path


def layer_mode(scene: Scene, x: ArrayLike, shape: ModeShape, *,
               ax: Axes | Sequence[Axes] | None = None, title: str | None = None,
               amplitude: float | None = None) -> Figure:
    """A mode of a layered scene: the deformed mesh over the rest state, and the layer's profiles.

    Above, the bonds coloured by material (the layer is material A), an arrow per point; below,
    the layer's profiles from meicp.physics.classify_mode (normal displacement w, stretch,
    thickening) with the mode's kind and wavelength.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        A scene with a layer.
    x : array_like
        The mode on the scene's kept dofs.
    shape : meicp.physics.ModeShape
        ``classify_mode(scene, x)``.
    ax : sequence of two Axes, optional
        Where to draw, mesh and profiles (default: a new figure).
    title : str, optional
        The upper panel's title.
    amplitude : float, optional
        The magnification of the displacements (default: the largest drawn as a tenth of the
        body's smaller extent).

    Returns
    -------
    Figure
        The figure drawn in.
    """
    u = scene.expand(x).reshape(-1, 2)
    amp = _magnified(scene, u, 0.1, amplitude)
    fig, (top, bottom) = new_axes(ax, 2, 1, figsize=(10, 6.0), height_ratios=[1.2, 1],
                                  what="layer_mode")
    _draw_mode(top, scene, u, amp, arrow_width=0.0015, arrow_alpha=0.6)
    legend_beside(top)
    top.set_title(title or f"{scene.name}: mode ×{amp:.3g} (the layer: material A)", fontsize=9)
    scale = max(np.abs(shape.normal).max(), np.abs(shape.parallel).max(), 1e-300)
    bottom.axhline(0, color="0.7", lw=0.6, gid=GUIDE)
    bottom.plot(shape.x, shape.normal / scale, "-o", ms=2.5, label="w (layer-normal displacement)")
    bottom.plot(shape.x, shape.parallel / scale, "-", label="layer-parallel displacement")
    s_scale = max(np.abs(shape.stretch).max(), np.abs(shape.thickening).max(), 1e-300)
    bottom.plot(shape.x, shape.stretch / s_scale, "--", label="stretch (strain, scaled)")
    bottom.plot(shape.x, shape.thickening / s_scale, ":", label="thickening (strain, scaled)")
    bottom.set_xlabel(f"x along the layer ({X_LABEL[3:-1]})")
    bottom.set_ylabel("profile (scaled to its largest value)")
    legend_beside(bottom)
    wl = f", wavelength {shape.wavelength:.3g}" if np.isfinite(shape.wavelength) else ""
    bottom.set_title(f"the layer's profiles: {shape.kind}{wl}; {shape.sign_changes} sign changes "
                     f"of w, normal share {shape.normal_fraction:.2f}, parallel share "
                     f"{shape.parallel_fraction:.2f}", fontsize=9)
    return fig


# -- trajectories (meicp.dynamics)
# ------------------------------------------------------------------
def _magnification(scene, U, magnify):
    span = max(np.ptp(scene.points[:, 0]), np.ptp(scene.points[:, 1]), 1e-12)
    peak = np.abs(U).max()
    return magnify if magnify is not None else (0.15 * span / peak if peak > 0 else 1.0)


def plot_growth(curves: Sequence[Mapping[str, Any]], *,
                ax: Axes | Sequence[Axes] | None = None, rate: float | None = None,
                eps: float | None = None, deviation: bool = True,
                title: str | None = None) -> Figure:
    """|amplitude| against time on a log axis beside the predicted ε·e^{λt}.

    With ``deviation`` a second panel shows a(t)/(ε·e^{λt}) − 1 for every curve, where the
    differences between time steps show.

    Parameters
    ----------
    curves : sequence of mapping
        Each with keys "t" (times), "amplitude" (the mode's amplitude at those times, length
        unit) and "label".
    ax : Axes or sequence of Axes, optional
        One Axes per panel (default: a new figure).
    rate : float, optional
        λ, the predicted growth rate (per time unit); None draws no prediction.
    eps : float, optional
        ε, the predicted amplitude at t = 0 (default: the first curve's |a(0)|).
    deviation : bool, optional
        Draw the deviation panel (when there is a rate).
    title : str, optional
        The upper panel's title.

    Returns
    -------
    Figure
        The figure drawn in.
    """
    panels = 2 if (deviation and rate is not None) else 1
    what = ("plot_growth with its deviation panel (deviation=False for one)" if panels == 2
            else "plot_growth")
    fig, axes = new_axes(ax, panels, 1, figsize=(7, 4.5 if panels == 1 else 6.5), sharex=True,
                         height_ratios=[2, 1][:panels], what=what)
    ax = axes[0]
    if eps is None and rate is not None:
        eps = abs(float(np.asarray(curves[0]["amplitude"])[0]))
    t_max = max(np.asarray(c["t"])[-1] for c in curves)
    for c in curves:
        t, a = np.asarray(c["t"]), np.asarray(c["amplitude"])
        line, = ax.semilogy(t, np.abs(a), lw=1.6, label=c["label"])
        if panels == 2:
            axes[1].plot(t, a / (eps * np.exp(rate * t)) - 1.0, lw=1.2, color=line.get_color(),
                            label=c["label"])
    if rate is not None:
        t = np.linspace(0.0, t_max, 200)
        ax.semilogy(t, eps * np.exp(rate * t), ls="--", color="k", lw=1,
                    label=f"predicted ε·e^(λt), λ = {rate:.6g}")
    ax.set_ylabel("|mode amplitude| (length unit, log scale)")
    ax.grid(True, which="both", alpha=0.3)
    legend_beside(ax)
    ax.set_title(title or "growth of a perturbation", fontsize=10)
    if panels == 2:
        axes[1].axhline(0.0, color="0.6", lw=0.6, gid=GUIDE)
        axes[1].set_ylabel("a(t) / (ε·e^(λt)) − 1 (relative)")
        axes[1].grid(True, alpha=0.3)
        legend_beside(axes[1])
        axes[1].set_title("deviation from the predicted growth", fontsize=9)
    axes[-1].set_xlabel("t (time unit of the scene)")      # the panels share it
    return fig


def plot_frames(scene: Scene, traj: Trajectory, *, ax: Axes | Sequence[Axes] | None = None,
                frames: int = 6, magnify: float | None = None,
                title: str | None = None) -> Figure:
    """A frame sequence of the deforming mesh: the bonds at ``frames`` evenly spaced stored times.

    One magnification for all frames, so that growth shows as growth.

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The point model.
    traj : meicp.dynamics.Trajectory
        Its trajectory.
    ax : sequence of Axes, optional
        One Axes per frame (default: a new figure).
    frames : int, optional
        The number of frames (fewer when the trajectory stores fewer times).
    magnify : float, optional
        The magnification (default: the largest displacement drawn as 15% of the body's size).
    title : str, optional
        A new figure's title.

    Returns
    -------
    Figure
        The figure drawn in.
    """
    idx = frame_indices(traj, frames)
    pts = scene.points
    mag = _magnification(scene, traj.u[idx], magnify)
    span = max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1]), 1e-12)
    shapes = pts + mag * traj.u[idx].reshape(len(idx), -1, 2)
    lo = np.minimum(shapes.min(axis=(0, 1)), pts.min(axis=0)) - 0.05 * span
    hi = np.maximum(shapes.max(axis=(0, 1)), pts.max(axis=0)) + 0.05 * span
    panel_height = plane_figsize(np.stack([lo, hi]), 8.0, 0.5)[1]
    fig, axes = new_axes(ax, len(idx), 1, figsize=(8, 1.0 + panel_height * len(idx)),
                         what="plot_frames")
    for panel, k, shape in zip(axes, idx, shapes):
        panel.add_collection(LineCollection(_segments(pts, scene.bonds), colors="0.82",
                                            linewidths=0.5, label="bonds at rest"))
        _draw_bonds(panel, scene, shape, width=0.8, what=f"bonds deformed ×{mag:.3g}")
        _draw_boundary(panel, scene)
        _plane(panel)
        panel.xaxis.label.set_fontsize(7)
        panel.yaxis.label.set_fontsize(7)
        panel.set_xlim(lo[0], hi[0])              # one frame for all: growth shows as growth
        panel.set_ylim(lo[1], hi[1])
        panel.set_title(f"t = {traj.t[k]:.3g}", fontsize=8)
        panel.tick_params(labelsize=6)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 3), fontsize=8)
    if ax is None:                                # the caller's figure keeps the caller's title
        fig.suptitle(title or f"{scene.name}: deformed mesh (displacements ×{mag:.3g})",
                     fontsize=10)
    return fig


def frame_indices(traj: Trajectory, frames: int) -> np.ndarray:
    """``frames`` evenly spaced indices into the trajectory's stored times.

    Parameters
    ----------
    traj : meicp.dynamics.Trajectory
        The trajectory.
    frames : int
        How many indices (fewer when it stores fewer times).

    Returns
    -------
    ndarray of int
        Distinct indices, increasing (the first and the last stored time among them when
        ``frames`` >= 2).
    """
    return np.unique(np.linspace(0, traj.t.size - 1, max(int(frames), 1)).round().astype(int))


def animate(scene: Scene, traj: Trajectory, path: str | Path | None = None, *,
            ax: Axes | Sequence[Axes] | None = None, frames: int = 40,
            magnify: float | None = None, fps: int = 10) -> FuncAnimation:
    """The deforming mesh as an animation, one magnification for all frames.

    ``.save(...)`` the animation, or show it in a notebook with ``.to_jshtml()``; with ``path``
    it is first written there as an animated GIF (matplotlib's Pillow writer).

    Parameters
    ----------
    scene : meicp.scenes.Scene
        The point model.
    traj : meicp.dynamics.Trajectory
        Its trajectory.
    path : str or Path, optional
        A GIF file to write.
    ax : Axes, optional
        Where to draw (default: a new figure).
    frames : int, optional
        The number of frames (fewer when the trajectory stores fewer times).
    magnify : float, optional
        The magnification (default: the largest displacement drawn as 15% of the body's size).
    fps : int, optional
        Frames a second of the GIF.

    Returns
    -------
    FuncAnimation
        The animation; its figure is ``ax``'s or a new one.
    """
    idx = frame_indices(traj, frames)
    pts = scene.points
    mag = _magnification(scene, traj.u[idx], magnify)
    span = max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1]), 1e-12)
    lo, hi = pts.min(axis=0) - 0.2 * span, pts.max(axis=0) + 0.2 * span
    fig, (ax,) = new_axes(ax, figsize=plane_figsize(np.stack([lo, hi]), 8.0, 1.6), what="animate")
    ax.add_collection(LineCollection(_segments(pts, scene.bonds), colors="0.85", linewidths=0.5,
                                     label="bonds at rest"))
    moving = LineCollection(_segments(pts, scene.bonds), colors="tab:purple", linewidths=0.8,
                            label=f"bonds at time t (displacements ×{mag:.3g})")
    ax.add_collection(moving)
    _draw_boundary(ax, scene)
    _plane(ax)
    legend_beside(ax, below=True)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    label = ax.set_title("", fontsize=9)

    def draw(k):
        moving.set_segments(_segments(pts + mag * traj.u[k].reshape(-1, 2), scene.bonds))
        label.set_text(f"{scene.name}: t = {traj.t[k]:.3g} (displacements ×{mag:.3g})")
        return moving, label

    anim = FuncAnimation(fig, draw, frames=idx, blit=False)
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        anim.save(path, writer=PillowWriter(fps=fps))
    return anim


# -- folding and necking against the continuum theory (meicp.physics, meicp.bench.theory) -------
def _plain_log_axis(axis) -> None:
    """A log-scaled axis labelled 2, 5, 10, 20, … in plain numbers (no minor labels)."""
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter
    axis.axes.set_xscale("log") if axis is axis.axes.xaxis else axis.axes.set_yscale("log")
    axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(ScalarFormatter())
    axis.set_minor_formatter(NullFormatter())


_CONTRAST_COLOURS = {10.0: "tab:blue", 25.0: "tab:green", 100.0: "tab:orange",
                     1000.0: "tab:red"}


def theory_growth(rows: Iterable[Mapping[str, Any]], *,
                  ax: Axes | Sequence[Axes] | None = None,
                  title: str | None = None) -> Figure:
    """Growth rate d ln A/dt (units of ε̇) against λ/h: the lattice's points on the theory's curves.

    The points are rows of ``python -m meicp.bench.physics theory``'s theory.csv, the curves
    meicp.physics.growth_rate (dotted: the thin plate); one panel per loading and layer
    exponent, one colour per contrast R; filled markers and solid curves for a Newtonian
    matrix, hollow markers and dashed curves for a matrix of the layer's exponent.

    Parameters
    ----------
    rows : iterable of mapping
        The table's rows, with keys loading, layer_exponent, matrix_exponent,
        viscosity_contrast, wavelength_over_thickness and growth_lattice.
    ax : sequence of Axes, optional
        Two rows of Axes, one per layer exponent in each (six for the table's three
        exponents; default: a new figure).
    title : str, optional
        A new figure's title.

    Returns
    -------
    Figure
        The figure drawn in.

    Raises
    ------
    InputError
        No rows.
    """
    from .physics import EXTENSION, SHORTENING, growth_rate, power_law_thin_plate
    rows = list(rows)
    if not rows:
        raise InputError("theory_growth needs the rows of a theory table.")
    exps = sorted({float(r["layer_exponent"]) for r in rows})
    fig, axes = new_axes(ax, 2, len(exps), figsize=(4.2 * len(exps), 7.6),
                         what="theory_growth")
    from matplotlib.lines import Line2D
    for row_i, loading in enumerate((SHORTENING, EXTENSION)):
        for col_i, n in enumerate(exps):
            panel = axes[row_i * len(exps) + col_i]
            sel = [r for r in rows if r["loading"] == loading and float(r["layer_exponent"]) == n]
            for R in sorted({float(r["viscosity_contrast"]) for r in sel}):
                colour = _CONTRAST_COLOURS.get(R, "k")
                for nm in sorted({float(r["matrix_exponent"]) for r in sel
                                  if float(r["viscosity_contrast"]) == R}):
                    pts = sorted((float(r["wavelength_over_thickness"]),
                                  float(r["growth_lattice"])) for r in sel
                                 if float(r["viscosity_contrast"]) == R
                                 and float(r["matrix_exponent"]) == nm)
                    w = np.array([p[0] for p in pts])
                    grid = np.geomspace(0.8 * w.min(), 1.15 * w.max(), 160)
                    q = growth_rate(grid, R, loading=loading, layer_exponent=n,
                                    matrix_exponent=nm)
                    sign = 1.0 if loading == SHORTENING else -1.0
                    newtonian_matrix = nm == 1.0
                    panel.plot(grid, sign * (1.0 + q), "-" if newtonian_matrix else "--",
                               color=colour, lw=1.2)
                    if loading == SHORTENING and newtonian_matrix:
                        thin = power_law_thin_plate(grid, R, n, nm)
                        panel.plot(grid, 1.0 + thin, ":", color=colour, lw=1.0)
                    panel.plot(w, [p[1] for p in pts], "o", ms=4.5, color=colour,
                               mfc=colour if newtonian_matrix else "white", mew=1.1)
            _plain_log_axis(panel.xaxis)
            if loading == SHORTENING:
                _plain_log_axis(panel.yaxis)
            else:
                panel.axhline(0.0, color="0.5", lw=0.8)
            panel.set_xlabel("wavelength / thickness λ/h")
            panel.set_ylabel("growth rate d ln A/dt / ε̇")
            kind = "folding (shortening)" if loading == SHORTENING else "necking (extension)"
            panel.set_title(f"{kind}, layer n = {n:g}", fontsize=9)
            panel.grid(True, which="both", alpha=0.25)
    handles: list = [Line2D([], [], color=c, lw=2, label=f"R = {R:g}")
               for R, c in _CONTRAST_COLOURS.items()
               if any(float(r["viscosity_contrast"]) == R for r in rows)]
    handles += [Line2D([], [], color="k", ls="-", label="thick plate, Newtonian matrix"),
                Line2D([], [], color="k", ls="--", label="thick plate, matrix n = layer n"),
                Line2D([], [], color="k", ls=":", label="thin plate (folding)"),
                Line2D([], [], color="k", marker="o", ls="", label="lattice, Newtonian matrix"),
                Line2D([], [], color="k", marker="o", mfc="white", ls="",
                       label="lattice, matrix n = layer n")]
    if ax is None:
        fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
        fig.suptitle(title or "Lattice growth rates (points) against the continuum theory "
                     "(curves): FOLDER's d ln A/dt = ±(1 + q)·ε̇", fontsize=10)
        fig.get_layout_engine().set(rect=(0, 0.07, 1, 1))
    else:
        axes[0].legend(handles=handles, fontsize=7)
    return fig


# -- folding and boudinage under simple shear (meicp.physics.shear_*) ---------------------------
_KIND_STYLE = {"folding": ("o", "folding"), "boudinage": ("D", "boudinage"),
               "other": ("s", "other mode"), "stable": ("x", "stable (no mode grows)")}


def _shade_fields(ax, horizontal: bool = True, x=None, shortening=None) -> None:
    """Shade the shortening field (blue) and the extension field (red): by angle (θ > 90°
    shortens) when ``horizontal``, else by the boolean ``shortening`` over ``x``."""
    if horizontal:
        ax.axvspan(90, 180, color="tab:blue", alpha=0.06, lw=0)
        ax.axvspan(0, 90, color="tab:red", alpha=0.06, lw=0)
        return
    edges = np.flatnonzero(np.diff(shortening.astype(int))) + 1
    for seg in np.split(np.arange(len(x)), edges):
        lo, hi = x[seg[0]], x[min(seg[-1] + 1, len(x) - 1)]
        ax.axvspan(lo, hi, color="tab:blue" if shortening[seg[0]] else "tab:red", alpha=0.06,
                   lw=0)


def shear_phase_diagram(points: Iterable[ShearPoint], *,
                        ax: Axes | Sequence[Axes] | None = None,
                        title: str | None = None) -> Figure:
    """The (θ, n) phase diagram of a layer under simple shear (meicp.physics.shear_phase_diagram).

    Above, the fastest mode's d ln A/dt (units of γ̇) against the layer's angle to the shear
    plane, one line per stress exponent; below, every point's verdict (marker: folding,
    boudinage, stable) and the fastest mode's λ/h (colour). Shading: the shortening field
    (θ > 90°, blue) and the extension field (red).

    Parameters
    ----------
    points : iterable of meicp.physics.ShearPoint
        The diagram's points.
    ax : sequence of two Axes, optional
        Where to draw (default: a new figure).
    title : str, optional
        The upper panel's title.

    Returns
    -------
    Figure
        The figure drawn in.

    Raises
    ------
    InputError
        No points.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    points = list(points)
    if not points:
        raise InputError("shear_phase_diagram needs the points of a phase diagram.")
    fig, (top, bottom) = new_axes(ax, 2, 1, figsize=(9, 7.8), height_ratios=[1, 1.15],
                                  sharex=True, what="shear_phase_diagram")
    if ax is None:                    # a colour bar beside two panels: constrained layout
        fig.set_layout_engine("constrained")
    exps = sorted({p.stress_exponent for p in points})
    colours = dict(zip(exps, [f"C{i}" for i in range(len(exps))]))
    for n in exps:
        sel = sorted((p for p in points if p.stress_exponent == n), key=lambda p: p.base.angle)
        top.plot([p.base.angle for p in sel], [p.rate for p in sel], "-", marker=".",
                 color=colours[n], label=f"n = {n:g}")
    top.axhline(0.0, color="0.4", lw=0.8)
    top.set_yscale("symlog", linthresh=1.0)
    top.set_ylabel("fastest mode's d ln A/dt / γ̇")
    top.legend(fontsize=8, ncol=len(exps), title="layer stress exponent", title_fontsize=8,
               loc="lower left")
    _shade_fields(top)
    grow = [p for p in points if p.verdict != "stable"]
    lam = np.array([p.wavelength_over_thickness for p in grow])
    vmin, vmax = (float(lam.min()), float(lam.max())) if lam.size else (1.0, 2.0)
    mappable = None
    for kind, (marker, _) in _KIND_STYLE.items():
        sel = [p for p in points if p.verdict == kind]
        if not sel:
            continue
        xs, ys = [p.base.angle for p in sel], [p.stress_exponent for p in sel]
        if kind == "stable":
            bottom.scatter(xs, ys, marker=marker, c="0.45", s=28, linewidths=1.0)
        else:
            mappable = bottom.scatter(xs, ys, marker=marker, s=60,
                                      c=[p.wavelength_over_thickness for p in sel],
                                      cmap="viridis", vmin=vmin, vmax=vmax, edgecolors="k",
                                      linewidths=0.4)
    if mappable is not None:                 # one bar beside both panels keeps their θ aligned
        bar = fig.colorbar(mappable, ax=[top, bottom], pad=0.01, fraction=0.04)
        bar.set_label("fastest mode's wavelength λ/h (markers below)")
    _shade_fields(bottom)
    bottom.set_xlim(0, 180)
    bottom.set_yticks(exps)
    bottom.set_xlabel("layer angle θ to the shear plane (degrees)")
    bottom.set_ylabel("layer stress exponent n")
    handles: list = [Line2D([], [], marker=m, ls="", color="k" if k != "stable" else "0.45",
                      mfc="none" if k != "stable" else None, label=label)
               for k, (m, label) in _KIND_STYLE.items() if any(p.verdict == k for p in points)]
    handles += [Patch(color="tab:blue", alpha=0.2, label="shortening field"),
                Patch(color="tab:red", alpha=0.2, label="extension field")]
    bottom.legend(handles=handles, fontsize=8, ncol=3, loc="upper center",
                  bbox_to_anchor=(0.5, -0.14), frameon=False)
    top.set_title(title or "A layer in a Newtonian matrix under simple shear: the lattice's "
                  "fastest mode at each orientation", fontsize=10)
    return fig


def _layer_outline(length: float, thickness: float, angle: float, fold, neck):
    """The two interfaces of a layer segment: along the layer s ∈ [−length/2, length/2],
    offsets ±thickness/2 plus ``fold`` (A, k) moving both interfaces together and ``neck``
    (A, k) moving them apart, rotated by ``angle`` (degrees; 0: in the layer's own frame)."""
    s = np.linspace(-length / 2, length / 2, 600)
    (af, kf), (an, kn) = fold, neck
    w_f, w_n = af * np.cos(kf * s), an * np.cos(kn * s)
    t = math.radians(angle)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    top = rot @ np.vstack([s, thickness / 2 + w_f + w_n])
    bottom = rot @ np.vstack([s, -thickness / 2 + w_f - w_n])
    return top, bottom


def _drawn_perturbations(step, amplitudes, i: int, seed: float, cap: float):
    """The fold's and the neck's (amplitude, wavenumber) drawn on a layer of unit thickness
    (layer-normal distances in units of the current thickness h; along the layer in units of
    h₀): A/h = seed·e^{ln A/A₀}·h₀/h, at most ``cap`` (the linear theory says nothing of large
    amplitudes)."""
    h = step.thickness

    def amp(log_a):
        return float(min(seed * math.exp(min(log_a, 50.0)) / h, cap))
    kf = 2 * math.pi / (amplitudes.fold_wavelength[i] * h)
    kn = 2 * math.pi / (amplitudes.neck_wavelength[i] * h)
    return (amp(amplitudes.fold_log_amplitude[i]), kf), (amp(amplitudes.neck_log_amplitude[i]),
                                                         kn)


def shear_sequence(steps: Iterable[ShearStep], amplitudes: Amplitudes, *,
                   ax: Axes | Sequence[Axes] | None = None,
                   at: Sequence[float] = (0.0, 0.8, 1.6, 3.0, 5.0, 8.0),
                   seed: float = 0.01, cap: float = 0.3, title: str | None = None) -> Figure:
    """One layer followed through simple shear: its rates, amplitudes and shape against γ.

    From meicp.physics.shear_sequence and track_amplitudes: the fastest fold's and neck's
    d ln A/dt against γ (shaded by the field the layer is in), ln(A/A₀) of the two material
    perturbations, and the layer drawn at the steps nearest the strains ``at``.

    Parameters
    ----------
    steps : iterable of meicp.physics.ShearStep
        The layer's steps.
    amplitudes : meicp.physics.Amplitudes
        The fold and the neck tracked through them.
    ax : sequence of three Axes, optional
        Where to draw (default: a new figure).
    at : sequence of float, optional
        The shear strains γ at which to draw the layer (the nearest steps).
    seed : float, optional
        The perturbations' initial amplitude, in units of h₀.
    cap : float, optional
        The largest amplitude drawn, in units of the current h.
    title : str, optional
        The upper panel's title.

    Returns
    -------
    Figure
        The figure drawn in.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    steps = list(steps)
    g = np.array([s.shear_strain for s in steps])
    angle = np.array([s.angle for s in steps])
    fig, (a1, a2, a3) = new_axes(ax, 3, 1, figsize=(9, 11), height_ratios=[1, 0.8, 1.5],
                                 what="shear_sequence")
    shortening = angle > 90.0
    for panel in (a1, a2):
        _shade_fields(panel, horizontal=False, x=g, shortening=shortening)
    fold = np.array([s.point.fold_rate for s in steps])
    neck = np.array([s.point.neck_rate for s in steps])
    a1.plot(g, fold, "-", color="tab:blue", label="fastest fold")
    a1.plot(g, neck, "-", color="tab:red", label="fastest neck (pinch and swell)")
    a1.plot(amplitudes.shear_strain, amplitudes.fold_rate, "--", color="tab:blue", lw=1,
            label="the followed fold")
    a1.plot(amplitudes.shear_strain, amplitudes.neck_rate, "--", color="tab:red", lw=1,
            label="the followed neck")
    a1.axhline(0, color="0.4", lw=0.8)
    a1.set_yscale("symlog", linthresh=1.0)
    a1.set_ylabel("d ln A/dt / γ̇")
    a1.set_xlabel("shear strain γ")
    a1.legend(fontsize=8, ncol=2, loc="upper right")
    cross = g[np.flatnonzero(np.diff(shortening.astype(int)))]
    for c in cross:
        for panel in (a1, a2):
            panel.axvline(c, color="0.3", lw=0.8, ls=":")
    a2.plot(amplitudes.shear_strain, amplitudes.fold_log_amplitude, color="tab:blue",
            label="fold")
    a2.plot(amplitudes.shear_strain, amplitudes.neck_log_amplitude, color="tab:red",
            label="neck")
    a2.set_ylabel("ln(A/A₀)")
    a2.set_xlabel("shear strain γ")
    a2.legend(handles=[Line2D([], [], color="tab:blue", label="fold"),
                       Line2D([], [], color="tab:red", label="neck"),
                       Patch(color="tab:blue", alpha=0.2, label="layer in the shortening field"),
                       Patch(color="tab:red", alpha=0.2, label="layer in the extension field")],
              fontsize=8, ncol=2, loc="upper left")
    idx = np.unique([int(np.argmin(np.abs(g - v))) for v in at])
    length0 = 2.0 * amplitudes.neck_wavelength[0] * max(1.0, amplitudes.fold_wavelength[0]
                                                        / amplitudes.neck_wavelength[0])
    for row_i, i in enumerate(idx):
        s = steps[i]
        fold_i, neck_i = _drawn_perturbations(s, amplitudes, i, seed, cap)
        stretch = 1.0 / s.thickness
        top, bottom = _layer_outline(length0 * stretch, 1.0, 0.0, fold_i, neck_i)
        y0 = -3.2 * row_i
        colour = "tab:blue" if s.angle > 90 else "tab:red"
        a3.fill(np.concatenate([top[0], bottom[0][::-1]]), np.concatenate([top[1],
                                                                          bottom[1][::-1]]) + y0,
                color=colour, alpha=0.55, lw=0)
        a3.plot(top[0], top[1] + y0, color="k", lw=0.6)
        a3.plot(bottom[0], bottom[1] + y0, color="k", lw=0.6)
        # the layer's orientation in the shear frame, as a short line at the left
        gx = -0.5 * length0 * max(1.0 / t.thickness for t in steps) - 4.0
        c, sn = math.cos(math.radians(s.angle)), math.sin(math.radians(s.angle))
        a3.plot([gx - 1.2 * c, gx + 1.2 * c], [y0 - 1.2 * sn, y0 + 1.2 * sn], color=colour,
                lw=2.5)
        a3.annotate(f"γ = {s.shear_strain:.2g}, θ = {s.angle:.0f}°", (gx + 2.0, y0 + 0.9),
                    fontsize=7)
    a3.set_aspect("auto")
    a3.set_yticks([])
    a3.set_xlabel("along the layer (units of the initial thickness h₀); left: its orientation "
                  "in the shear frame")
    a3.set_title(f"the layer at {len(idx)} strains, in its own frame, layer-normal distances in "
                 f"units of the current thickness (initial amplitudes {seed:g}h₀, drawn at most "
                 f"{cap:g}h)", fontsize=8)
    a1.set_title(title or "One layer through simple shear: it folds in the shortening field and "
                 "necks in the extension field", fontsize=10)
    return fig


def animate_shear(steps: Iterable[ShearStep], amplitudes: Amplitudes,
                  path: str | Path | None = None, *,
                  ax: Axes | Sequence[Axes] | None = None, seed: float = 0.01,
                  cap: float = 0.3, exaggeration: float = 4.0, fps: int = 8) -> FuncAnimation:
    """The followed layer as an animation over γ, one frame per step.

    Above, the layer segment
    in the shear frame at its current angle and length, drawn at the thickness
    ``exaggeration``·h₀ whatever its own (layer-normal distances in units of the current
    thickness h, so that the thinning layer and its necks stay visible), its fold and neck
    drawn from their integrated amplitudes (as in :func:`shear_sequence`), blue in the
    shortening field and red in the extension field; below, the two modes' d ln A/dt against γ
    with the current strain marked. Written to ``path`` as a GIF (Pillow) when given.

    Parameters
    ----------
    steps : iterable of meicp.physics.ShearStep
        The layer's steps.
    amplitudes : meicp.physics.Amplitudes
        The fold and the neck tracked through them.
    path : str or Path, optional
        A GIF file to write.
    ax : sequence of two Axes, optional
        Where to draw (default: a new figure).
    seed : float, optional
        The perturbations' initial amplitude, in units of h₀.
    cap : float, optional
        The largest amplitude drawn, in units of the current h.
    exaggeration : float, optional
        The drawn thickness, in units of h₀.
    fps : int, optional
        Frames a second of the GIF.

    Returns
    -------
    FuncAnimation
        The animation; its figure is ``ax``'s or a new one.
    """

    from matplotlib.patches import Patch
    steps = list(steps)
    fig, (ax, rates) = new_axes(ax, 2, 1, figsize=(7.5, 7.2), height_ratios=[1.6, 1],
                                what="animate_shear")
    length0 = 2.0 * max(amplitudes.fold_wavelength[0], amplitudes.neck_wavelength[0])
    reach = 0.5 * length0 * max(1.0 / s.thickness for s in steps) + exaggeration
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-0.45 * reach, 0.45 * reach)
    ax.set_aspect("equal")
    ax.set_xlabel(f"shear-plane direction x' (units of h₀; across the layer ×{exaggeration:g}, "
                  "in units of the current h)", fontsize=8)
    ax.set_ylabel("y' / h₀")
    for yy, sign in ((0.38 * reach, 1), (-0.38 * reach, -1)):
        ax.annotate("", (sign * 0.3 * reach, yy), (-sign * 0.3 * reach, yy),
                    arrowprops=dict(arrowstyle="->", color="0.4"))
    ax.text(0.0, 0.40 * reach, "simple shear (dextral)", ha="center", va="bottom", fontsize=8,
            color="0.3")
    band, = ax.fill([0], [0], color="tab:blue", alpha=0.6, lw=0)
    top_line, = ax.plot([], [], color="k", lw=0.8)
    bottom_line, = ax.plot([], [], color="k", lw=0.8)
    ax.legend(handles=[Patch(color="tab:blue", alpha=0.6, label="layer in the shortening field"),
                       Patch(color="tab:red", alpha=0.6, label="layer in the extension field")],
              fontsize=7, loc="lower right")
    label = ax.set_title("", fontsize=9)
    g = amplitudes.shear_strain
    rates.plot(g, amplitudes.fold_rate, color="tab:blue", label="fold")
    rates.plot(g, amplitudes.neck_rate, color="tab:red", label="neck (pinch and swell)")
    rates.axhline(0.0, color="0.4", lw=0.8)
    rates.set_yscale("symlog", linthresh=1.0)
    rates.set_xlabel("shear strain γ")
    rates.set_ylabel("d ln A/dt / γ̇")
    rates.legend(fontsize=7, loc="upper right")
    rates.grid(True, alpha=0.3)
    now = rates.axvline(0.0, color="k", lw=1.0)

    def draw(i):
        s = steps[i]
        fold_i, neck_i = _drawn_perturbations(s, amplitudes, i, seed, cap)
        top, bottom = _layer_outline(length0 / s.thickness, 1.0, 0.0, fold_i, neck_i)
        t = math.radians(s.angle)
        rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        top, bottom = (rot @ (xy * np.array([[1.0], [exaggeration]])) for xy in (top, bottom))
        band.set_xy(np.column_stack([np.concatenate([top[0], bottom[0][::-1]]),
                                     np.concatenate([top[1], bottom[1][::-1]])]))
        band.set_color("tab:blue" if s.angle > 90 else "tab:red")
        top_line.set_data(top[0], top[1])
        bottom_line.set_data(bottom[0], bottom[1])
        field = "shortening field" if s.angle > 90 else "extension field"
        label.set_text(f"γ = {s.shear_strain:.2f}, θ = {s.angle:.0f}°, {field}: "
                       f"{s.point.verdict}")
        now.set_xdata([s.shear_strain, s.shear_strain])
        return band, top_line, bottom_line, label, now

    anim = FuncAnimation(fig, draw, frames=range(len(steps)), blit=False)
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        anim.save(path, writer=PillowWriter(fps=fps))
    return anim
