"""The `meicp` command as a user meets it: typed and checked parameters, one-line errors with
their exit codes, usage checked before any work, JSON for scripts, --version, and methods whose
optional package is missing (absence simulated, nothing uninstalled)."""
import argparse
import dataclasses
import importlib.metadata
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import meicp
from meicp import _cli as cli
from meicp import registry, scenes
from meicp._errors import BackendUnavailable, InputError, MEiCPError, NotSolved, SolverError
from meicp.bench import studies

ROOT = Path(__file__).resolve().parents[1]
SOLVE_KEYS = {"lam", "success", "status", "residual", "upper_bound", "certified", "method", "time",
              "nit", "message"}


def run(capsys, *argv):
    """(exit code, stdout, stderr) of `meicp argv`."""
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("meicp: error: "), err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def no_work(monkeypatch):
    """Every command's work raises: a refusal must come before any of it."""
    def work(*args, **kwargs):
        raise AssertionError("the command started working before refusing its usage")
    for owner, name in ((cli, "solve"), (cli, "write_figures"), (cli.runner, "run"),
                        (cli.sweep, "sweep"), (cli.scenes, "build")):
        monkeypatch.setattr(owner, name, work)


# -- --version -------------------------------------------------------------------------------
def test_version_prints_the_installed_version_or_the_package_one(capsys, monkeypatch):
    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"meicp {cli.version()}"
    assert re.fullmatch(r"\d+\.\d+\.\d+\S*", meicp.__version__)

    def absent(name):
        raise importlib.metadata.PackageNotFoundError(name)
    monkeypatch.setattr(importlib.metadata, "version", absent)
    assert cli.version() == meicp.__version__


def test_the_version_is_written_once():
    text = (ROOT / "pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in text and 'version = {attr = "meicp.__version__"}' in text


# -- scene parameters ------------------------------------------------------------------------
@pytest.mark.parametrize("scene, param, expect", [
    ("lattice", "nx=abc", "scene parameter nx is an integer (default 20), got 'abc'"),
    ("lattice", "nx=2.5", "scene parameter nx is an integer (default 20), got '2.5'"),
    ("lattice", "lid=maybe",
     "scene parameter lid is true/false, yes/no or 1/0 (default True), got 'maybe'"),
    ("lattice", "shortening=nan", "scene parameter shortening is a finite number"),
    ("seed-16", "stiffness=1", "scene parameter stiffness is 2 numbers, comma-separated"),
    ("seed-16", "seed=-1", "seed must be an integer >= 0, got -1"),
    ("two-layer", "seed=-3", "seed must be an integer >= 0, got -3"),
    ("lattice", "nx=2", "nx must be an integer >= 3, got 2"),
    ("lattice", "ny=0", "ny must be an integer >= 1, got 0"),
    ("layer-in-matrix", "nx=2", "nx must be an integer >= 3, got 2"),
    ("column", "ny=4", "ny must be an odd integer >= 3"),
    ("lattice", "wide=3", "scene 'lattice' has no parameter wide"),
    ("lattice", "nx", "scene parameters are KEY=VALUE, got 'nx'"),
])
def test_a_bad_scene_parameter_is_one_line_naming_it(capsys, scene, param, expect):
    code, out, err = run(capsys, "solve", scene, "--param", param)
    assert code == 2 and out == ""
    assert expect in one_error_line(err)


def test_every_way_of_saying_no_means_no(capsys):
    docs = []
    for word in ("False", "false", "no", "0", "NO", "off"):
        code, out, _ = run(capsys, "solve", "lattice", "--param", "nx=6", "ny=3", f"lid={word}",
                           "--json")
        assert code == 0
        docs.append(json.loads(out))
    assert all(d["params"]["lid"] is False for d in docs)
    assert len({d["lam"] for d in docs}) == 1
    code, out, _ = run(capsys, "solve", "lattice", "--param", "nx=6", "ny=3", "lid=yes", "--json")
    assert json.loads(out)["params"]["lid"] is True


def test_python_callers_get_the_same_typing():
    assert scenes.build("lattice", nx=6.0, ny="3", lid="no").params == \
        dict(nx=6, ny=3, regime="elastic", shortening=0.0, lid=False)
    with pytest.raises(InputError,
                       match=r"scene parameter nx is an integer \(default 20\), got 2.5"):
        scenes.build("lattice", nx=2.5)


def test_scene_parameters_are_typed_from_annotations_and_defaults():
    sig = scenes.parameters("seed-16")
    got = cli.parse_assignments(["seed=3", "radius=1", "stiffness=10,1", "density=[2, 1]",
                                 "regime=viscous"], sig)
    assert got == dict(seed=3, radius=1.0, stiffness=(10.0, 1.0), density=(2.0, 1.0),
                       regime="viscous")
    assert type(got["radius"]) is float and type(got["seed"]) is int


# -- usage checked before any work -------------------------------------------------------------
def commands_with_out() -> list[str]:
    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(name for name, p in sub.choices.items()
                  if any("--out" in a.option_strings for a in p._actions))


COMMAND_ARGS = {"demo": [], "plot": ["lattice"], "solve": ["lattice"], "bench": ["--quick"],
                "sweep": ["--grid", "shortening=0,0.1"]}


def test_every_command_with_out_is_checked_here():
    assert commands_with_out() == sorted(COMMAND_ARGS)


@pytest.mark.parametrize("command", sorted(COMMAND_ARGS))
@pytest.mark.parametrize("kind", ["a file", "under a file", "impossible"])
def test_a_bad_out_is_refused_before_any_work(capsys, tmp_path, no_work, command, kind):
    a_file = tmp_path / "results.csv"
    a_file.write_text("an earlier result\n")
    out = {"a file": a_file, "under a file": a_file / "sub", "impossible": "/proc/meicp-out"}[kind]
    code, stdout, err = run(capsys, command, *COMMAND_ARGS[command], "--out", str(out))
    assert code == 2 and stdout == ""
    line = one_error_line(err)
    assert f"--out {out}" in line and ("existing file" in line or "cannot create or write" in line)
    assert a_file.read_text() == "an earlier result\n"


def test_a_bad_param_is_refused_before_the_out_folder_is_made(capsys, tmp_path, no_work):
    code, _, err = run(capsys, "plot", "lattice", "--param", "nx=abc", "--out",
                       str(tmp_path / "figs"))
    assert code == 2 and "nx is an integer" in one_error_line(err)
    assert not (tmp_path / "figs").exists()


def test_a_new_out_folder_is_tried_up_front_and_left_to_the_command(tmp_path):
    (tmp_path / "kept").mkdir()
    cli.check_out(str(tmp_path / "kept" / "a" / "b"))
    assert (tmp_path / "kept").is_dir() and not (tmp_path / "kept" / "a").exists()
    assert cli.main(["plot", "seed-quad4", "--out", str(tmp_path / "kept" / "a" / "b")]) == 0
    assert any((tmp_path / "kept" / "a" / "b").iterdir())


@pytest.mark.parametrize("argv, expect", [
    (["bench", "--quick", "--repeats", "0"], "--repeats must be at least 1, got 0"),
    (["solve", "lattice", "--starts", "0"], "--starts must be at least 1, got 0"),
    (["sweep", "--grid", "shortening=0", "--workers", "0"], "--workers must be at least 1"),
    (["solve", "lattice", "--seed", "-1"],
     "--seed must be an integer >= 0 (a random seed), got -1"),
    (["sweep", "--grid", "shortening=0", "--seed", "-2"], "--seed must be an integer >= 0"),
    (["solve", "lattice", "--tol", "1e-30"],
     "--tol 1e-30 is below what double precision can reach"),
    (["demo", "--tol", "0"], "--tol must be a positive number, got 0.0"),
    (["sweep", "--grid", "shortening=0", "--tol", "-1"], "--tol must be a positive number"),
])
def test_counts_and_tolerances_no_run_can_meet_are_refused_up_front(capsys, no_work, argv, expect):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert expect in one_error_line(err)


def test_argparse_own_errors_keep_its_exit_code(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["solve", "no-such-scene"])
    assert stop.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


# -- exit codes and errors -------------------------------------------------------------------
def test_exit_code_is_one_when_not_solved(capsys, monkeypatch):
    real = cli.solve

    def missed(*args, **kwargs):      # a real solution, marked as one that missed its tol
        return dataclasses.replace(real(*args, **kwargs), success=False, status="max_iter")
    monkeypatch.setattr(cli, "solve", missed)
    code, out, _ = run(capsys, "solve", "lattice", "--param", "nx=6", "ny=3", "--json")
    assert code == 1 and json.loads(out)["success"] is False


@pytest.mark.parametrize("error, code", [(InputError, 2), (NotSolved, 1), (SolverError, 1),
                                         (BackendUnavailable, 1), (MEiCPError, 1)])
def test_an_meicp_error_anywhere_is_one_line_and_its_code(capsys, monkeypatch, error, code):
    def fails(args):
        raise error("what went wrong\nand how to fix it")
    monkeypatch.setattr(cli, "cmd_scenes", fails)
    got, out, err = run(capsys, "scenes")
    assert got == code and one_error_line(err) == "meicp: error: what went wrong and how to fix it"


def test_an_unexpected_exception_keeps_its_traceback(monkeypatch):
    def bug(args):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(cli, "cmd_scenes", bug)
    with pytest.raises(ZeroDivisionError):
        cli.main(["scenes"])


# -- JSON --------------------------------------------------------------------------------------
def test_solve_json_is_one_document_without_x_unless_asked(capsys):
    code, out, err = run(capsys, "solve", "lattice", "--param", "nx=6", "ny=3", "--json")
    doc = json.loads(out)
    assert code == 0 and err == ""
    assert SOLVE_KEYS <= set(doc) and "x" not in doc
    assert doc["success"] is True and doc["status"] == "solved" and doc["residual"] <= 1e-10
    problem = scenes.build("lattice", nx=6, ny=3).problem()
    assert doc["lam"] == pytest.approx(meicp.solve(problem).lam, rel=1e-9)
    code, out, _ = run(capsys, "solve", "lattice", "--param", "nx=6", "ny=3", "--json", "--x")
    x = json.loads(out)["x"]
    assert len(x) == problem.n
    assert meicp.residual(problem, doc["lam"], x) <= 1e-10


def test_methods_and_scenes_json(capsys):
    code, out, _ = run(capsys, "methods", "--json")
    docs = json.loads(out)
    assert code == 0 and [d["name"] for d in docs] == meicp.methods()
    spg = next(d for d in docs if d["name"] == "spg")
    assert spg["accepts"] and spg["options"] == {o.name: dict(default=o.default, meaning=o.meaning)
                                                 for o in registry.get("spg").options}
    code, out, _ = run(capsys, "scenes", "--json")
    docs = json.loads(out)
    assert code == 0 and [d["name"] for d in docs] == scenes.names()
    lattice = next(d for d in docs if d["name"] == "lattice")
    assert lattice["parameters"]["nx"] == dict(default=20, type="int")
    assert lattice["parameters"]["lid"] == dict(default=True, type="bool")
    seed16 = next(d for d in docs if d["name"] == "seed-16")
    assert seed16["parameters"]["stiffness"] == dict(default=[1.0, 1.0], type="tuple")


# -- optional packages -------------------------------------------------------------------------
def test_a_method_whose_package_is_missing_is_not_listed_and_says_what_to_install(monkeypatch,
                                                                                  capsys):
    assert "cvxpy" in meicp.methods() and "ipopt" in meicp.methods()
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    monkeypatch.setitem(sys.modules, "casadi", None)
    assert "cvxpy" not in meicp.methods() and "ipopt" not in meicp.methods()
    problem = scenes.build("lattice", nx=6, ny=3).problem()
    with pytest.raises(BackendUnavailable,
                       match=r"method 'cvxpy' needs cvxpy, which is not installed: "
                                                 r"pip install cvxpy"):
        meicp.solve(problem, method="cvxpy")
    code, out, _ = run(capsys, "methods", "--json")
    assert "cvxpy" not in [d["name"] for d in json.loads(out)]
    code, out, err = run(capsys, "solve", "lattice", "--param", "nx=6", "ny=3", "--method", "ipopt")
    assert code == 1 and "pip install casadi" in one_error_line(err)


def test_an_optional_package_names_its_extra(monkeypatch):
    monkeypatch.setitem(registry.EXTRAS, "cvxpy", "teach")
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    with pytest.raises(BackendUnavailable, match=re.escape('pip install "meicp[teach]"')):
        registry.get("cvxpy")


def test_sweep_without_dask_is_one_line_naming_the_extra(capsys, monkeypatch, no_work):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    code, out, err = run(capsys, "sweep", "--grid", "shortening=0,0.1")
    assert code == 1 and out == ""
    assert 'pip install "meicp[sweep]"' in one_error_line(err)


def test_every_extra_named_is_declared_in_pyproject():
    text = (ROOT / "pyproject.toml").read_text()
    section = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    declared = set(re.findall(r"^(\w+) = \[", section, flags=re.M))
    assert set(registry.EXTRAS.values()) | {"all", "test"} <= declared
    core = text.split("dependencies = [", 1)[1].split("]", 1)[0]
    assert "dask" not in core and "numba" not in core


# -- manners: argparse's own errors, the verbosity flags, help on every option ---------------------
@pytest.mark.parametrize("argv, says", [
    (["solve", "no-such-scene"], "invalid choice: 'no-such-scene'"),
    (["plot", "nosuch"], "invalid choice: 'nosuch'"),
    (["solve", "seed-16", "--starts", "abc"], "argument --starts: invalid int value: 'abc'"),
    (["bench", "--suite", "nope"], "argument --suite: invalid choice: 'nope'"),
    (["no-such-command"], "invalid choice: 'no-such-command'"),
    (["sweep"], "the following arguments are required: --grid"),
    (["bench", "--suite", "certify", "--count", "abc"], "argument --count: invalid int value"),
    (["-q", "bench", "--suite=physics", "nosuch"], "argument figure: invalid choice: 'nosuch'"),
])
def test_argparse_errors_are_one_line_and_exit_2(argv, says, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(argv)
    assert stop.value.code == 2
    line = one_error_line(capsys.readouterr().err)
    assert says in line and "--help says more" in line


def test_a_grid_range_error_names_the_expected_form(capsys, no_work):
    code, _, err = run(capsys, "sweep", "--grid", "shortening=0:0.1")
    assert code == 2 and "START:STOP:COUNT" in one_error_line(err)


def test_dash_v_shows_the_solver_iterations_and_dash_vv_debugging(capsys, caplog):
    import logging
    log = logging.getLogger("meicp")
    before = log.level
    try:
        with caplog.at_level(logging.DEBUG, logger="meicp"):
            code = cli.main(["-v", "solve", "lattice", "--param", "nx=6", "ny=3", "--method",
                             "spg"])
            assert log.level == logging.INFO          # what -v set
        iterations = [r for r in caplog.records if r.name == "meicp._formulations.spg"]
        assert code == 0 and iterations and all(r.levelno == logging.INFO for r in iterations)
        caplog.clear()
        cli.main(["solve", "lattice", "--param", "nx=6", "ny=3", "--method", "spg"])
        assert not [r for r in caplog.records if r.name == "meicp._formulations.spg"]
        assert cli.main(["-vv", "scenes"]) == 0 and log.level == logging.DEBUG
    finally:
        log.setLevel(before)
    capsys.readouterr()


def test_every_option_of_every_command_has_help_text():
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    missing = []
    for name, sub in [("meicp", parser), *commands.choices.items()]:
        for action in sub._actions:
            if isinstance(action, (argparse._HelpAction, argparse._VersionAction,
                                   argparse._SubParsersAction)):
                continue
            if not action.help:
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert missing == []


# -- one command: every study runs as meicp bench --suite NAME ----------------------------------
@pytest.mark.parametrize("name", studies.names())
def test_every_study_runs_under_meicp_bench_suite(name, capsys):
    """Its own flags after --suite NAME, its help under the name it was called by."""
    with pytest.raises(SystemExit) as stop:
        cli.main(["bench", "--suite", name, "--help"])
    out = capsys.readouterr().out
    assert stop.value.code == 0 and out.startswith(f"usage: meicp bench --suite {name} ")


def test_bench_help_lists_the_studies_and_a_study_gets_only_its_own_words(capsys):
    assert cli.study_call(["-v", "bench", "--suite", "largest", "--count", "3"]) == (
        ["-v", "bench"], "largest", ["--count", "3"])
    assert cli.study_call(["bench", "--quick", "--suite", "peer"]) is None   # a suite: the runner
    assert cli.study_call(["solve", "--suite", "largest"]) is None
    with pytest.raises(SystemExit):
        cli.main(["bench", "--help"])
    listed = capsys.readouterr().out.split("studies (--suite NAME", 1)[1]
    assert all(f"  {name} " in listed for name in studies.names())


def test_the_python_m_alias_runs_the_same_study():
    """python -m meicp.bench.NAME, as the documentation cites it, with the same one-line errors."""
    done = subprocess.run([sys.executable, "-m", "meicp.bench.congruence", "--count", "x"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert one_error_line(done.stderr).endswith(
        "(python -m meicp.bench.congruence --help says more)")
