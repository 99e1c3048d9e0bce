"""meicp.plot behaves like a library: importing it selects no backend (and imports no pyplot);
every figure function draws into the caller's Axes when given ``ax=`` and returns the figure;
without ``ax`` it returns a new Figure that can be saved without any backend chosen."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.animation import FuncAnimation
from matplotlib.figure import Figure

import meicp
from meicp import InputError, physics, plot, scenes
from meicp import dynamics as dyn

ROOT = Path(__file__).resolve().parents[1]


def test_importing_the_figure_modules_leaves_the_backend_alone():
    code = ("import sys, matplotlib; matplotlib.use('svg'); "
            "import meicp, meicp.plot, meicp.sweep, meicp._cli, meicp.bench.results; "
            "print(matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["svg", "False"]


@pytest.fixture(scope="module")
def drawings():
    """(name, call(ax), panels) for every figure function, on small scenes."""
    return make_drawings()


def make_drawings():
    """(name, call(ax), panels) for every figure function, on small scenes."""
    seed, layers = scenes.build("seed-16"), scenes.build("two-layer")
    sol = meicp.solve(seed.problem())
    layered = scenes.build("layer-in-matrix", nx=8, rows_below=2, rows_above=2, shortening=0.25)
    lsol = meicp.solve(layered.problem())
    shape = physics.classify_mode(layered, lsol.x)
    lattice = scenes.build("lattice", nx=6, ny=2, shortening=0.4, lid=False, regime="elastic")
    msol = meicp.solve(lattice.problem())
    x = lattice.expand(msol.x)
    rate = lattice.growth_rate(msol)
    tr = dyn.simulate(lattice, 1e-6 * x, 1e-6 * rate * x, 4.0 / rate, 0.5 / rate)
    curves = [dict(t=tr.t, amplitude=dyn.mode_amplitude(tr, x, lattice.mass), label="dt")]
    return [
        ("figure1", lambda ax: plot.figure1(seed, ax=ax), 2),
        ("figure2", lambda ax: plot.figure2(layers, ax=ax), 1),
        ("spy", lambda ax: plot.spy(seed, ax=ax), 1),
        ("mode", lambda ax: plot.mode(seed, sol.x, ax=ax), 1),
        ("layer_mode", lambda ax: plot.layer_mode(layered, lsol.x, shape, ax=ax), 2),
        ("plot_growth", lambda ax: plot.plot_growth(curves, ax=ax, rate=rate), 2),
        ("plot_growth-one-panel",
         lambda ax: plot.plot_growth(curves, ax=ax, rate=rate, deviation=False), 1),
        ("plot_frames", lambda ax: plot.plot_frames(lattice, tr, ax=ax, frames=3), 3),
    ]


def test_every_function_draws_into_the_given_axes_and_returns_their_figure(drawings):
    for name, draw, panels in drawings:
        fig = Figure()
        axes = fig.subplots(1, panels, squeeze=False).ravel()
        given = axes[0] if panels == 1 else list(axes)
        assert draw(given) is fig, name
        assert not fig.get_suptitle(), f"{name} retitled the caller's figure"
        for ax in axes:
            assert ax.collections or ax.lines or ax.images, f"{name}: nothing drawn into an Axes"
        assert len(fig.axes) == panels, f"{name} added Axes of its own"


def test_without_ax_a_new_figure_is_returned_and_saved(drawings, tmp_path):
    for name, draw, panels in drawings:
        fig = draw(None)
        assert isinstance(fig, Figure) and fig.canvas.manager is None      # not pyplot's
        assert len([a for a in fig.axes if a.get_visible()]) == panels
        if name in ("figure1", "plot_frames"):
            assert fig.get_suptitle(), f"{name}: a new figure has its title"
        path = plot.save_figure(fig, tmp_path / "sub" / f"{name}.png", dpi=40)
        assert path.stat().st_size > 2000, name


def test_the_wrong_number_of_axes_is_refused(drawings):
    draw = dict((name, d) for name, d, _ in drawings)
    fig = Figure()
    one, two = fig.subplots(1, 2)
    with pytest.raises(InputError, match="figure1 draws 2 panel"):
        draw["figure1"](one)
    with pytest.raises(InputError, match="mode draws 1 panel"):
        draw["mode"]([one, two])
    with pytest.raises(InputError, match="deviation=False for one"):
        draw["plot_growth"](one)
    with pytest.raises(InputError, match="got str"):
        draw["spy"]("not an Axes")


def test_animate_returns_the_animation_on_the_given_axes(tmp_path):
    lattice = scenes.build("lattice", nx=4, ny=2, shortening=0.4, lid=False, regime="elastic")
    x = lattice.expand(meicp.solve(lattice.problem()).x)
    tr = dyn.simulate(lattice, 1e-6 * x, None, 2.0, 0.5)
    fig = Figure()
    ax = fig.subplots()
    anim = plot.animate(lattice, tr, tmp_path / "m.gif", ax=ax, frames=3)
    assert isinstance(anim, FuncAnimation) and ax.collections
    assert (tmp_path / "m.gif").stat().st_size > 1000
    assert np.isfinite(tr.u).all()
