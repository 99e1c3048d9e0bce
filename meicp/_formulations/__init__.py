"""One module per formulation, each registering its method with ``solve`` (meicp.registry).

Importing this package registers all of them, in this order (the order of ``meicp.methods()``
and of the README's table); a new formulation is one module here and one line below.
"""
from . import eig, enumerate, nlp, qp, qp_cvxpy, spg  # noqa: F401
