"""One GNU Octave process driven line by line: commands on its stdin, tagged answers on its
stdout, its stderr kept in a file for the messages of a failure. The peer toolbox
(meicp.bench.peer_toolbox) runs the published BDCA toolbox through it.

Octave reads the commands with its interpreter as they come (a pipe read with fgetl(stdin)
would wait for a full buffer); an answer is one line of tab-separated fields starting with a
tag (and, for a request, its id), or ``meicp-error`` with the request id and the message.
"""
from __future__ import annotations

import os
import queue
import shutil
import subprocess
import threading
import time
from pathlib import Path
from typing import IO

from .._errors import BackendUnavailable, InputError, MEiCPError

INSTALL_OCTAVE = ("install GNU Octave (Debian/Ubuntu: apt-get install octave; macOS: brew install "
                  "octave; https://octave.org/download) or pass the path of octave-cli")
#: every BLAS and OpenMP on one thread, as meicp's own timings run
ONE_THREAD = {v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                               "BLIS_NUM_THREADS", "GOTO_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")}


class PeerToolboxError(MEiCPError):
    """The peer toolbox cannot be run; the message names the cause and the fix."""


class OctaveMissing(PeerToolboxError, BackendUnavailable):
    """octave-cli is not installed or not where it was looked for."""


class NotAToolbox(PeerToolboxError, InputError):
    """The folder is not a checkout of BDCA_SEiCP_SQEiCP (or lacks an instance's file)."""


class OctaveFailed(PeerToolboxError):
    """Octave stopped or reported an error; the message ends with the tail of its stderr."""


class PeerTimeout(PeerToolboxError):
    """One instance took longer than allowed; the Octave process was stopped."""


def find_octave(octave: str | os.PathLike[str] | None = None) -> str:
    """The octave-cli executable: ``octave`` if given (a path or a name on PATH), else
    octave-cli."""
    wanted = str(octave) if octave is not None else "octave-cli"
    found = shutil.which(wanted)
    if found is None:
        where = "is not an executable" if octave is not None else "was not found on PATH"
        raise OctaveMissing(f"{wanted} {where}: {INSTALL_OCTAVE}. The peer's stored figures "
                            f"(meicp.peer.peer_figures()) do not need it.")
    return found


class OctaveSession:
    """An ``octave-cli`` started in ``work`` (its stderr in work/octave-stderr.log).
    ``timeout_hint`` is added to a timeout's message: how to allow more time."""

    def __init__(self, octave: str, work: Path, timeout_hint: str = ""):
        self.octave = octave
        self.work = Path(work)
        self.timeout_hint = timeout_hint
        self._proc: subprocess.Popen[str] | None = None
        self._lines: queue.Queue[str | None] | None = None
        self._stderr: IO[str] | None = None

    def start(self, ready_command: str, tag: str, timeout: float) -> list[str]:
        """Start Octave, send ``ready_command`` and return the fields of its ``tag`` answer."""
        if self._stderr is not None:
            self._stderr.close()
        self._stderr = open(self.work / "octave-stderr.log", "w+", encoding="utf-8",
                            errors="replace")
        self._proc = subprocess.Popen(
            [self.octave, "--norc", "--no-history", "--no-window-system", "--quiet"],
            cwd=self.work, env={**os.environ, **ONE_THREAD}, stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=self._stderr, text=True, bufsize=1)
        self._lines = queue.Queue()
        threading.Thread(target=self._read, args=(self._proc.stdout, self._lines),
                         daemon=True).start()
        self.send(ready_command, "starting up")
        return self.answer(tag, time.monotonic() + timeout, "starting up")

    def send(self, command: str, doing: str) -> None:
        """One command line; OctaveFailed when Octave has stopped."""
        assert self._proc is not None and self._proc.stdin is not None
        try:
            self._proc.stdin.write(command + "\n")
            self._proc.stdin.flush()
        except OSError:
            try:
                code: int | str = self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                code = "none yet"
            self.stop()
            raise OctaveFailed(f"Octave stopped (exit code {code}) while {doing}."
                               f"{self.stderr_tail()}") from None

    @staticmethod
    def _read(stream: IO[str], lines: queue.Queue[str | None]) -> None:
        for line in stream:
            lines.put(line.rstrip("\n"))
        lines.put(None)

    def stderr_tail(self, lines: int = 15) -> str:
        """The last lines Octave wrote to stderr, as the end of a message."""
        if self._stderr is None:
            return ""
        self._stderr.flush()
        self._stderr.seek(0)
        tail = self._stderr.read().strip().splitlines()[-lines:]
        return ("\nOctave's stderr ends with:\n  " + "\n  ".join(tail)) if tail else ""

    def answer(self, tag: str, deadline: float, doing: str,
               request_id: str | None = None) -> list[str]:
        """The fields after ``tag`` (and the request id) of Octave's answer; raises on an error
        answer, on Octave's exit and past the deadline (a monotonic time)."""
        assert self._lines is not None and self._proc is not None
        other: list[str] = []
        while True:
            try:
                line = self._lines.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                self.stop()
                raise PeerTimeout(f"Octave did not finish {doing} in time and was stopped"
                                  f"{'; ' + self.timeout_hint if self.timeout_hint else ''}."
                                  ) from None
            if line is None:
                code = self._proc.wait()
                self._proc = None
                said = ("; it printed: " + " | ".join(other[-5:])) if other else ""
                raise OctaveFailed(f"Octave stopped (exit code {code}) while {doing}{said}."
                                   f"{self.stderr_tail()}")
            fields = line.split("\t")
            if fields[0] == tag and (request_id is None or fields[1:2] == [request_id]):
                return fields[1 if request_id is None else 2:]
            if fields[0] == "meicp-error" and fields[1:2] == [request_id]:
                raise OctaveFailed(f"Octave reported an error while {doing}: "
                                   f"{' '.join(fields[2:])}.{self.stderr_tail()}")
            other.append(line)

    def stop(self) -> None:
        """Kill the process (it is gone afterwards)."""
        if self._proc is not None:
            self._proc.kill()
            self._proc.wait()
            self._proc = None

    def close(self) -> None:
        """End Octave's input (it exits), kill it if it does not, close the stderr file."""
        if self._proc is not None and self._proc.poll() is None:
            try:
                assert self._proc.stdin is not None
                self._proc.stdin.close()
                self._proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.stop()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    @property
    def running(self) -> bool:
        """Whether the Octave process is up."""
        return self._proc is not None and self._proc.poll() is None
