"""The command line and the teaching examples run end to end."""
import runpy
import sys
from pathlib import Path

import pytest

from meicp._cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_demo_prints_one_table_and_writes_the_figures(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| method | λ | residual |" in out
    for m in ("enumerate", "spg"):
        assert f"| {m} |" in out
    for name in ("seed-16-figure1.png", "seed-16-adjacency-spy.png", "seed-16-mode.png",
                 "two-layer-figure2.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_plot_solve_methods_and_scenes_commands(tmp_path, capsys):
    assert main(["plot", "two-layer", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "two-layer-figure2.png").exists()
    assert main(["solve", "lattice", "--param", "nx=8", "ny=4"]) == 0
    assert main(["methods"]) == 0
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    assert "| `spg` |" in out and "layer-in-matrix(" in out


def test_cli_reports_bad_input_without_a_traceback(capsys):
    assert main(["solve", "lattice", "--param", "nx=1"]) == 2
    assert "meicp: error:" in capsys.readouterr().err


@pytest.mark.parametrize("script", ["seed_figures.py", "from_points_to_eigenpair.py"])
def test_example_runs(script, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [script, "--out", str(tmp_path)])
    runpy.run_path(str(ROOT / "examples" / script), run_name="__main__")
    assert any(tmp_path.glob("*.png"))
