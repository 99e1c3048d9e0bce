"""meicp: the mixed eigenvalue complementarity problem for visco-elastic point models.

The public names are these, each with one import path; the modules behind them are private
(``meicp._solve``, ``meicp._largest``, ...). The subpackages ``meicp.scenes``, ``assembly``,
``physics``, ``dynamics``, ``plot``, ``sweep``, ``instances``, ``peer`` and ``bench`` are public
too, and ``meicp.registry`` and ``meicp.factorize`` are where a method and a factorisation
back-end plug in (formulations/ADDING.md).
"""
import logging

# meicp.scenes.build, meicp.dynamics.simulate and meicp.physics.critical_shortening after
# `import meicp`
from . import dynamics, physics, scenes  # noqa: F401
from ._batch import solve_batch, stacked_problems
from ._bounds import certify_gap
from ._deadline import Deadline
from ._errors import BackendUnavailable, InputError, MEiCPError, NotSolved, SolverError
from ._formulations.enumerate import spectrum
from ._largest import largest
from ._problem import MEiCP, QuadraticMEiCP, residual
from ._solution import STATUSES, Solution, Stats
from ._solve import methods, show_options, solve
from ._verdict import VERDICTS, Stability, stability

__all__ = [
    "MEiCP", "QuadraticMEiCP", "residual",
    "solve", "solve_batch", "stacked_problems", "methods", "show_options", "spectrum",
    "largest", "certify_gap", "stability", "Stability", "VERDICTS",
    "Solution", "Stats", "STATUSES", "Deadline",
    "MEiCPError", "InputError", "BackendUnavailable", "SolverError", "NotSolved",
]
# a library only adds a NullHandler: the application (meicp's CLI, a user's script) chooses
# what shows
logging.getLogger("meicp").addHandler(logging.NullHandler())
# the one place the version is written (pyproject.toml reads it); `meicp --version` prints the
# installed distribution's version, this when the package runs from a source tree
__version__ = "0.1.0"
