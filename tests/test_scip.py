"""SCIP beside meicp.largest (meicp.bench._scip, `python -m meicp.bench.certify --public --scip`):
the user's formulation gives SCIP the same answer on small problems; without pyscipopt the
comparison is skipped, saying so. SCIP is an optional outside tool (the extra meicp[global]):
the first test skips when it is absent."""
import sys

import numpy as np
import pytest

import meicp
from meicp.bench import _scip, certify


@pytest.mark.skipif(not _scip.available(), reason="pyscipopt (meicp[global]) is not installed")
@pytest.mark.parametrize("kind", ["nonsymmetric", "free", "quadratic"])
def test_scip_finds_the_largest_lambda_of_small_problems(kind):
    rng = np.random.default_rng(4)
    n = 4
    if kind == "quadratic":
        S = rng.standard_normal((n, n))
        K = rng.standard_normal((n, n))
        problem = meicp.QuadraticMEiCP(S @ S.T / n + np.eye(n), np.eye(n), (K + K.T) / 2)
        exact = max(s.lam for s in meicp.spectrum(problem.linearized()))
    else:
        free = np.array([False, True, False, False]) if kind == "free" else None
        A = rng.standard_normal((n, n))
        problem = meicp.MEiCP(A if kind == "nonsymmetric" else A + A.T, np.eye(n), free)
        exact = max(s.lam for s in meicp.spectrum(problem))
    found = _scip.scip_largest(problem, 30.0, 1e-9)
    assert found["status"] == "optimal"
    # SCIP's tolerances are its own (feasibility 1e-6): its λ and bound are near the exact one
    assert found["lam"] == pytest.approx(exact, abs=1e-4)
    assert found["bound"] >= exact - 1e-4


def test_the_comparison_is_skipped_without_pyscipopt(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "pyscipopt", None)
    certify.main(["--public", "--scip", "--names", "seed-quad4", "--time-limit", "5"])
    out = capsys.readouterr().out
    assert "SCIP comparison skipped" in out and 'pip install "meicp[global]"' in out
    assert "scip_lam" not in out and "seed-quad4" in out
