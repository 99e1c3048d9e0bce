"""Folding and necking held to the continuum theory: the theory module against FOLDER's formulas
(written out here from the papers' facts), the lattice's calibration, the continuum model's
pieces, and one folding and one necking case of the lattice against the theory with FOLDER's
tolerances (the whole table runs in ``python -m meicp.bench.physics theory``)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import meicp
from meicp import MEiCPError, physics
from meicp.assembly import (
    bloch_strip,
    bond_viscosities,
    bonds,
    lattice,
    lattice_cells,
    prestress_matrix,
)


# -- FOLDER's formulas, as the papers state them (k = 2πh/λ, R = η_layer/η_matrix) -------------
def folder_thin(k, R):
    return 12 * k * R / (R * k ** 3 + 12)


def folder_fold(k, R):
    return 4 * k * (1 - R) * R / (2 * k * (R ** 2 - 1) - (R + 1) ** 2 * np.exp(k)
                                  + (R - 1) ** 2 * np.exp(-k))


def folder_neck(k, R):
    return 4 * k * (1 - R) * R / (2 * k * (R ** 2 - 1) + (R + 1) ** 2 * np.exp(k)
                                  - (R - 1) ** 2 * np.exp(-k))


def folder_power_law(k, R, nl, nm, folding=True):
    a, b, Q = np.sqrt(1 / nl), np.sqrt(1 - 1 / nl), np.sqrt(nl / nm) / R
    x = (np.sqrt(nl - 1) / (2 * np.sin(b * k))
         * ((1 + Q ** 2) * (np.exp(a * k) - np.exp(-a * k)) + 2 * Q * (np.exp(a * k)
                                                                      + np.exp(-a * k))))
    return -2 * nl * (1 - 1 / R) / ((1 - Q ** 2) - x if folding else (1 - Q ** 2) + x)


def folder_bounded(k, R, H, folding=True):
    A, B = np.exp(k), np.exp(k * H)
    s = -1.0 if folding else 1.0
    top = R * (1 - A ** 2 / B ** 4) - 2 * A / B ** 2 * (2 * H - 1) * (k * (R - 1) + s * np.sinh(k))
    bottom = ((R - 1) ** 2 * (1 + A ** 4 / B ** 4) / A - (R + 1) ** 2 * A * (1 + 1 / B ** 4)
              - s * 2 * k * (R ** 2 - 1) * (1 - A ** 2 / B ** 4)
              + s * 4 * A / B ** 2 * (k ** 2 * (2 * H - 1) * (R - 1) ** 2 + 2 * R
                                      + s * k * (2 * H - 1) * np.sinh(k) * (R ** 2 - 1)))
    return (-4 if folding else 4) * k * (R - 1) * top / bottom


WAVELENGTHS = (3.0, 5.0, 10.0, 16.0, 40.0)


@pytest.mark.parametrize("R", [10.0, 25.0, 100.0, 1000.0])
def test_newtonian_plates_match_folder(R):
    for w in WAVELENGTHS:
        k = 2 * math.pi / w
        assert physics.biot_thin_plate(w, R) == pytest.approx(folder_thin(k, R), rel=1e-12)
        assert physics.thick_plate(w, R) == pytest.approx(folder_fold(k, R), rel=1e-10)
        assert physics.thick_plate(w, R, "extension") == pytest.approx(folder_neck(k, R),
                                                                        rel=1e-10)
        # the exact stream-function solution, a separate route to the same numbers
        assert physics.exact_growth_rates(w, R).q == pytest.approx(folder_fold(k, R), rel=1e-9)
        assert physics.exact_growth_rates(w, R, loading="extension").q == pytest.approx(
            folder_neck(k, R), rel=1e-9)


@pytest.mark.parametrize("H", [1.0, 2.0, 5.0])
def test_bounded_matrix_matches_folder(H):
    for R in (10.0, 100.0):
        for w in WAVELENGTHS:
            k = 2 * math.pi / w
            assert physics.growth_rate(w, R, matrix_depth=H) == pytest.approx(
                folder_bounded(k, R, H), rel=1e-8)
            assert physics.growth_rate(w, R, loading="extension", matrix_depth=H) == \
                pytest.approx(folder_bounded(k, R, H, folding=False), rel=1e-8)


@pytest.mark.parametrize("nl, nm", [(3.0, 1.0), (3.0, 3.0), (5.0, 1.0), (5.0, 5.0), (2.0, 4.0)])
def test_power_law_plates_match_folder(nl, nm):
    for R in (10.0, 100.0, 1000.0):
        for w in WAVELENGTHS:
            k = 2 * math.pi / w
            for folding, loading in ((True, "shortening"), (False, "extension")):
                want = folder_power_law(k, R, nl, nm, folding)
                assert physics.power_law_thick_plate(w, R, nl, nm, loading) == pytest.approx(
                    want, rel=1e-10)
                assert physics.exact_growth_rates(w, R, layer_exponent=nl, matrix_exponent=nm,
                                                  loading=loading).q == pytest.approx(want,
                                                                                      rel=1e-8)
            thin = nl / (k ** 2 / 12 + np.sqrt(nl ** 2 / nm) / R / k)
            assert physics.power_law_thin_plate(w, R, nl, nm) == pytest.approx(thin, rel=1e-12)


def test_power_law_formula_is_continuous_at_n_equal_one():
    """The sinc form needs no 1.000001 in place of n = 1: it is the Newtonian plate there."""
    for w in WAVELENGTHS:
        assert physics.power_law_thick_plate(w, 50.0, 1.0, 1.0) == pytest.approx(
            physics.thick_plate(w, 50.0), rel=1e-12)
        assert physics.power_law_thick_plate(w, 50.0, 1.0 + 1e-9, 1.0) == pytest.approx(
            physics.thick_plate(w, 50.0), rel=1e-6)


def test_dominant_wavelength_at_contrast_100():
    """The issue's figures: λ_d = 16.55h, q_max = 24.5 (Fletcher's thick plate)."""
    d = physics.dominant_wavelength(100.0)
    assert d.wavelength_over_thickness == pytest.approx(16.55, abs=0.01)
    assert d.q == pytest.approx(24.47, abs=0.01)
    neck = physics.dominant_wavelength(100.0, loading="extension", layer_exponent=3.0)
    assert neck.q < -1.0                                # a power-law layer necks


def test_newtonian_layer_does_not_neck_in_theory():
    w = np.geomspace(1.0, 200.0, 400)
    for R in (1.5, 10.0, 1000.0):
        q = physics.thick_plate(w, R, "extension")
        assert np.all(q > -1.0) and np.all(q < 0.0)     # −(1 + q) < 0: no growth


def test_theory_refuses_bad_input():
    with pytest.raises(MEiCPError, match="loading"):
        physics.growth_rate(10.0, 100.0, loading="pure shear")
    with pytest.raises(MEiCPError, match="stress exponent"):
        physics.growth_rate(10.0, 100.0, layer_exponent=0.5)
    with pytest.raises(MEiCPError, match="λ/h > 2β"):
        physics.power_law_thick_plate(1.0, 100.0, 5.0)


# -- calibration: the lattice's effective viscosities --------------------------------------------
def test_calibration_of_the_bond_lattice():
    """Homogeneous flows give exactly normal c_a/2, shear c_d, bulk (c_a + 2c_d)/2 + κ_c; the
    seed's equal bonds are anisotropic (like a tangent of n = 2), the calibrated ones isotropic,
    a power-law tangent n = 3 has normal/shear = 1/3."""
    seed = physics.lattice_properties(1.0, 1.0)
    assert (seed.shear, seed.normal, seed.bulk) == pytest.approx((1.0, 0.5, 1.5), rel=1e-12)
    iso = physics.lattice_properties(2.0, 1.0)
    assert (iso.shear, iso.normal, iso.bulk) == pytest.approx((1.0, 1.0, 2.0), rel=1e-12)
    assert physics.lattice_properties(2.0, 1.0, area_rate=1e5).bulk_over_shear == \
        pytest.approx(1e5 + 2.0, rel=1e-12)
    assert physics.lattice_properties(2.0 / 3.0, 1.0).anisotropy == pytest.approx(1 / 3,
                                                                                   rel=1e-12)


def test_calibration_converges_at_second_order_under_refinement():
    errors = [abs(physics.lattice_properties(2.0, 1.0, wavelength=L).shear - 1.0)
              for L in (8, 16, 32)]
    for coarse, fine in zip(errors, errors[1:]):
        assert fine / coarse == pytest.approx(0.25, abs=0.02)


def test_bond_viscosities_by_orientation_and_cell():
    pts = lattice(3, 3)
    cells = lattice_cells(3, 3)
    b = bonds(pts, 1.5, 8)
    eta = np.array([10.0, 10.0, 1.0, 1.0])              # lower cell row 10, upper 1
    mu = bond_viscosities(pts, b, cells, eta, np.array([2.0, 2.0, 1.0, 1.0]))
    by = {tuple(p): m for p, m in zip(map(tuple, b), mu)}
    # axial bonds carry 2η/n: the mean of their two cells', half of one cell's on the boundary
    assert by[(3, 4)] == pytest.approx(0.5 * (2 * 10.0 / 2.0) + 0.5 * (2 * 1.0))  # interface row
    assert by[(1, 4)] == pytest.approx(2 * 10.0 / 2.0)                  # between two layer cells
    assert by[(0, 1)] == pytest.approx(0.5 * 2 * 10.0 / 2.0)            # a boundary edge
    assert by[(0, 4)] == pytest.approx(10.0)                            # diagonal: its cell's η
    assert by[(4, 8)] == pytest.approx(1.0)
    with pytest.raises(MEiCPError, match="neither an edge nor a diagonal"):
        bond_viscosities(pts, np.array([[0, 8]]), cells, 1.0)


def test_prestress_acts_only_where_the_stress_jumps():
    nx, ny = 6, 7
    pts, cells = lattice(nx, ny), lattice_cells(nx, ny)
    row = np.arange(len(cells)) // (nx - 1)
    uniform = prestress_matrix(pts, cells, np.tile([-4.0, 0.0, 0.0], (len(cells), 1)))
    interior = np.flatnonzero((pts[:, 0] > 0) & (pts[:, 0] < nx - 1) & (pts[:, 1] > 0)
                              & (pts[:, 1] < ny - 1))
    dofs = np.concatenate([2 * interior, 2 * interior + 1])
    assert abs(uniform[dofs][:, dofs]).max() < 1e-12  # the divergence of a uniform σ⁰ vanishes
    layered = prestress_matrix(pts, cells, np.column_stack([np.where(row >= 3, -400.0, -4.0),
                                                            np.zeros((len(cells), 2))]))
    D = layered[dofs][:, dofs].tocoo()
    rows_hit = np.unique(pts[dofs[D.row] // 2, 1][np.abs(D.data) > 1e-12])
    assert rows_hit.tolist() == [3.0]                 # the interface's point row only
    assert np.all(dofs[D.row[np.abs(D.data) > 1e-12]] % 2 == 0)    # tangential forces
    assert np.all(dofs[D.col[np.abs(D.data) > 1e-12]] % 2 == 1)    # from normal displacements


# -- the lattice against the theory ----------------------------------------------------------
def test_strip_is_the_fold_cell_of_half_a_wavelength():
    """The Bloch strip's eigenvalue equals the 2D fold cell's (walls at a crest and a trough),
    which solve() finds densely, and layer_modes through the pre-stress's low rank."""
    cell = meicp.scenes.build("fold-cell", model="continuum", wavelength=24, rows_layer=2,
                              rows_matrix=12)
    p = cell.problem()
    assert not p.is_symmetric and p.comp_idx.size == 0
    sol = meicp.solve(p)
    modes = physics.layer_modes(cell)
    strip = physics.layer_growth_rate(12.0, 100.0, rows_across_layer=2, rows_matrix=12)
    assert sol.success and modes[0].fold
    # to the round-off of a pencil whose area-rate term κ = 10⁵η makes C_v ill-conditioned
    assert modes[0].lam == pytest.approx(sol.lam, rel=1e-7)
    assert strip.fold == pytest.approx(sol.lam, rel=1e-7)
    assert physics.classify_mode(cell, modes[0].x).kind == "folding"


def test_newtonian_folding_within_folders_tolerance():
    """FOLDER's check point R = 100, λ = 16h: within 5 % at 4 and 8 rows across h, converging."""
    want = float(physics.growth_rate(16.0, 100.0))                 # 24.44, computed here
    errors = []
    for rows in (4, 8):
        g = physics.layer_growth_rate(16.0, 100.0, rows_across_layer=rows, matrix_depth=1.5)
        errors.append(abs(g.q - want) / want)
        assert g.growing and g.fold > g.pinch
    assert errors[0] <= 0.05 and errors[1] <= 0.05
    assert errors[1] < 0.3 * errors[0]                             # second order in a/h


def test_power_law_folding_and_necking_within_folders_tolerances():
    """n = 3 in a Newtonian matrix, R = 100, at the theory's dominant wavelength: folding within
    6 %, necking within 8 % (both growing); a Newtonian layer's neck decays."""
    for loading, tol in (("shortening", 0.06), ("extension", 0.08)):
        d = physics.dominant_wavelength(100.0, loading=loading, layer_exponent=3.0)
        g = physics.layer_growth_rate(d.wavelength_over_thickness, 100.0, loading=loading,
                                      layer_exponent=3.0, rows_across_layer=8, matrix_depth=1.5)
        assert abs(g.q - d.q) <= tol * abs(d.q)
        assert g.growing
    for w in (5.0, 16.55, 40.0):
        g = physics.layer_growth_rate(w, 100.0, loading="extension", rows_across_layer=8)
        assert not g.growing and g.pinch < 0 and g.q > -1.0
        assert abs(g.q - physics.growth_rate(w, 100.0, loading="extension")) <= 0.08


def test_converged_depth_stops_when_a_wavelength_more_changes_little():
    g = physics.converged_depth(10.0, 25.0, rows_across_layer=4, tol=0.01)
    deeper = physics.layer_growth_rate(10.0, 25.0, rows_across_layer=4,
                                       matrix_depth=g.matrix_depth_over_wavelength + 1.0)
    assert abs(deeper.q - g.q) <= 0.01 * abs(g.q)


def test_bounded_matrix_on_the_lattice():
    """Free-slip walls at H = 2h from the layer's centre: FOLDER's bounded formula."""
    want = folder_bounded(2 * math.pi / 10.0, 100.0, 2.0)
    g = physics.layer_growth_rate(10.0, 100.0, rows_across_layer=8, rows_matrix=12,
                                  boundary="free-slip")
    assert g.q == pytest.approx(want, rel=0.01)


def test_classify_mode_on_the_lattices_pinch_and_swell():
    """Real modes of the 2D continuum fold cell: a power-law layer's necks are boudinage, its
    folds folding, each with the cell's wavelength."""
    for loading, kind in (("extension", "boudinage"), ("shortening", "folding")):
        cell = meicp.scenes.build("fold-cell", model="continuum", wavelength=40, rows_layer=4,
                                  rows_matrix=20, loading=loading, stress_exponent=(3.0, 1.0))
        top = physics.layer_modes(cell)[0]
        shape = physics.classify_mode(cell, top.x)
        assert top.lam > 0 and top.fold == (kind == "folding")
        assert shape.kind == kind and shape.wavelength == pytest.approx(40, rel=0.05)
        if kind == "boudinage":
            assert shape.thinning_correlation < -0.9


# -- scenes in continuum units ------------------------------------------------------------------
def test_fold_cell_in_continuum_units():
    base = meicp.scenes.build("fold-cell", model="continuum", wavelength=16, rows_layer=2,
                              rows_matrix=6)
    scaled = meicp.scenes.build("fold-cell", model="continuum", wavelength=16, rows_layer=2,
                                rows_matrix=6, thickness=0.5, viscosity_matrix=1e20,
                                strain_rate=1e-14)
    # growth rates in units of the strain rate do not depend on the units
    assert scaled.points[:, 1].max() == pytest.approx(0.25 * base.points[:, 1].max())
    lam0, lam1 = physics.layer_modes(base)[0].lam, physics.layer_modes(scaled)[0].lam
    assert lam1 / 1e-14 == pytest.approx(lam0, rel=1e-7)
    with pytest.raises(MEiCPError, match="area-rate"):
        meicp.scenes.build("fold-cell", area_rate=1000.0)
    with pytest.raises(MEiCPError, match="model"):
        meicp.scenes.build("fold-cell", model="fem")
    with pytest.raises(MEiCPError, match="stress_exponent"):
        meicp.scenes.build("fold-cell", stress_exponent=(0.5, 1.0))


def test_stress_exponent_divides_the_axial_dashpots_of_a_layer():
    ref = meicp.scenes.build("layer-in-matrix", nx=8)
    sc = meicp.scenes.build("layer-in-matrix", nx=8, stress_exponent=(3.0, 1.0))
    axial = meicp.assembly.axial_bonds(sc.points, sc.bonds)
    both_a = (sc.labels[sc.bonds] == 0).all(axis=1)
    assert np.allclose(sc.bond_viscosity[axial & both_a], ref.bond_viscosity[axial & both_a] / 3)
    assert np.allclose(sc.bond_viscosity[~axial], ref.bond_viscosity[~axial])
    assert np.allclose(sc.bond_viscosity[~both_a & axial & (sc.labels[sc.bonds] == 1).all(axis=1)],
                       ref.bond_viscosity[~both_a & axial & (sc.labels[sc.bonds] == 1).all(axis=1)])
    two = meicp.scenes.build("two-layer", stress_exponent="3,3")
    assert two.stress_exponent == (3.0, 3.0)


def test_bloch_strip_refuses_an_asymmetric_lattice():
    pts = lattice(5, 3)
    b = bonds(pts, 1.5, 8)
    g = meicp.assembly.BondGraph(pts, b)
    mu = np.where(b[:, 1] - b[:, 0] == 6, 5.0, 1.0)       # one diagonal direction only
    C = g.viscosity(mu)
    col = np.flatnonzero(pts[:, 0] == 2)
    with pytest.raises(MEiCPError, match="not symmetric"):
        bloch_strip(C, pts, col, 0.3)
    assert bloch_strip(C, pts, col, 0.3, real=False).shape == (6, 6)


# -- simple shear --------------------------------------------------------------------------------
def test_simple_shear_base_flow():
    newton = physics.shear_base_flow(120.0, 100.0)
    assert newton.stretching == pytest.approx(0.5 * math.sin(math.radians(240)))
    assert newton.layer_shear == pytest.approx(newton.matrix_shear / 100.0)
    assert newton.viscosity_contrast == pytest.approx(100.0) and newton.loading == "shortening"
    power = physics.shear_base_flow(30.0, 100.0, 3.0)
    inv = math.hypot(power.stretching, power.layer_shear)
    # σ_xy continuous: η_L·D_xy,L = η_M·D_xy,M with η_L = R(θ)·η_M
    assert power.viscosity_contrast * power.layer_shear == pytest.approx(power.matrix_shear)
    assert power.viscosity_contrast == pytest.approx(100.0 * (inv / 0.5) ** (1 / 3 - 1))
    assert physics.shear_base_flow(135.0, 100.0, 3.0).tilt == pytest.approx(0.0, abs=1e-9)
    assert power.loading == "extension"


def test_layer_orientation_under_simple_shear():
    angles = physics.layer_orientation(150.0, [0.0, math.sqrt(3), 10.0])
    assert angles[0] == pytest.approx(150.0) and angles[1] == pytest.approx(90.0)
    assert angles[2] == pytest.approx(math.degrees(math.atan(1 / (10 - math.sqrt(3)))))
    assert physics.layer_stretch(150.0, math.sqrt(3)) == pytest.approx(0.5)


@pytest.mark.parametrize("angle, n, verdict", [(135.0, 3.0, "folding"), (45.0, 3.0, "boudinage"),
                                               (45.0, 1.0, "stable"), (90.0, 3.0, "stable")])
def test_simple_shear_verdicts(angle, n, verdict):
    """Folds in the shortening field, necks in the extension field only for n > 1."""
    p = physics.shear_point(angle, n, rows_across_layer=4)
    assert p.verdict == verdict
    if verdict == "folding":
        assert p.rate > 0 and p.fold_rate > p.neck_rate
    if verdict == "boudinage":
        assert p.rate > 0 and p.neck_rate > p.fold_rate


def test_theory_table_writes_the_columns_an_outside_check_reads(tmp_path, monkeypatch):
    """theory.csv's names are kept exactly; each row's q_theory is the theory at its own λ/h."""
    import csv

    from tqdm import tqdm

    from meicp.bench import theory

    def two_cases(quick):
        th = physics.dominant_wavelength(25.0)
        yield "FOLDER check", "shortening", 25.0, 1.0, 1.0, 10.0, th
        yield "sweep", "extension", 100.0, 3.0, 1.0, 12.0, th
    monkeypatch.setattr(theory, "_cases", two_cases)
    rows = theory.table(tmp_path, 4, False, tqdm(disable=True))
    with (tmp_path / "theory.csv").open() as fh:
        reader = csv.DictReader(fh)
        got = list(reader)
    required = ["loading", "viscosity_contrast", "layer_exponent", "matrix_exponent",
                "wavelength_over_thickness", "q_lattice", "q_theory", "rel_error",
                "rows_across_layer", "matrix_depth_over_wavelength"]
    assert reader.fieldnames[:len(required)] == required and len(got) == 2 == len(rows)
    for r in got:
        w, R = float(r["wavelength_over_thickness"]), float(r["viscosity_contrast"])
        want = physics.growth_rate(w, R, loading=r["loading"],
                                   layer_exponent=float(r["layer_exponent"]),
                                   matrix_exponent=float(r["matrix_exponent"]))
        assert float(r["q_theory"]) == pytest.approx(want, rel=1e-12)
        assert float(r["rel_error"]) == pytest.approx(
            abs(float(r["q_lattice"]) - want) / abs(want), rel=1e-9)
        assert r["passed"] == "yes" and int(r["rows_across_layer"]) == 4
    assert got[1]["loading"] == "extension" and got[1]["grows"] == "yes"
