"""The studies of ``meicp bench --suite NAME``: benchmarks with their own questions and flags.

The suites of meicp/bench/suites/ put every method through the same measurement (run time
against error, side by side); a study asks its own question (is every certificate right, does
the lattice match the theory, does a time limit hold) and has flags of its own. Both are run
by one command, ``meicp bench --suite NAME [ARGS]``: for a study, ARGS are its own flags
(``meicp bench --suite physics --help`` lists them). ``python -m meicp.bench.MODULE [ARGS]``
runs the same study; the documentation cites both.

A study is a module of meicp.bench with ``main(argv, prog)``; adding one is a module and a line
in :data:`STUDIES`.
"""
from __future__ import annotations

import importlib

#: study name → (its module in meicp.bench, what it measures)
STUDIES: dict[str, tuple[str, str]] = {
    "physics": ("physics", "physics against the theory: critical loads, Euler, Biot, Fletcher "
                           "and Smith, simple shear, the verdicts"),
    "certify": ("certify", "meicp.largest's bounds and certificates against exact answers; "
                           "the public sets, SCIP beside it"),
    "deadline": ("deadline", "time_limit as a promise over sparsity patterns and sizes"),
    "congruence": ("congruence", "answers under diagonal scaling D·A·D, D·B·D"),
    "assembly": ("assembly", "assembly against cKDTree.query_pairs up to 10⁶ points"),
    "compare": ("compare", "methods side by side on chosen instances"),
    "largest": ("largest", "how often a method finds the largest λ"),
    "nlp-forms": ("nlp_forms", "the NLP forms of method ipopt against exact answers"),
    "starts": ("starts", "solve()'s default start set against one start"),
    "stress-levels": ("stress", "the stress generators at every level and seed"),
    "dynamics": ("dynamics", "time integration: cost per step with contact changes"),
}


def names() -> list[str]:
    """The studies' names, as ``--suite`` takes them.

    Returns
    -------
    list of str
    """
    return list(STUDIES)


def describe() -> str:
    """One line per study: its name and what it measures (for ``meicp bench --help``).

    Returns
    -------
    str
    """
    width = max(len(n) for n in STUDIES)
    return "\n".join(f"  {n:<{width}}  {what}" for n, (_, what) in STUDIES.items())


def run(name: str, argv: list[str]) -> None:
    """Run study ``name`` with its own arguments.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.
    argv : list of str
        The study's arguments (what followed ``--suite NAME``).
    """
    module = importlib.import_module(f"{__package__}.{STUDIES[name][0]}")
    module.main(argv, prog=f"meicp bench --suite {name}")
