"""The library logs to logging.getLogger("meicp") (a NullHandler only, never print); the CLI's
-q/-v choose what shows."""
import logging

import pytest

import meicp
from meicp import _cli as cli
from meicp import scenes


def test_the_library_adds_only_a_null_handler():
    handlers = logging.getLogger("meicp").handlers
    assert handlers and all(isinstance(h, logging.NullHandler) for h in handlers)


@pytest.mark.parametrize("method, label", [("spg", "spg"), ("clarabel", "")])
def test_verbose_iterations_are_logged_not_printed(method, label, caplog, capsys):
    problem = scenes.build("lattice", nx=6, ny=3).problem()
    with caplog.at_level(logging.INFO, logger="meicp"):
        sol = meicp.solve(problem, method=method, verbose=True, polish=False)
    assert sol.success
    assert capsys.readouterr().out == ""
    lines = [r for r in caplog.records if r.name.startswith("meicp._formulations")]
    assert lines and all(r.levelno == logging.INFO for r in lines)
    assert all(label in r.getMessage() and "residual =" in r.getMessage() for r in lines)


@pytest.mark.parametrize("flags, level", [([], logging.WARNING), (["-q"], logging.ERROR),
                                          (["-v"], logging.INFO), (["-vv"], logging.DEBUG),
                                          (["-vvv"], logging.DEBUG)])
def test_cli_flags_set_the_level(flags, level, capsys):
    log = logging.getLogger("meicp")
    before = log.level
    try:
        assert cli.main([*flags, "scenes"]) == 0
        assert log.level == level
    finally:
        log.setLevel(before)                      # the level is global: leave it as found
    capsys.readouterr()
