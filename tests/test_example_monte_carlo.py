"""The Monte Carlo example runs end to end on a few samples and draws its figure."""
import runpy
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_monte_carlo_example_runs(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["monte_carlo_random_points.py", "--out", str(tmp_path),
                                      "--samples", "12", "--shortenings", "0", "0.2"])
    runpy.run_path(str(ROOT / "examples" / "monte_carlo_random_points.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "solve_batch" in out and "of the samples buckle" in out
    assert (tmp_path / "monte-carlo-buckling.png").stat().st_size > 10_000
