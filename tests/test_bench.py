"""`meicp bench --quick` writes its files, and every stored residual is the one residual of the
stored (λ, x)."""
import csv
import json

import numpy as np
import pytest

from meicp import InputError, residual
from meicp._cli import main
from meicp.bench import measure, suites


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    assert main(["bench", "--quick", "--out", str(out)]) == 0
    return out


def test_files_and_columns(bench_dir):
    for name in ("results.csv", "results.json", "results.npz", "work-precision.png", "scaling.png",
                 "performance-profile.png", "peer.md", "summary.md"):
        assert (bench_dir / name).stat().st_size > 0, name
    with open(bench_dir / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert set(measure.COLUMNS) <= set(rows[0])
    methods = {r["method"] for r in rows}
    assert {"spg", "eigsh", "eigh"} <= methods
    assert any(r["polish"] == "False" for r in rows)                  # the work-precision runs
    assert any(r["family"] == "scaling" for r in rows)
    meta = json.loads((bench_dir / "results.json").read_text())["machine"]
    assert meta["cpus"] >= 1 and meta["versions"]["numpy"]
    assert meta["blas_threads_during_solves"] == 1


def test_the_summary_has_no_empty_rows_and_says_what_was_refused(bench_dir):
    """A method refused on every instance of a family (enumerate above |C| = 16) gets no row of
    nan, only a note under the table saying why."""
    summary = (bench_dir / "summary.md").read_text()
    assert "nan" not in summary
    assert "- enumerate refused 1/1 RANDEICP instances (enumerate visits 2^|C| faces" in summary


def test_stored_residuals_are_recomputed_from_lambda_and_x(bench_dir):
    data = json.loads((bench_dir / "results.json").read_text())["rows"]
    xs = np.load(bench_dir / "results.npz")
    instances = {i.name: i for i in suites.peer.instances(True) + suites.scenes.instances(True) +
                 suites.stress.instances(True)}
    checked = 0
    for row in data:
        if row["x_key"] is None or row["instance"] not in instances:
            continue
        inst = instances[row["instance"]]
        r = residual(inst.problem, row["lam"] + inst.shift, xs[row["x_key"]])
        assert r == pytest.approx(row["residual"], rel=1e-6, abs=1e-18), row
        assert row["success"] == (row["residual"] <= row["tol"])
        checked += 1
    assert checked >= 8


def test_stress_suite_quick_table(capsys):
    """The small version of the stress suite: every case in the table, the exact method exact
    wherever it runs (a wrong success would raise inside stress.run)."""
    from meicp.bench import stress
    stress.main(["--quick", "--methods", "spg", "enumerate"])
    out = capsys.readouterr().out
    rows = [line.split(" | ") for line in out.splitlines() if line.startswith("| ")
            and "---" not in line][1:]
    assert {r[0].strip("| ") for r in rows} == set(stress.CASES)
    enumerate_cells = [r[4].strip(" |") for r in rows]
    assert all(c == "refused" or c.startswith("100% ·") for c in enumerate_cells)
    assert "refused: enumerate visits 2^|C| faces" in out


def test_assembly_bench_reports_both_point_kinds():
    from meicp.assembly import bonds
    from meicp.bench import assembly
    rows = assembly.run(sizes=[900], repeats=1)
    assert [r["kind"] for r in rows] == ["random", "lattice"]
    for r in rows:
        assert r["bonds"] == len(bonds(assembly.points_of(r["kind"], 900), assembly.RADIUS))
        assert 0 < r["ratio"]["assembly"] < r["ratio"]["total"] and r["bytes_per_bond"] > 200
    lines = assembly.table(rows).splitlines()
    assert len(lines) == 4 and "| random |" in lines[2] and "| lattice |" in lines[3]


def test_scaling_budgets_are_checked(capsys, tmp_path):
    assert main(["bench", "--suite", "scaling", "--max-memory-gb", "0", "--out",
                 str(tmp_path)]) == 2
    assert main(["bench", "--suite", "scaling", "--max-n", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--max-memory-gb must be a positive" in err and "--max-n must be a positive" in err


def test_a_row_carries_the_status_not_only_the_message():
    from meicp import scenes
    from meicp.bench import Instance
    inst = Instance("lattice 20x4", "scene", scenes.build("lattice", nx=20, ny=4).problem())
    refused, x = measure.run_method(inst, "enumerate", 1e-10, 1, warmup=False)
    assert refused.status == "refused" and refused.message.startswith("refused: ") and x is None
    solved, x = measure.run_method(inst, "spg", 1e-10, 1, warmup=False)
    assert solved.status == "solved" and solved.success and x is not None
    short, _ = measure.run_method(inst, "spg", 1e-300, 1, polish_on=False, warmup=False)
    assert short.status != "solved" and not short.success


def test_names_choose_instances_by_name_or_family_and_refuse_unknown_ones():
    from types import SimpleNamespace

    from meicp.bench.runner import chosen_instances
    pool = [SimpleNamespace(name=n, family=n.split("_")[0])
            for n in ("RANDQEICP_0.50_200", "RANDQEICP_0.05_50", "NEP_tub100")]
    assert [i.name for i in chosen_instances(pool, ["RANDQEICP"])] == ["RANDQEICP_0.50_200",
                                                                      "RANDQEICP_0.05_50"]
    assert [i.name for i in chosen_instances(pool, ["NEP_tub100"])] == ["NEP_tub100"]
    with pytest.raises(InputError, match="no instance or family NEP_x"):
        chosen_instances(pool, ["NEP_x"])


def test_a_run_without_the_small_suite_writes_no_small_table():
    """The peer run's "eigh" baselines are not the small suite's sets (it wrote an empty
    small.md, "0 of 0", into the peer folder)."""
    from meicp.bench.suites import small
    rows = [measure.Row("RANDQEICP_0.50_200", "RANDQEICP", 400, 1, m, 1e-10, True)
            for m in ("eigh", "spg", "peer-bdca")]
    assert small.tables(rows, ["spg"]) == {}


def test_the_small_suite_measures_a_subset_from_the_command_line(tmp_path, monkeypatch):
    """python -m meicp.bench.small on one family at one size: its rows in the table (solve,
    solve_batch, eigh, the ordinary path), batch answers equal solve()'s."""
    from meicp.bench import small as command
    from meicp.bench.suites import small
    monkeypatch.setitem(small.PER_SIZE, 12, 3)
    command.main(["--families", "mixed", "--sizes", "12", "--repeats", "1", "--out",
                str(tmp_path)])
    text = (tmp_path / "small.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| mixed n=12 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == "12" and cells[-1] == "=" and all(c != "-" for c in cells[3:7])
    assert "of 1 problem sets within the goal" in text
    # the run's rows, merged with an earlier run's: the later row of a set replaces the earlier
    earlier = measure.rows_from_csv(tmp_path / "results.csv")
    assert {r.instance for r in earlier} == {"mixed n=12"}
    stale = [measure.Row("mixed n=12", "mixed", 12, 1, "solve", 1e-10, True, seconds=9.0),
             measure.Row("symmetric n=7", "symmetric", 7, 1, "solve", 1e-10, True)]
    from dataclasses import asdict

    from meicp._rows import replace_csv
    replace_csv([asdict(r) for r in stale], tmp_path / "old.csv", measure.COLUMNS)
    rows = command.merged([tmp_path / "old.csv", tmp_path / "results.csv"])
    solve_rows = {r.instance: r for r in rows if r.method == "solve"}
    assert set(solve_rows) == {"mixed n=12", "symmetric n=7"}
    assert solve_rows["mixed n=12"].seconds == next(
        r.seconds for r in earlier if r.method == "solve") != 9.0
