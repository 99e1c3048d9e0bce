"""`meicp sweep`: grid parsing, one task per point on dask.distributed, the table and the plot."""
import csv
import math
import os

import pytest

from meicp import MEiCPError, sweep
from meicp import _cli as cli
from meicp._rows import RowWriter
from meicp.sweep import _run as sweep_run

TINY = dict(nx=8, rows_below=2, rows_above=2)


def test_parse_values_and_grid():
    assert sweep.parse_values("0,0.5,1") == [0, 0.5, 1]
    assert sweep.parse_values("0:1:3") == [0.0, 0.5, 1.0]
    assert sweep.parse_values("true,elastic") == [True, "elastic"]
    assert sweep.parse_grid(["a=1,2", "b=x"]) == {"a": [1, 2], "b": ["x"]}
    with pytest.raises(MEiCPError, match="NAME=VALUES"):
        sweep.parse_grid(["shortening"])
    with pytest.raises(MEiCPError, match="twice"):
        sweep.parse_grid(["a=1", "a=2"])
    with pytest.raises(MEiCPError, match="empty value"):
        sweep.parse_values("1,,2")
    points = sweep.grid_points({"a": [1, 2], "b": [3, 4]}, {"c": 0})
    assert points == [dict(c=0, a=1, b=3), dict(c=0, a=1, b=4), dict(c=0, a=2, b=3),
                      dict(c=0, a=2, b=4)]
    with pytest.raises(MEiCPError, match="both swept and fixed"):
        sweep.grid_points({"a": [1]}, {"a": 2})


def test_bad_parameter_fails_before_any_cluster_starts():
    with pytest.raises(MEiCPError, match="no parameter stiffnes"):
        sweep.sweep({"stiffnes": [1, 2]}, progress=False)
    with pytest.raises(MEiCPError, match="shortening must be >= 0"):
        sweep.sweep({"shortening": [-0.1, 0.1]}, fixed=TINY, progress=False)


def test_run_point_reports_errors_as_rows():
    row = sweep.run_point("layer-in-matrix", dict(TINY, rows_layer=0))
    assert row["phase"] == "error"
    assert "InputError: rows_layer must be an integer >= 1" in row["error"]
    assert math.isnan(row["lam"])


def test_tiny_sweep_on_a_local_cluster(tmp_path):
    rows = sweep.sweep({"shortening": [0.0, 0.25], "stiffness_contrast": [10.0, 100.0]}, fixed=TINY,
                       n_workers=2, progress=False)
    assert [(r["shortening"], r["stiffness_contrast"]) for r in rows] == [
        (0.0, 10.0), (0.0, 100.0), (0.25, 10.0), (0.25, 100.0)]
    assert all(r["success"] and r["residual"] < 1e-10 for r in rows)
    by = {(r["shortening"], r["stiffness_contrast"]): r for r in rows}
    assert by[0.0, 10.0]["phase"] == by[0.0, 100.0]["phase"] == "stable"
    assert by[0.25, 100.0]["phase"] == "folding" and by[0.25, 100.0]["growth_rate"] > 0
    assert math.isnan(by[0.0, 10.0]["growth_rate"])
    path = sweep.write_csv(rows, tmp_path / "sweep.csv")
    with path.open() as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 4 and table[3]["phase"] == "folding"
    assert list(table[0])[:len(TINY) + 2] == [*TINY, "shortening", "stiffness_contrast"]
    png = sweep.phase_diagram(rows, tmp_path / "phase.png")
    assert png.stat().st_size > 10_000


def test_cli_sweep_on_an_existing_scheduler(tmp_path, capsys):
    from dask.distributed import Client, LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        code = cli.main(["sweep", "--grid", "shortening=0,0.25", "--param", "nx=8", "rows_below=2",
                         "rows_above=2", "--scheduler", cluster.scheduler_address, "--out",
                         str(tmp_path), "--no-progress"])
        out = capsys.readouterr().out
        assert code == 0 and "| 0.25 | folding |" in out
        with Client(cluster.scheduler_address) as client:   # the sweep left the cluster running
            assert client.submit(sum, [1, 2]).result() == 3
    assert (tmp_path / "sweep.csv").exists() and (tmp_path / "phase-diagram.png").exists()


def test_cli_sweep_help_documents_the_options(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["sweep", "--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    for option in ("--grid", "--scheduler", "--workers", "--param", "LocalCluster",
                   "phase diagram"):
        assert option in text


# -- the driver never loses work -------------------------------------------------------------
GRID = ["--grid", "shortening=0,0.25", "stiffness_contrast=10,100", "--param", "nx=8",
        "rows_below=2",
        "rows_above=2", "--no-progress"]


@pytest.fixture
def threads_cluster():
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:
        yield cluster


def _raising_at(shortening, stiffness_contrast, original=sweep.run_point):
    """run_point with one grid point made to raise an exception that run_point does not catch."""
    def run(scene, params, *args):
        if (params["shortening"] == shortening
                and params["stiffness_contrast"] == stiffness_contrast):
            raise ZeroDivisionError("made to fail")
        return original(scene, params, *args)
    return run


def _table(path):
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_failing_task_becomes_an_error_row_and_the_others_are_kept(tmp_path, monkeypatch,
                                                                    threads_cluster, capsys):
    monkeypatch.setattr(sweep_run, "run_point", _raising_at(0.25, 10))
    code = cli.main(["sweep", *GRID, "--scheduler", threads_cluster.scheduler_address,
                     "--retries", "1", "--out", str(tmp_path)])
    assert code == 1
    assert "error at shortening=0.25, stiffness_contrast=10.0: ZeroDivisionError: made to fail" \
        in capsys.readouterr().out
    rows = _table(tmp_path / "sweep.csv")
    assert [(float(r["shortening"]), float(r["stiffness_contrast"]), r["phase"]) for r in rows] == [
        (0, 10, "stable"), (0, 100, "stable"), (0.25, 10, "error"), (0.25, 100, "folding")]
    assert rows[2]["error"] == "ZeroDivisionError: made to fail"


def test_an_existing_out_is_refused_unless_overwrite(tmp_path, threads_cluster, capsys):
    (tmp_path / "sweep.csv").write_text("an earlier run\n")
    args = ["sweep", *GRID, "--scheduler", threads_cluster.scheduler_address, "--out",
            str(tmp_path)]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert "already holds results (sweep.csv)" in err and "--overwrite" in err
    assert (tmp_path / "sweep.csv").read_text() == "an earlier run\n"
    assert cli.main(args + ["--overwrite"]) == 0
    assert len(_table(tmp_path / "sweep.csv")) == 4
    a_file = tmp_path / "a-file"
    a_file.write_text("")
    assert cli.main(["sweep", *GRID, "--out", str(a_file)]) == 2
    assert "existing file" in capsys.readouterr().err


def test_a_bad_grid_value_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    def no_cluster(*args):
        raise AssertionError("a cluster was started")
    monkeypatch.setattr(sweep_run, "_client", no_cluster)
    code = cli.main(["sweep", "--grid", "shortening=0,0.1,-0.1", "--param", "nx=8", "--out",
                     str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0
    assert "grid value shortening=-0.1: shortening must be >= 0" in err
    assert not (tmp_path / "out" / "sweep.csv").exists()


def test_ctrl_c_keeps_the_finished_rows_and_says_where(tmp_path, monkeypatch, threads_cluster,
                                                       capsys):
    write = RowWriter.write

    def interrupted_after_two(self, row):
        if self.count == 2:
            raise KeyboardInterrupt
        write(self, row)
    monkeypatch.setattr(RowWriter, "write", interrupted_after_two)
    code = cli.main(["sweep", *GRID, "--scheduler", threads_cluster.scheduler_address,
                     "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 130
    assert f"the 2 finished rows (of 4) are in {tmp_path / 'sweep.csv'}" in err
    rows = _table(tmp_path / "sweep.csv")
    assert len(rows) == 2 and all(r["phase"] in ("stable", "folding") for r in rows)


def test_a_killed_worker_becomes_an_error_row(tmp_path, monkeypatch):
    """A task that kills its worker process: the nanny restarts the worker, the scheduler gives
    up on that task (allowed-failures 0 here, 3 by default) and the other points still run. With
    worker-saturation 1.0 the worker holds one task at a time, so that only the killer dies
    with it (by default a death also counts against the task queued beside it, which is then
    retried)."""
    import dask
    from dask.distributed import LocalCluster

    def killing(scene, params, *args, original=sweep.run_point):
        if params["shortening"] == 0.25 and params["stiffness_contrast"] == 10:
            os._exit(1)
        return original(scene, params, *args)
    monkeypatch.setattr(sweep_run, "run_point", killing)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0}), \
            LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                         dashboard_address=None) as cluster:
        rows = sweep.sweep({"shortening": [0.0, 0.25], "stiffness_contrast": [10.0, 100.0]},
                           fixed=TINY, scheduler=cluster.scheduler_address, progress=False,
                           csv_path=tmp_path / "sweep.csv")
    assert [r["phase"] for r in rows] == ["stable", "stable", "error", "folding"]
    assert "KilledWorker" in rows[2]["error"]
    assert len(_table(tmp_path / "sweep.csv")) == 4
