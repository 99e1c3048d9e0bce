"""Progress of long work, shown the way its reader can see it: a tqdm bar on a terminal, one log
line per step otherwise (a file or a pipe would collect a bar's every redraw).

    with progress("bisection", total=18) as step:
        for ...:
            ...
            step(f"s = {s:.4g}: {verdict}")

The log lines go to the "meicp.progress" logger at INFO: the ``meicp`` command shows them
unless ``-q``; a script shows them with ``logging.basicConfig(level=logging.INFO)``.
"""
from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

log = logging.getLogger("meicp.progress")


def on_terminal() -> bool:
    """Whether stderr is a terminal (a bar is drawn there, log lines elsewhere)."""
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


@contextmanager
def progress(what: str, total: int | None = None, *, show: bool | None = None,
             unit: str = "step") -> Iterator[Callable[[str], None]]:
    """A step function for ``what``: each call advances by one and says what was done.

    Parameters
    ----------
    what : str
        What the work is (the bar's label, the log lines' prefix).
    total : int, optional
        The number of steps when it is known.
    show : bool, optional
        True: always show (a bar on a terminal, log lines elsewhere); False: never; None
        (default): a bar on a terminal, log lines elsewhere.
    unit : str
        What one step is, for the bar.

    Yields
    ------
    callable
        ``step(note="")``: one step done, with a note on it.
    """
    if show is False:
        yield _silent
        return
    if on_terminal():
        from tqdm import tqdm
        bar = tqdm(total=total, desc=what, unit=unit)

        def advance(note: str = "") -> None:
            if note:
                bar.set_postfix_str(note[:60], refresh=False)
            bar.update()
        try:
            yield advance
        finally:
            bar.close()
        return
    done = [0]
    start = time.perf_counter()

    def say(note: str = "") -> None:
        done[0] += 1
        of = f"/{total}" if total else ""
        log.info("%s %d%s (%.1f s)%s", what, done[0], of, time.perf_counter() - start,
                 f": {note}" if note else "")
    yield say


def _silent(note: str = "") -> None:
    """The step function of progress that is not shown."""
