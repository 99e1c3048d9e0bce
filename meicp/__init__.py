"""meicp: the mixed eigenvalue complementarity problem for visco-elastic point models."""
# meicp.scenes.build, meicp.dynamics.simulate and meicp.physics.critical_shortening after `import
# meicp`
import logging

from . import dynamics, physics, scenes  # noqa: F401
from ._errors import BackendUnavailable, InputError, MEiCPError, NotSolved, SolverError
from ._largest import largest
from ._problem import MEiCP, QuadraticMEiCP, residual
from ._solution import Solution
from ._solve import methods, show_options, solve, spectrum

__all__ = ["MEiCP", "QuadraticMEiCP", "Solution", "residual", "methods", "show_options", "solve",
           "spectrum",
           "largest", "MEiCPError", "InputError", "BackendUnavailable", "SolverError", "NotSolved"]
# a library only adds a NullHandler: the application (meicp's CLI, a user's script) chooses what
# shows
logging.getLogger("meicp").addHandler(logging.NullHandler())
# the one place the version is written (pyproject.toml reads it); `meicp --version` prints the
# installed distribution's version, this when the package runs from a source tree
__version__ = "0.1.0"
