"""The stability verdict (meicp._verdict, Scene.stability): stable and unstable only by proof,
checked against exact enumeration; undecided where the proofs do not close; the proof flags of
critical_shortening; the verdict column of a sweep row and the undecided marker of the plot."""
import dataclasses
import math

import numpy as np
import pytest

import meicp
import meicp.scenes
from meicp import VERDICTS, InputError, Stability, assembly, physics, stability, sweep
from meicp.assembly import MATERIAL_A, MATERIAL_B
from meicp.scenes import Scene

TINY = dict(nx=5, rows_below=2, rows_above=2)       # n = 36, |C| = 6: exact enumeration is cheap
K_A, K_B = 5.0, 1.0
K_V, K_H = 2 * K_A * K_B / (K_A + K_B), K_A


def two_dof(shortening: float, regime: str = "viscous", viscosity=(3.0, 0.5)) -> Scene:
    """Two points on a compressed horizontal chain, each on a vertical spring, u_y >= 0 (as in
    test_physics): K = k_V·I − k_H·s·[[2, −1], [−1, 2]]. Unconstrained unstable from
    s = k_V/(3k_H) (the antisymmetric mode, which leaves the cone), on the cone from
    s = k_V/(2k_H) (one point alone)."""
    pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [1.0, -1.0], [2.0, -1.0]]
    moving = [3, 5]
    return Scene("two-dof", pts, [MATERIAL_A] * 4 + [MATERIAL_B] * 2, radius=1.2,
                 fixed=[d for d in range(12) if d not in moving], contact=moving, regime=regime,
                 stiffness_constants=(K_A, K_B), viscosity_constants=viscosity, density=(2.0, 1.0),
                 strain=assembly.far_field_strain(shortening=shortening, ratio=0.5))


def exact_largest(problem) -> float:
    return max((s.lam for s in meicp.spectrum(problem)), default=-math.inf)   # -inf: no real λ


def check_proof(v: Stability, problem, exact: float, tol: float = 1e-10):
    """The verdict agrees with the sign of the exact largest λ, and its proof holds."""
    assert v.verdict == ("unstable" if exact >= 0 else "stable"), (v, exact)
    if v.unstable:       # a real solution with λ >= 0, judged again here
        assert v.lam >= 0 and v.mode is not None
        assert meicp.residual(problem, v.lam, v.mode) <= tol
        assert v.lam <= exact + 1e-8 * (1 + abs(exact))
    else:                # a bound below 0 that no solution exceeds
        assert v.upper_bound < 0 and v.upper_bound >= exact - 1e-12 * (1 + abs(exact))
        assert v.lam <= v.upper_bound
    assert v.proof and v.time > 0


@pytest.mark.parametrize("regime", ["viscous", "elastic", "visco-elastic"])
@pytest.mark.parametrize("s", [0.2, 0.6])
def test_scene_verdicts_agree_with_exact_enumeration(regime, s):
    scene = meicp.scenes.build("layer-in-matrix", shortening=s, regime=regime, **TINY)
    problem = scene.problem()
    check_proof(scene.stability(), problem, exact_largest(problem))


def test_stable_on_the_cone_needs_more_than_the_unconstrained_bound():
    """A = −[[1, 2], [2, 1]], B = I, x >= 0: the top eigenvalue 1 belongs to (1, −1), off the cone;
    on it the largest λ is −1 (x = e₁, w = (0, 2)). The unconstrained bound alone leaves it
    undecided; the DNN relaxation or branch and bound prove it stable."""
    problem = meicp.MEiCP(-np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(2))
    assert exact_largest(problem) == pytest.approx(-1.0)
    weak = stability(problem, dnn=False, branch=False)
    assert weak.verdict == "undecided" and not weak.stable and not weak.unstable
    assert weak.lam == pytest.approx(-1.0) and weak.upper_bound >= 1.0 - 1e-12
    assert "bound" in weak.proof and weak.mode is None
    for options in (dict(), dict(dnn=False), dict(branch=False)):
        check_proof(stability(problem, **options), problem, -1.0)


def test_scene_between_the_free_and_the_contact_thresholds():
    """At s = k_V/(2.5·k_H) the unconstrained pencil grows but the cone is stable."""
    scene = two_dof(K_V / (2.5 * K_H))
    problem = scene.problem()
    exact = exact_largest(problem)
    assert exact < 0
    check_proof(scene.stability(), problem, exact)
    assert scene.stability(dnn=False, branch=False).verdict == "undecided"
    loaded = two_dof(K_V / (1.8 * K_H))
    check_proof(loaded.stability(), loaded.problem(), exact_largest(loaded.problem()))


def test_quadratic_stability_by_the_viscous_pencil():
    """The visco-elastic form of the same state (overdamped: real roots), whose quadratic bound
    does not see the cone: stable by the viscous pencil's proof, checked on the 2n form by
    enumeration; its QuadraticMEiCP agrees; underdamped (no real λ at all) stable too."""
    scene = two_dof(K_V / (2.5 * K_H), regime="visco-elastic", viscosity=(30.0, 5.0))
    problem = scene.problem()
    v = scene.stability()
    check_proof(v, problem, exact_largest(problem))
    assert "viscous pencil" in v.proof
    under = two_dof(K_V / (2.5 * K_H), regime="visco-elastic")
    assert exact_largest(under.problem()) == -math.inf and under.stability().stable
    q = stability(scene.quadratic_problem())
    assert q.stable and q.upper_bound < 0


def test_caller_candidates_are_judged_not_trusted():
    problem = meicp.MEiCP(-np.array([[1.0, 2.0], [2.0, 1.0]]), np.eye(2))
    # a claimed growth mode that is no solution
    fake = dataclasses.replace(meicp.solve(problem), lam=0.5, success=True)
    v = stability(problem, found=[fake])
    assert v.stable and v.lam == pytest.approx(-1.0)


def test_bad_input_is_refused():
    with pytest.raises(InputError, match="MEiCP"):
        stability(np.eye(2))
    with pytest.raises(InputError, match="time_limit"):
        stability(meicp.MEiCP(-np.eye(2), np.eye(2)), time_limit=0)
    assert set(VERDICTS) == {"stable", "unstable", "undecided"}


# -- critical_shortening's proof flags -------------------------------------------------------
def test_critical_shortening_brackets_by_proofs():
    found = physics.critical_shortening(two_dof, rtol=1e-4)
    assert found.value == pytest.approx(K_V / (2 * K_H), rel=1e-4)
    assert found.bracketed and found.stable_proven and found.unstable_proven
    assert found.proven_stable == found.stable
    assert all(v in VERDICTS for _, v, _,
               _ in found.verdicts) and len(found.verdicts) == len(found.evaluations)
    assert "proven bracket" in repr(found)


def test_critical_shortening_with_weak_proofs_is_only_an_upper_bound(monkeypatch):
    """Without the DNN and branch and bound the loadings between the free threshold
    k_V/(3k_H) and the contact one k_V/(2k_H) are undecided: the bracket is then not proven,
    but its unstable end still is, and the proven-stable loading stays below k_V/(3k_H)."""
    import meicp.physics._threshold as module
    monkeypatch.setattr(module, "stability",
                        lambda problem, **kw: stability(problem, dnn=False, branch=False, **kw))
    found = physics.critical_shortening(two_dof, rtol=1e-3)
    assert found.value == pytest.approx(K_V / (2 * K_H), rel=1e-3)     # the bisection still works
    assert found.unstable_proven and not found.stable_proven and not found.bracketed
    assert found.proven_stable < K_V / (3 * K_H) < found.stable
    assert any(v == "undecided" for _, v, _, _ in found.verdicts)
    assert "upper bound" in repr(found)


# -- the sweep row and the phase diagram ----------------------------------------------------
def test_sweep_rows_carry_the_verdict(tmp_path):
    small = dict(nx=8, rows_below=2, rows_above=2)          # as in test_sweep
    rows = [sweep.run_point("layer-in-matrix", dict(small, shortening=s, stiffness_contrast=100.0))
            for s in (0.0, 0.25)]
    stable, folded = rows
    assert stable["verdict"] == "stable" and stable["phase"] == "stable"
    assert stable["lam"] <= stable["upper_bound"] < 0
    assert folded["verdict"] == "unstable" and folded["phase"] == "folding" and folded["lam"] > 0
    path = sweep.write_csv(rows, tmp_path / "sweep.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert "verdict" in header and "upper_bound" in header


def test_phase_diagram_marks_undecided_points(tmp_path, monkeypatch):
    import meicp.plot
    figures = []
    monkeypatch.setattr(meicp.plot, "save_figure", lambda fig, path: figures.append(fig) or path)
    base = dict(lam=-0.1, growth_rate=math.nan, mode="", wavelength=math.nan,
                normal_fraction=math.nan,
                upper_bound=-0.05, residual=0.0, success=True, method="spg", seconds=0.1, error="")
    rows = [dict(base, a=a, b=b, phase=phase, verdict=phase)
            for (a, b), phase in zip([(0, 0), (0, 1), (1, 0), (1, 1)],
                                     ["stable", "undecided", "stable", "undecided"])]
    rows[1]["upper_bound"] = rows[3]["upper_bound"] = 0.2
    sweep.phase_diagram(rows, tmp_path / "phase.png")
    ax = figures[0].axes[0]
    labels = [t.get_text() for t in figures[0].legends[0].get_texts()]   # one legend, below
    assert labels == [sweep.PHASE_LABELS["stable"], sweep.PHASE_LABELS["undecided"]]
    undecided = next(c for c in ax.collections
                     if c.get_label() == sweep.PHASE_LABELS["undecided"])
    assert len(undecided.get_offsets()) == 2 and undecided.get_facecolors().size == 0   # hollow
