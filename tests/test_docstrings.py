"""The examples in the public docstrings run and say what they show (doctest)."""
import doctest
import importlib

import pytest

#: the modules whose docstrings hold examples (``>>>``)
MODULES = ["meicp._problem", "meicp.scenes._registry", "meicp.scenes._scene", "meicp._errors",
           "meicp.dynamics._contact", "meicp.dynamics._growth", "meicp.dynamics._integrator",
           "meicp.sweep._command", "meicp.sweep._grid", "meicp.sweep._run", "meicp.instances",
           "meicp.peer", "meicp.registry"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
