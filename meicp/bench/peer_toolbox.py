"""The peer itself: the published BDCA toolbox run through GNU Octave, instance by instance.

    with PeerToolbox("BDCA_SEiCP_SQEiCP") as peer_toolbox:
        run = peer_toolbox.run("RANDEICP_-1_1_50", repeats=3)   # a PeerRun
        run.seconds, run.cpu_seconds, run.iterations, run.lam, run.residual

The toolbox (https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP, MIT licence, by Y.-S. Niu) is not
part of meicp: the user points at a checkout of it. Its three DCAM classes derive from
``matlab.mixin.Copyable``, which Octave lacks; nothing in the toolbox copies them, so deriving
from ``handle`` changes nothing else. ``PeerToolbox`` copies the code folders (DCAM, functions)
to a temporary folder, makes that one-line change in the copy only, writes meicp's own driver
(``bdca_driver.m``, beside this module) there and starts one ``octave-cli`` that serves every
instance (its start-up is paid once; meicp.bench._octave drives it). The instance is read by
Octave from the toolbox's own .mat file, after a check that it holds the numbers of meicp's copy.

What the driver runs is the toolbox's BDCA (LnP model) with the settings of its published test
scripts: tolx 1e-8, FISTA tolerance 1e-6, at most 10⁴ iterations, exact line search, from the
stored x0; etabar = n on RANDEICP and NEP, 10·max(condest G, condest D) on RANDQEICP, which it
solves on its symmetric 2n reduction EiCP(G, D) from z0. Times are taken inside Octave around
the solver call alone (wall: tic/toc; CPU: cputime), a warm-up call first, then the median of
the repeats; BLAS and OpenMP are held to one thread. λ is reported unshifted (the stored λ − μ)
and judged by meicp's residual on meicp's own instance (``meicp.peer.load(name).problem``); on
RANDQEICP also on the quadratic itself, with v the second block of z as the toolbox recovers it.
"""
from __future__ import annotations

import os
import platform
import re
import shutil
import tempfile
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp

from .. import peer
from .._errors import MEiCPError
from .._linalg import dense
from .._problem import residual
from ._octave import (
    NotAToolbox,
    OctaveFailed,
    OctaveMissing,
    OctaveSession,
    PeerTimeout,
    PeerToolboxError,
    find_octave,
)

# the errors a user of the peer toolbox catches, with the toolbox's own names
__all__ = ["NotAToolbox", "OctaveFailed", "OctaveMissing", "PeerRun", "PeerTimeout",
           "PeerToolbox", "PeerToolboxError", "check_toolbox", "find_octave", "patch_for_octave"]

SOURCE = peer.SOURCE
DRIVER = "bdca_driver.m"
CODE_FOLDERS = ("DCAM", "functions")
CLASSES = ("DCAM/@dca/dca.m", "DCAM/@dcfunc/dcfunc.m", "DCAM/@dcp/dcp.m")
REQUIRED = CLASSES + ("functions/FISTA.m", "functions/fobj_eval_LnP.m", "functions/simplexproj.m",
                      "functions/findbestsz.m")
COPYABLE = re.compile(r"^(\s*classdef\s+\w+\s*<\s*)matlab\.mixin\.Copyable\b", re.MULTILINE)
HANDLE = re.compile(r"^\s*classdef\s+\w+\s*<\s*handle\b", re.MULTILINE)
SETTINGS = {
    "EiCP": ("BDCA LnP, tolx 1e-8, FISTA tol 1e-6, maxit 1e4, exact line search, etabar n, "
             "stored x0"),
    "RANDQEICP": ("BDCA LnP on the 2n reduction EiCP(G, D), tolx 1e-8, FISTA tol 1e-6, maxit 1e4, "
                  "exact line search, etabar 10·max(condest G, condest D), stored z0"),
}


@dataclass
class PeerRun:
    """The toolbox's BDCA on one instance, timed inside Octave around the solver call."""
    instance: str
    family: str
    n: int                      # unknowns of the problem solved (RANDQEICP: 2n, the reduction)
    seconds: float              # wall, median of the repeats
    cpu_seconds: float          # CPU, median of the repeats
    walls: tuple[float, ...]    # every repeat (after the warm-up)
    cpus: tuple[float, ...]
    setup_seconds: float        # outside the timed call: etabar (two condest on RANDQEICP)
    iterations: int
    capped: bool                # stopped at 10⁴ iterations
    lam: float                  # unshifted: the stored problem's λ − μ
    x: np.ndarray               # the toolbox's x as returned (RANDQEICP: z, length 2n)
    residual: float             # meicp's residual of (λ + μ, x) on meicp's instance
    quadratic_residual: float | None  # RANDQEICP: of (λ, v = z[n:]) on the quadratic itself
    etabar: float
    settings: str


def check_toolbox(directory) -> Path:
    """``directory`` as a Path after checking it holds the toolbox's code."""
    root = Path(directory).expanduser()
    how = f"git clone {SOURCE} and pass the folder it makes"
    if not root.is_dir():
        raise NotAToolbox(f"{root} is not a folder: {how}.")
    missing = [f for f in REQUIRED if not (root / f).is_file()]
    if missing:
        raise NotAToolbox(f"{root} is not a checkout of the BDCA_SEiCP_SQEiCP toolbox (it lacks "
                          f"{', '.join(missing)}): {how}.")
    return root


def patch_for_octave(text: str, where: str) -> str:
    """``classdef X < matlab.mixin.Copyable`` → ``classdef X < handle`` (Octave has no
    matlab.mixin.Copyable; the toolbox never copies these objects)."""
    patched, count = COPYABLE.subn(r"\1handle", text)
    if count == 0 and not HANDLE.search(text):
        raise NotAToolbox(f"{where} does not declare a class derived from matlab.mixin.Copyable or "
                          "handle: not the toolbox's DCAM class; use a pristine checkout of "
                          f"{SOURCE}.")
    return patched


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _quoted(value) -> str:
    """An Octave single-quoted string literal."""
    text = value.as_posix() if isinstance(value, Path) else str(value)
    return "'" + text.replace("'", "''") + "'"


def _same(a, b) -> bool:
    if sp.issparse(a) and sp.issparse(b):
        return a.shape == b.shape and (sp.csr_matrix(a) != sp.csr_matrix(b)).nnz == 0
    a, b = dense(a), dense(b)
    return a.shape == b.shape and np.array_equal(a, b)


class PeerToolbox:
    """One Octave process running the toolbox's BDCA on meicp's peer instances (see the module).

    ``timeout`` bounds one ``run`` (loading, the warm-up and every repeat together);
    ``octave`` names the Octave executable (default: octave-cli on PATH). Use it as a context
    manager, or call ``close()``: that stops Octave and removes the temporary folder.
    """

    def __init__(self, directory, octave=None, timeout: float = 900.0,
                 start_timeout: float = 120.0):
        self.directory = check_toolbox(directory)
        self.octave = find_octave(octave)
        if not (timeout > 0 and start_timeout > 0):
            raise MEiCPError(f"timeout and start_timeout must be positive seconds, got {timeout} "
                             f"and {start_timeout}.")
        self.timeout = float(timeout)
        self.start_timeout = float(start_timeout)
        self.startup_seconds = float("nan")
        self.octave_version = self.blas = self.lapack = ""
        self._workdir: tempfile.TemporaryDirectory[str] | None = None
        self._session: OctaveSession | None = None
        self._requests = 0
        self._checked: set[str] = set()

    # -- the process -------------------------------------------------------------------------
    def _prepare(self) -> Path:
        """The temporary folder: the code folders, patched for Octave, and the driver."""
        if self._workdir is None:
            self._workdir = tempfile.TemporaryDirectory(prefix="meicp-peer-toolbox-")
            work = Path(self._workdir.name)
            for folder in CODE_FOLDERS:
                shutil.copytree(self.directory / folder, work / folder)
            for cls in CLASSES:
                path = work / cls
                text = path.read_text(encoding="utf-8")
                path.write_text(patch_for_octave(text, str(self.directory / cls)),
                                encoding="utf-8")
            driver = resources.files("meicp.bench").joinpath(DRIVER)
            (work / DRIVER).write_bytes(driver.read_bytes())
        return Path(self._workdir.name)

    def start(self) -> PeerToolbox:
        """Start Octave (done by the first ``run`` if not called); waits until it is ready."""
        if self.running:
            return self
        work = self._prepare()
        self._session = OctaveSession(
            self.octave, work,
            timeout_hint=("allow more with PeerToolbox(timeout=..., start_timeout=...) (now "
                          f"{self.timeout:g} s per instance, {self.start_timeout:g} s to start)"))
        started = time.perf_counter()
        paths = ", ".join(_quoted(work / f) for f in ("", *CODE_FOLDERS))
        ready = self._session.start(
            f"more off; addpath({paths}); printf('meicp-ready\\t%s\\t%s\\t%s\\n', version(), "
            "version('-blas'), version('-lapack')); fflush(stdout);",
            "meicp-ready", self.start_timeout)
        self.startup_seconds = time.perf_counter() - started
        self.octave_version, self.blas, self.lapack = (ready + ["", "", ""])[:3]
        return self

    def close(self) -> None:
        """Stop Octave and remove the temporary folder."""
        if self._session is not None:
            self._session.close()
            self._session = None
        if self._workdir is not None:
            self._workdir.cleanup()
            self._workdir = None

    @property
    def running(self) -> bool:
        """Whether the Octave process is up."""
        return self._session is not None and self._session.running

    @property
    def folder(self) -> Path | None:
        """The temporary folder holding the patched copy and the driver (None when closed)."""
        return Path(self._workdir.name) if self._workdir is not None else None

    def __enter__(self) -> PeerToolbox:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- the instances -----------------------------------------------------------------------
    def instance_file(self, name: str) -> Path:
        """The toolbox's .mat file of instance ``name`` (NEP files are named NAME.mtx.mat)."""
        family = name.split("_", 1)[0]
        for file_name in (f"{name}.mat", f"{name}.mtx.mat"):
            candidate = self.directory / family / file_name
            if candidate.is_file():
                return candidate
        raise NotAToolbox(f"{self.directory / family} has no file for {name} ({name}.mat or "
                          f"{name}.mtx.mat): the checkout is incomplete; clone {SOURCE} afresh.")

    def names(self, family: str | None = None) -> list[str]:
        """meicp's peer instances whose file is in this checkout."""
        out = []
        for name in peer.names(family):
            try:
                self.instance_file(name)
            except NotAToolbox:
                continue
            out.append(name)
        return out

    def _check_numbers(self, inst: peer.PeerInstance, path: Path):
        """The toolbox's file holds the numbers of meicp's instance (once per instance)."""
        if inst.name in self._checked:
            return
        d = sio.loadmat(path)
        quadratic = inst.family == "RANDQEICP"
        pairs = [("G" if quadratic else "A", inst.problem.A),
                 ("D" if quadratic else "B", inst.problem.B),
                 ("z0" if quadratic else "x0", inst.x0.reshape(-1, 1)),
                 ("mu", np.array([[inst.shift]]))]
        differ = [key for key, ours in pairs if key not in d or not _same(d[key], ours)]
        if differ:
            raise NotAToolbox(f"{path} does not hold the numbers of meicp's {inst.name} "
                              f"({', '.join(differ)} differ): it is not the toolbox's published "
                              "file; "
                              f"use a pristine checkout of {SOURCE}.")
        self._checked.add(inst.name)

    def run(self, name: str, repeats: int = 1, warmup: bool = True) -> PeerRun:
        """The toolbox's BDCA on instance ``name`` (see ``meicp.peer.names()``): a warm-up call
        (unless ``warmup`` is False), then ``repeats`` timed calls; medians are reported."""
        if int(repeats) < 1:
            raise MEiCPError(f"repeats must be at least 1, got {repeats}.")
        repeats = int(repeats)
        inst = peer.load(name)
        path = self.instance_file(name)
        self._check_numbers(inst, path)
        work = self.start().folder
        assert work is not None and self._session is not None      # start() made both
        self._requests += 1
        request_id = str(self._requests)
        out = work / f"result-{request_id}.mat"
        args = [_quoted(request_id), _quoted(inst.family), _quoted(path.resolve()), _quoted(out),
                str(repeats), str(int(bool(warmup)))]
        self._session.send(f"bdca_driver({', '.join(args)});", f"sending {name}")
        calls = repeats + int(bool(warmup))
        self._session.answer("meicp-done", time.monotonic() + self.timeout,
                             f"solving {name} ({calls} solver calls)", request_id)
        d = sio.loadmat(out, squeeze_me=True)
        out.unlink()
        x = np.atleast_1d(np.asarray(d["x"], dtype=np.float64))
        lam_stored = float(d["lam"])
        quadratic_residual = None
        if inst.quadratic is not None:
            quadratic_residual = residual(inst.quadratic, lam_stored - inst.shift,
                                          x[inst.quadratic.n:])
        walls = tuple(float(t) for t in np.atleast_1d(d["walls"]))
        cpus = tuple(float(t) for t in np.atleast_1d(d["cpus"]))
        return PeerRun(
            instance=name, family=inst.family, n=inst.n, seconds=float(np.median(walls)),
            cpu_seconds=float(np.median(cpus)), walls=walls, cpus=cpus,
            setup_seconds=float(d["setup_seconds"]), iterations=int(d["iterations"]),
            capped=bool(d["capped"]), lam=lam_stored - inst.shift, x=x,
            residual=residual(inst.problem, lam_stored, x), quadratic_residual=quadratic_residual,
            etabar=float(d["etabar"]),
            settings=SETTINGS["EiCP" if inst.quadratic is None else "RANDQEICP"])

    @property
    def machine(self) -> str:
        """Where the runs happen: Octave, its BLAS and LAPACK, the CPU."""
        self.start()
        return (f"GNU Octave {self.octave_version}, {self.blas}, {self.lapack}, {cpu_model()}, "
                f"{os.cpu_count()} CPUs")
