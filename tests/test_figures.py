"""Every figure the project draws explains itself (issue 24): each axis labelled (panels that
share an x axis by one label), with its unit in parentheses; a title that says what is shown; a
legend naming every kind of mark where there is more than one; tight margins in the file. The
figures are those that ``meicp demo``, ``plot``, ``solve --out`` and ``sweep`` draw and those of
the examples, caught as they are saved."""
import math
import runpy
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.collections import Collection
from matplotlib.image import imread

import meicp
from meicp import dynamics, plot, scenes, sweep
from meicp._cli import main

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def saved(monkeypatch):
    """The figures saved through meicp.plot.save_figure, as (path, figure), at a low dpi."""
    caught = []
    original = plot.save_figure

    def save(fig, path, dpi=130):
        caught.append((Path(path), fig))
        return original(fig, path, dpi=50)
    monkeypatch.setattr(plot, "save_figure", save)
    return caught


def data_artists(ax) -> list:
    """What an Axes shows as data: lines with points, collections with something in them,
    images; not the guides (a zero line, block outlines) that the labels explain."""
    out = []
    for a in list(ax.lines) + list(ax.collections) + list(ax.images):
        if not a.get_visible() or a.get_gid() == plot.GUIDE:
            continue
        if isinstance(a, Collection) and not (len(a.get_paths()) or len(a.get_offsets())):
            continue
        if hasattr(a, "get_xdata") and len(a.get_xdata()) == 0:
            continue                          # a legend proxy
        out.append(a)
    return out


def legend_texts(ax) -> set[str]:
    legends = [ax.get_legend()] + list(ax.figure.legends)
    return {t.get_text() for leg in legends if leg is not None for t in leg.get_texts()}


def problems_of(fig, name: str) -> list[str]:
    """What keeps ``fig`` from explaining itself (empty: nothing)."""
    problems = []
    title = fig.get_suptitle() if hasattr(fig, "get_suptitle") else fig._suptitle
    for k, ax in enumerate(a for a in fig.axes if a.get_visible() and a.axison):
        where = f"{name}, panel {k}"
        shown = data_artists(ax)
        if not shown:
            continue
        siblings = ax.get_shared_x_axes().get_siblings(ax)
        x_label = next((a.get_xlabel() for a in siblings if a.get_xlabel().strip()), "")
        for axis, text in (("x", x_label), ("y", ax.get_ylabel())):
            if not text.strip():
                problems.append(f"{where}: no {axis} label")
            elif "(" not in text:
                problems.append(f"{where}: the {axis} label {text!r} names no unit")
        if not (ax.get_title().strip() or (title or "").strip()):
            problems.append(f"{where}: no title")
        if len(shown) > 1:
            texts = legend_texts(ax)
            for a in shown:
                label = a.get_label()
                if label.startswith("_"):
                    problems.append(f"{where}: a {type(a).__name__} with no legend entry")
                elif label not in texts:
                    problems.append(f"{where}: {label!r} is not in a legend")
    return problems


def blank_margins(path: Path) -> float:
    """The largest share of the image's width or height that is blank at one edge."""
    img = imread(path)
    ink = (img[..., :3] < 0.98).any(axis=2)
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    h, w = ink.shape
    return max(rows[0] / h, 1 - (rows[-1] + 1) / h, cols[0] / w, 1 - (cols[-1] + 1) / w)


def check(saved_figures) -> None:
    assert saved_figures, "no figure was drawn"
    problems = []
    for path, fig in saved_figures:
        problems += problems_of(fig, path.name)
        if path.suffix == ".png":
            margin = blank_margins(path)
            if margin > 0.05:
                problems.append(f"{path.name}: {margin:.0%} of the image blank at an edge")
    assert not problems, "\n".join(problems)


def test_the_check_finds_what_it_checks(tmp_path):
    fig, (ax,) = plot.new_axes(None)
    ax.plot([0, 1], [0, 1])
    ax.scatter([0.5], [0.2])
    problems = problems_of(fig, "bare")
    assert any("no x label" in p for p in problems) and any("no title" in p for p in problems)
    assert any("no legend entry" in p for p in problems)
    ax.set_xlabel("x")
    assert any("names no unit" in p for p in problems_of(fig, "bare"))
    fig.set_size_inches(8, 8)
    ax.set_position([0.4, 0.4, 0.2, 0.2])
    fig.set_layout_engine(None)
    fig.savefig(tmp_path / "wide.png", dpi=30)
    assert blank_margins(tmp_path / "wide.png") > 0.2


def test_demo_figures(saved, tmp_path, capsys):
    assert main(["-q", "demo", "--out", str(tmp_path)]) == 0
    assert {p.name for p, _ in saved} >= {"seed-16-figure1.png", "seed-16-mode.png",
                                           "two-layer-figure2.png", "seed-16-adjacency-spy.png"}
    check(saved)


@pytest.mark.parametrize("scene", ["seed-quad4", "two-layer", "layer-in-matrix"])
def test_plot_figures(scene, saved, tmp_path):
    assert main(["-q", "plot", scene, "--out", str(tmp_path)]) == 0
    check(saved)


def test_a_scene_whose_reduction_drops_nothing_gets_no_figure1(saved, tmp_path):
    assert plot.reduction_drops(scenes.build("two-layer")) == 0
    assert main(["-q", "plot", "two-layer", "--out", str(tmp_path)]) == 0
    assert "two-layer-figure1.png" not in {p.name for p, _ in saved}


def test_solve_draws_the_layer_in_its_own_colour(saved, tmp_path, capsys):
    assert main(["-q", "solve", "layer-in-matrix", "--param", "nx=12", "rows_below=2",
                 "rows_above=2", "shortening=0.25", "--out", str(tmp_path)]) == 0
    check(saved)
    (_, fig), = saved
    colours = {tuple(np.round(c.get_edgecolor()[0], 3)) for c in fig.axes[0].collections
               if "material A" in c.get_label()}
    assert colours, "the layer (material A) has its own bonds in the legend"


def _sweep_rows(two: bool) -> list[dict]:
    rows = []
    for c in ((30, 300) if two else (100,)):
        for s, phase in ((0.0, "stable"), (0.05, "undecided"), (0.1, "folding")):
            row = dict(stiffness_contrast=c, shortening=s)
            row.update({k: "" for k in sweep.RESULT_COLUMNS})
            row.update(phase=phase, growth_rate=0.1 if phase == "folding" else math.nan,
                       wavelength=27.0 if phase == "folding" else math.nan)
            rows.append(row)
    return rows


@pytest.mark.parametrize("two", [True, False], ids=["phase-diagram", "growth-against-one"])
def test_sweep_figures(two, saved, tmp_path):
    sweep.phase_diagram(_sweep_rows(two), tmp_path / "phase.png")
    check(saved)
    if two:
        (_, fig), = saved
        assert any("wavelength" in t for t in legend_texts(fig.axes[0])), \
            "the numbers beside the points are explained"


@pytest.mark.parametrize("script", ["seed_figures.py", "from_points_to_eigenpair.py",
                                    "qp_iteration_in_cvxpy.py"])
def test_example_figures(script, saved, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [script, "--out", str(tmp_path)])
    runpy.run_path(str(ROOT / "examples" / script), run_name="__main__")
    check(saved)


def test_growth_example_figures(saved, tmp_path, capsys):
    example = runpy.run_path(str(ROOT / "examples" / "growth_from_time_integration.py"))
    example["main"](["--out", str(tmp_path), "--quick", "--no-gif"])
    check(saved)


def test_folding_example_figures(saved, tmp_path):
    """Its mode figures are meicp.plot.layer_mode's (test_plot_functions); its own figure is
    the Biot curves, drawn here from two short curves."""
    example = runpy.run_path(str(ROOT / "examples" / "folding_and_boudinage.py"))
    curves = [(c, SimpleNamespace(wavelengths=np.arange(10, 30, 4.0),
                                  rates=np.linspace(1, 2, 5) * c ** (2 / 3)), 1.0)
              for c in (100, 1000)]
    plot.save_figure(example["biot_figure"](curves), tmp_path / "biot.png")
    check(saved)


def test_plot_functions(tmp_path):
    """Every function of meicp.plot, on the small scenes of tests/test_plot.py."""
    from test_plot import make_drawings
    figures = [(tmp_path / f"{name}.png", draw(None)) for name, draw, _ in make_drawings()]
    lattice = scenes.build("lattice", nx=4, ny=2, shortening=0.4, lid=False, regime="elastic")
    x = lattice.expand(meicp.solve(lattice.problem()).x)
    anim = plot.animate(lattice, dynamics.simulate(lattice, 1e-6 * x, None, 2.0, 0.5), frames=2)
    anim._func(anim._framedata[0] if hasattr(anim, "_framedata") else 0)
    figures.append((tmp_path / "animate.png", anim._fig))
    for path, fig in figures:
        plot.save_figure(fig, path, dpi=50)
    check(figures)
