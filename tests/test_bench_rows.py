"""`meicp bench` writes each row as it finishes, refuses a folder holding a run, keeps the finished
rows on Ctrl-C, and interleaves the peer (here a stand-in toolbox runner, no Octave needed) with
the methods in one results table."""
import csv

import numpy as np
import pytest

from meicp import peer, residual, solve
from meicp._cli import main
from meicp.bench import measure, results, runner
from meicp.bench.peer_toolbox import PeerRun, PeerTimeout
from meicp.bench.suites import peer as peer_suite

NAMES = ["RANDEICP_-1_1_50", "NEP_lop163"]
QUICK_INSTANCES = peer_suite.instances


def small_instances(quick):
    return [i for i in QUICK_INSTANCES(True) if i.name in NAMES]


@pytest.fixture
def small_peer_suite(monkeypatch):
    monkeypatch.setattr(peer_suite, "instances", small_instances)


class FakeToolbox:
    """Plays PeerToolbox: answers with meicp's own solution from the toolbox's start, records
    the calls; ``fail_on`` names an instance it times out on."""
    machine = "a stand-in toolbox"

    def __init__(self, fail_on=None):
        self.calls, self.fail_on = [], fail_on

    def run(self, name, repeats=1):
        self.calls.append((name, repeats))
        if name == self.fail_on:
            raise PeerTimeout(f"Octave did not finish solving {name} in time")
        inst = peer.load(name)
        sol = solve(inst.problem, method="spg", x0=inst.x0)
        return PeerRun(name, inst.family, inst.n, 0.5, 0.25, (0.5,) * repeats, (0.25,) * repeats,
                       0.0, 77,
                       False, sol.lam - inst.shift, sol.x, sol.residual, None, float(inst.n),
                       "fake")


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_the_peer_runs_interleaved_in_the_same_table(tmp_path, small_peer_suite):
    toolbox = FakeToolbox()
    rows = runner.run(["spg"], ("peer",), quick=True, out=tmp_path, progress=False,
                      peer_toolbox=toolbox,
                      bound_time_limit=5.0)
    assert toolbox.calls == [(n, 1) for n in NAMES]
    first = [(r.instance, r.method) for r in rows
             if r.polish or r.method in ("peer-bdca", "largest")]
    # per instance: the peer, then the method, then the bound
    assert first == [(n, m) for n in NAMES for m in ("peer-bdca", "spg", "largest")]
    on_disk = read_csv(tmp_path / "results.csv")
    assert [d["method"] for d in on_disk] == [r.method for r in rows]
    for r in rows:
        if r.method == "peer-bdca":
            inst = peer.load(r.instance)
            assert r.seconds == 0.5 and r.cpu_seconds == 0.25 and r.iterations == 77
            assert r.message == "this run: a stand-in toolbox"
            x = np.load(tmp_path / "results.npz")[f"x{rows.index(r)}"]
            assert r.residual == pytest.approx(residual(inst.problem, r.lam + inst.shift, x),
                                               rel=1e-9, abs=1e-18)
        if r.method == "largest":
            assert r.certified and r.upper_bound >= r.lam - 1e-9 * abs(r.lam)
    text = (tmp_path / "peer.md").read_text()
    assert "run in this run, interleaved" in text and "STORED" not in text and "★" in text
    assert (tmp_path / "performance-profile.png").stat().st_size > 0


def test_a_peer_failure_is_a_row_and_the_run_goes_on(tmp_path, small_peer_suite):
    rows = runner.run(["spg"], ("peer",), quick=True, out=tmp_path, progress=False,
                      peer_toolbox=FakeToolbox(fail_on=NAMES[0]), bound_time_limit=None)
    failed = [r for r in rows if r.method == "peer-bdca" and r.instance == NAMES[0]]
    assert failed[0].status == "backend_error" and "did not finish" in failed[0].message
    assert any(r.method == "peer-bdca" and r.instance == NAMES[1] and r.success for r in rows)
    assert not any(r.method == "largest" for r in rows)


def test_without_a_toolbox_the_stored_figures_are_labelled(tmp_path, small_peer_suite):
    rows = runner.run(["spg"], ("peer",), quick=True, out=tmp_path, progress=False,
                      bound_time_limit=None,
                      toolbox_start=True)
    stored = [r for r in rows if r.method == "peer-bdca (stored)"]
    figures = peer.peer_figures()
    assert [r.instance for r in stored] == NAMES
    for r in stored:
        f = figures[r.instance]
        assert r.seconds == f["seconds"] and r.lam == f["lam"]
        assert r.message == f"stored figures: {f['machine']}; {f['date']}"
    assert {r.method for r in rows if r.polish} == {"spg", "spg@x0"}
    assert "STORED figures" in (tmp_path / "peer.md").read_text()


def test_methods_run_from_their_own_start_unless_labelled(monkeypatch):
    inst = small_instances(True)[0]
    seen = []
    monkeypatch.setattr(measure, "solve", lambda p, **kw: seen.append(kw["x0"]) or solve(p, **kw))
    measure.run_method(inst, "spg", 1e-10, 1, warmup=False)
    measure.run_method(inst, "spg@x0", 1e-10, 1, warmup=False)
    assert seen[0] is None and seen[1] is inst.x0


def test_an_out_folder_holding_results_is_refused_before_any_work(tmp_path, capsys, monkeypatch):
    (tmp_path / "results.csv").write_text("instance\nold\n")
    monkeypatch.setattr(runner, "instance_rows", lambda *a, **k: pytest.fail("work started"))
    assert main(["bench", "--suite", "peer", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "already holds results (results.csv" in err and "--overwrite" in err
    assert (tmp_path / "results.csv").read_text() == "instance\nold\n"
    (tmp_path / "a-file").write_text("")
    assert main(["bench", "--out", str(tmp_path / "a-file")]) == 2
    assert "existing file, not a folder" in capsys.readouterr().err


def test_overwrite_replaces_the_old_run(tmp_path, small_peer_suite):
    (tmp_path / "results.csv").write_text("instance\nold\n")
    (tmp_path / "scaling.png").write_text("an older run's plot")
    assert main(["bench", "--suite", "peer", "--quick", "--methods", "spg", "--bound-time-limit",
                 "0",
                 "--out", str(tmp_path), "--overwrite"]) == 0
    assert {d["instance"] for d in read_csv(tmp_path / "results.csv")} == set(NAMES)
    assert not (tmp_path
                / "scaling.png").exists(), "no file of the older run is left beside the new one"


def test_ctrl_c_keeps_the_finished_rows(tmp_path, capsys, monkeypatch, small_peer_suite):
    real = measure.run_method

    def interrupted_on_the_second_instance(inst, method, *args, **kw):
        if inst.name == NAMES[1]:
            raise KeyboardInterrupt
        return real(inst, method, *args, **kw)

    monkeypatch.setattr(measure, "run_method", interrupted_on_the_second_instance)
    code = main(["bench", "--suite", "peer", "--quick", "--methods", "spg", "--bound-time-limit",
                 "0",
                 "--out", str(tmp_path)])
    assert code == 130
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1] == \
        f"meicp bench interrupted; the 5 finished rows are in {tmp_path / 'results.csv'}"
    assert "Traceback" not in err
    kept = read_csv(tmp_path / "results.csv")
    # the first instance's rows (stored peer, spg, two baselines) and the second's stored peer row
    assert [(d["instance"], d["method"]) for d in kept] == [
        (NAMES[0], "peer-bdca (stored)"), (NAMES[0], "spg"), (NAMES[0], "eigsh"),
        (NAMES[0], "eigh"),
        (NAMES[1], "peer-bdca (stored)")]
    assert (tmp_path
            / "results.json").exists(), "the other files are written from the finished rows"


def test_a_crash_keeps_the_finished_rows_and_exits_1(tmp_path, capsys, monkeypatch,
                                                     small_peer_suite):
    def crash(inst, name, repeats, warmup=True):
        raise MemoryError("out of memory")
    monkeypatch.setattr(measure, "run_baseline", crash)
    code = main(["bench", "--suite", "peer", "--quick", "--methods", "spg", "--bound-time-limit",
                 "0",
                 "--out", str(tmp_path)])
    assert code == 1
    line = capsys.readouterr().err.strip().splitlines()[-1]
    assert line == ("meicp bench stopped by MemoryError: out of memory; the 2 finished rows "
                    f"are in {tmp_path / 'results.csv'}")
    methods = [d["method"] for d in read_csv(tmp_path / "results.csv")]
    assert methods == ["peer-bdca (stored)", "spg"]


def test_rows_are_flushed_as_they_come(tmp_path):
    log = results.RowLog(tmp_path)
    log.add(measure.Row("a", "scene", 3, 9, "spg", 1e-10, True, seconds=0.1))
    assert [d["instance"] for d in read_csv(tmp_path / "results.csv")] == ["a"]   # before close
    log.add(measure.Row("b", "scene", 3, 9, "spg", 1e-10, True), np.ones(3))
    assert len(read_csv(tmp_path / "results.csv")) == 2 and list(log.xs) == ["x1"]
    log.close()


def test_a_folder_that_is_not_the_toolbox_is_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["bench", "--suite", "peer", "--peer-toolbox", str(tmp_path / "absent"), "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert "is not a folder" in err
    assert "git clone https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP" in err
    assert "Traceback" not in err and not out.exists()
