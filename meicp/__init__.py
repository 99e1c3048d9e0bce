"""meicp: the mixed eigenvalue complementarity problem for visco-elastic point models."""
from .problem import MEiCP, MEiCPError, QuadraticMEiCP, Solution, residual

__all__ = ["MEiCP", "MEiCPError", "QuadraticMEiCP", "Solution", "residual"]
__version__ = "0.1.0"
from .solve import methods, solve, spectrum  # noqa: E402
from . import scenes  # noqa: E402,F401  (meicp.scenes.build(...) after a plain `import meicp`)

__all__ += ["methods", "solve", "spectrum"]
