"""The command line's argument parser: argparse with its usage errors on one line.

Every command of the project (``meicp ...``, ``meicp bench --suite STUDY ...`` and its
``python -m meicp.bench.STUDY`` aliases) parses with :class:`OneLineParser`, so that a wrong
flag, value or choice reads the same everywhere: ``meicp: error: ...``, exit code 2.
"""
from __future__ import annotations

import argparse
from typing import NoReturn


class OneLineParser(argparse.ArgumentParser):
    """argparse's own usage errors (an unknown choice, a value of the wrong type, a missing
    argument) as one line, "meicp: error: ...", exit code 2, like every other usage error.

    Parameters
    ----------
    *args, **kwargs
        As for :class:`argparse.ArgumentParser`; ``prog`` names the command in the error's
        pointer to its help ("meicp solve --help says more").
    """

    def error(self, message: str) -> NoReturn:
        """Exit with code 2 after one line naming the error and where the help is.

        Parameters
        ----------
        message : str
            argparse's message (folded onto one line).
        """
        self.exit(2, f"meicp: error: {' '.join(message.split())} ({self.prog} --help says "
                     "more)\n")


def study_parser(doc: str, prog: str | None) -> OneLineParser:
    """The parser of a benchmark study, its description the module's docstring.

    Parameters
    ----------
    doc : str
        The study module's docstring, shown by --help as it is written.
    prog : str or None
        How the study was called (``meicp bench --suite NAME``); None: argparse's own
        (``python -m meicp.bench.NAME`` shows as the module's file name).

    Returns
    -------
    OneLineParser
    """
    return OneLineParser(prog=prog, description=doc,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
