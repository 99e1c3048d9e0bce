"""meicp.bench.peer_toolbox: the published BDCA toolbox run through Octave.

The runs through Octave need octave-cli and a checkout of the toolbox named by MEICP_PEER_TOOLBOX
(git clone https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP); without them they are skipped, saying
which is absent. The error paths need neither: a stand-in octave-cli (a shell script) plays an
Octave that fails or hangs, and a stand-in checkout holds meicp's own numbers as .mat files.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io as sio

from meicp import peer
from meicp._linalg import dense
from meicp.bench import peer_toolbox as pt

TOOLBOX_ENV = "MEICP_PEER_TOOLBOX"
posix_only = pytest.mark.skipif(sys.platform == "win32",
                                reason="the stand-in octave-cli is a POSIX shell script")


def stand_in_toolbox(root: Path, names=("RANDEICP_-1_1_50",), shift_error=0.0) -> Path:
    """The toolbox's layout with dummy code and meicp's numbers as the toolbox's .mat files."""
    for f in pt.REQUIRED:
        path = root / f
        path.parent.mkdir(parents=True, exist_ok=True)
        is_class = f in pt.CLASSES
        body = (f"classdef {path.stem} < matlab.mixin.Copyable\nend\n" if is_class
                else "function f\nend\n")
        path.write_text(body)
    for name in names:
        inst = peer.load(name)
        (root / inst.family).mkdir(exist_ok=True)
        sio.savemat(root / inst.family / f"{name}.mat",
                    dict(A=dense(inst.problem.A), B=dense(inst.problem.B),
                         mu=inst.shift + shift_error,
                         n=float(inst.n), x0=inst.x0.reshape(-1, 1)))
    return root


def stand_in_octave(tmp_path: Path, body: str) -> Path:
    script = tmp_path / "octave-cli"
    script.write_text("#!/bin/sh\n" + body + "\n")
    script.chmod(0o755)
    return script


def test_missing_octave_is_named_with_the_fix(tmp_path, monkeypatch):
    toolbox = stand_in_toolbox(tmp_path / "toolbox")
    monkeypatch.setenv("PATH", str(tmp_path / "nothing-here"))
    with pytest.raises(pt.OctaveMissing,
                       match="octave-cli was not found on PATH.*apt-get install octave"):
        pt.PeerToolbox(toolbox)
    with pytest.raises(pt.OctaveMissing, match="is not an executable"):
        pt.PeerToolbox(toolbox, octave=tmp_path / "no-octave-cli")


def test_a_folder_that_is_not_the_toolbox_is_refused(tmp_path):
    with pytest.raises(pt.NotAToolbox,
                       match="is not a folder.*git clone https://github.com/niuyishuai"):
        pt.check_toolbox(tmp_path / "absent")
    (tmp_path / "empty").mkdir()
    with pytest.raises(pt.NotAToolbox,
                       match=r"not a checkout of the BDCA_SEiCP_SQEiCP toolbox.*@dca/dca\.m"):
        pt.check_toolbox(tmp_path / "empty")
    assert pt.check_toolbox(stand_in_toolbox(tmp_path / "toolbox")) == tmp_path / "toolbox"


def test_the_octave_patch_changes_the_base_class_only():
    text = "classdef dca < matlab.mixin.Copyable\n    properties\n        x0\n    end\nend\n"
    patched = pt.patch_for_octave(text, "dca.m")
    assert patched == text.replace("matlab.mixin.Copyable", "handle")
    assert pt.patch_for_octave(patched, "dca.m") == patched            # a patched copy is accepted
    with pytest.raises(pt.NotAToolbox, match="not the toolbox's DCAM class"):
        pt.patch_for_octave("function y = dca(x)\nend\n", "dca.m")


@posix_only
def test_an_instance_file_missing_or_different_is_refused_before_octave_starts(tmp_path):
    octave = stand_in_octave(tmp_path, "echo 'must not be started' >&2; exit 9")
    bare = pt.PeerToolbox(stand_in_toolbox(tmp_path / "bare", names=()), octave=octave)
    with pytest.raises(pt.NotAToolbox, match="no file for RANDEICP_-1_1_50"):
        bare.run("RANDEICP_-1_1_50")
    other = pt.PeerToolbox(stand_in_toolbox(tmp_path / "other", shift_error=1e-12), octave=octave)
    with pytest.raises(pt.NotAToolbox,
                       match=r"not hold the numbers of meicp's RANDEICP_-1_1_50 \(mu differ\)"):
        other.run("RANDEICP_-1_1_50")
    with pytest.raises(pt.MEiCPError, match="repeats must be at least 1"):
        other.run("RANDEICP_-1_1_50", repeats=0)


@posix_only
def test_an_octave_that_fails_is_reported_with_its_stderr(tmp_path):
    octave = stand_in_octave(tmp_path, "echo 'error: parse error near line 3 of dca.m' >&2; exit 3")
    toolbox = pt.PeerToolbox(stand_in_toolbox(tmp_path / "toolbox"), octave=octave)
    try:
        with pytest.raises(pt.OctaveFailed,
                           match=r"(?s)stopped \(exit code 3\) while starting up.*parse error"):
            toolbox.run("RANDEICP_-1_1_50")
    finally:
        toolbox.close()
    # and one that answers with an error keeps its message
    octave = stand_in_octave(tmp_path,
                             "printf 'meicp-ready\\t7.3.0\\tBLAS\\tLAPACK\\n'; read line; read "
                             "line; "
                                       "printf 'meicp-error\\t1\\tout of memory or dimension too "
                                       "large\\n'; "
                                       "read line")
    with pt.PeerToolbox(stand_in_toolbox(tmp_path / "toolbox2"), octave=octave) as toolbox:
        with pytest.raises(pt.OctaveFailed,
                           match="error while solving RANDEICP_-1_1_50.*out of memory"):
            toolbox.run("RANDEICP_-1_1_50")


@posix_only
def test_an_instance_past_its_timeout_stops_octave(tmp_path):
    octave = stand_in_octave(tmp_path,
                             "printf 'meicp-ready\\t7.3.0\\tBLAS\\tLAPACK\\n'; exec sleep 60")
    with pt.PeerToolbox(stand_in_toolbox(tmp_path / "toolbox"), octave=octave,
                        timeout=0.5) as toolbox:
        assert toolbox.octave_version == "7.3.0"
        with pytest.raises(pt.PeerTimeout,
                           match=r"did not finish solving RANDEICP_-1_1_50.*timeout=\.\.\."):
            toolbox.run("RANDEICP_-1_1_50")
        assert not toolbox.running, "the hung process was stopped"


def _toolbox_or_skip() -> Path:
    missing = []
    if shutil.which("octave-cli") is None:
        missing.append("octave-cli is not on PATH (apt-get install octave)")
    where = os.environ.get(TOOLBOX_ENV)
    if not where:
        missing.append(f"{TOOLBOX_ENV} is not set (git clone {pt.SOURCE} and set it to the folder)")
    if missing:
        pytest.skip("an optional outside tool is absent, so the run through Octave is skipped: "
                    + "; ".join(missing))
    return Path(where)


def _digest(folder: Path) -> str:
    return hashlib.sha256(b"".join((folder / f).read_bytes() for f in pt.REQUIRED)).hexdigest()


def test_the_toolbox_through_octave_agrees_with_its_stored_figures():
    checkout = _toolbox_or_skip()
    before = _digest(checkout)
    figures = peer.peer_figures()
    with pt.PeerToolbox(checkout) as toolbox:
        work = toolbox.folder
        runs = [toolbox.run("RANDEICP_-1_1_50", repeats=2),
                toolbox.run("RANDQEICP_0.05_50", warmup=False)]
    assert not work.exists(), "the temporary copy is removed"
    assert _digest(checkout) == before, "the checkout itself is not patched"
    for run in runs:
        stored = figures[run.instance]
        assert run.n == stored["n"] == run.x.size
        assert run.seconds > 0 and run.cpu_seconds > 0 and not run.capped
        # BDCA is deterministic from the stored start, but the BLAS moves its iterates' last
        # digits and with them where the step test stops: the stored figures (reference BLAS)
        # and Octave on OpenBLAS 0.3.21 differ by 11 % (79 → 88) and 20 % (394 → 315) here
        assert abs(run.iterations - stored["iterations"]) <= max(2, 0.3 * stored["iterations"])
        assert run.lam == pytest.approx(stored["lam"], rel=1e-7)
        assert run.residual < 1e-6 and np.all(run.x >= 0)
    assert len(runs[0].walls) == len(runs[0].cpus) == 2
    assert runs[1].quadratic_residual is not None and runs[1].quadratic_residual < 1e-6


def test_one_instance_through_the_bench_path(tmp_path, monkeypatch):
    """`meicp bench --suite peer --peer-toolbox DIR`: the toolbox's row first, timed in this run,
    in the same results.csv as the method's."""
    import csv

    from meicp._cli import main
    from meicp.bench.suites import peer as peer_suite
    checkout = _toolbox_or_skip()
    quick = peer_suite.instances
    monkeypatch.setattr(peer_suite, "instances",
                        lambda q: [i for i in quick(True) if i.name == "RANDEICP_-1_1_50"])
    assert main(["bench", "--suite", "peer", "--quick", "--methods", "spg", "--bound-time-limit",
                 "0",
                 "--peer-toolbox", str(checkout), "--out", str(tmp_path)]) == 0
    with open(tmp_path / "results.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["polish"] == "True" or r["method"] == "peer-bdca"]
    assert [r["method"] for r in rows] == ["peer-bdca", "spg"]
    run, stored = rows[0], peer.peer_figures()["RANDEICP_-1_1_50"]
    assert float(run["seconds"]) > 0 and float(run["cpu_seconds"]) > 0 and run["repeats"] == "1"
    assert float(run["lam"]) == pytest.approx(stored["lam"], rel=1e-7)
    assert float(run["residual"]) < 1e-6 and run["success"] == "True"
    assert run["message"].startswith("this run: GNU Octave")
    assert "run in this run, interleaved" in (tmp_path / "peer.md").read_text()
