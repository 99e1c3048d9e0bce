"""The public EiCP test sets RANDEICP, NEP and RANDQEICP as MEiCP instances.

They come from the MATLAB toolbox BDCA_SEiCP_SQEiCP (MIT licence; Y.-S. Niu, "An accelerated DC
programming approach with exact line search for the symmetric eigenvalue complementarity
problem", arXiv 2301.09098) and ship with the package in a compact form, the same numbers
(``meicp/data/peer``: its README.md says where they come from and how they were converted; its
LICENSE is the toolbox's).

RANDEICP and NEP are symmetric EiCPs (free set empty) w = λBx − Ax with B = I and A already
shifted by μ: the stored problem's λ is the original one plus μ. The NEP matrices are 1–15 %
full and are handed over as scipy.sparse. RANDQEICP holds quadratic EiCPs w = λ²Ix + λBx + Cx
(B symmetric, C = −SPD); their instance is the toolbox's symmetric 2n reduction
EiCP(G, D) with D = [[I, 0], [0, −C]], G = [[μI − B, −C], [−C, −μC]] and z = (x, x/λ) ≥ 0, whose
λ is the original one plus μ, and ``quadratic`` is the problem itself.

The data are found, in this order, from the ``data`` argument, the MEICP_PEER_DATA environment
variable, or the package's own copy. A folder may hold the compact ``.npz`` files or the
toolbox's original ``.mat`` files (a checkout of the toolbox works as it is).
The peer's figures (seconds, iterations, λ, residual: the toolbox's BDCA run through Octave by
``meicp.bench.peer_toolbox``) are in ``peer_figures.csv`` beside the package's copy, with the
machine and date they were measured on.
"""
from __future__ import annotations

import csv
import io
import os
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp

from ._errors import InputError, MEiCPError
from ._problem import MEiCP, QuadraticMEiCP

if TYPE_CHECKING:
    from importlib.abc import Traversable

__all__ = ["ENV", "FAMILIES", "HOW_TO_GET", "PeerDataMissing", "PeerInstance", "SOURCE",
           "available", "data_dir", "load", "names", "peer_figures", "toolbox_reduction"]

#: the test sets, in the order names() lists them
FAMILIES = ("RANDEICP", "NEP", "RANDQEICP")
#: the environment variable naming a folder of the test sets (read when no data is given)
ENV = "MEICP_PEER_DATA"
#: where the toolbox and its test sets come from
SOURCE = "https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP"
#: how to get the test sets, as PeerDataMissing says it
HOW_TO_GET = (f"reinstall meicp (the package ships them in meicp/data/peer), or set {ENV} to a "
              f"checkout of the toolbox ({SOURCE}: git clone it; its .mat files are read as they "
              "are)")


class PeerDataMissing(MEiCPError, FileNotFoundError):
    """The test sets are not where they were looked for.

    Parameters
    ----------
    message : str
        Where they were looked for, and how to get them (HOW_TO_GET).
    """


def _package_copy():
    return resources.files("meicp").joinpath("data", "peer")


def data_dir(data: str | os.PathLike[str] | None = None) -> Path | Traversable:
    """The folder the instances are read from: ``data``, $MEICP_PEER_DATA or the package's copy.

    Parameters
    ----------
    data : str or path-like, optional
        A folder of the test sets (compact .npz or the toolbox's .mat files, one subfolder per
        family). Default: $MEICP_PEER_DATA, else the package's own copy.

    Returns
    -------
    Path or importlib.abc.Traversable
        The folder (the package's copy is a resource folder, read through ``joinpath``).

    Raises
    ------
    PeerDataMissing
        The folder chosen does not exist or holds no family's subfolder.
    """
    if data is not None:
        where, label = Path(data), "the data argument"
    elif os.environ.get(ENV):
        where, label = Path(os.environ[ENV]), f"{ENV}"
    else:
        where, label = _package_copy(), "the package's copy"
    if not where.is_dir() or not any(where.joinpath(f).is_dir() for f in FAMILIES):
        raise PeerDataMissing(f"the public EiCP test sets are not in {where} ({label}): "
                              f"{HOW_TO_GET}.")
    return where


def available(data: str | os.PathLike[str] | None = None) -> bool:
    """Whether the test sets can be found (as :func:`data_dir` looks for them).

    Parameters
    ----------
    data : str or path-like, optional
        A folder of the test sets (compact .npz or the toolbox's .mat files, one subfolder per
        family). Default: $MEICP_PEER_DATA, else the package's own copy.

    Returns
    -------
    bool
        False where :func:`data_dir` would raise PeerDataMissing.
    """
    try:
        data_dir(data)
    except PeerDataMissing:
        return False
    return True


@dataclass
class PeerInstance:
    """One instance of the public test sets, as :func:`load` returns it.

    Attributes
    ----------
    name : str
        E.g. "RANDEICP_-1_1_50", "NEP_ck400", "RANDQEICP_0.05_50".
    family : str
        One of FAMILIES.
    problem : MEiCP
        The instance as stored (shifted by μ): λ_original = λ − shift. For RANDQEICP the
        toolbox's symmetric 2n reduction.
    shift : float
        μ.
    x0 : ndarray
        The toolbox's starting point.
    peer : dict
        The peer's published figures for this instance (:func:`peer_figures`), or empty.
    quadratic : QuadraticMEiCP or None
        RANDQEICP: the quadratic problem (λ²I + λB + C)x = w itself, unshifted; else None.
    """
    name: str
    family: str
    problem: MEiCP
    shift: float
    x0: np.ndarray
    peer: dict = field(default_factory=dict)
    quadratic: QuadraticMEiCP | None = None

    @property
    def n(self) -> int:
        """The size of ``problem`` (2n of the quadratic for RANDQEICP)."""
        return self.problem.n


def _family(name: str) -> str:
    family = name.split("_", 1)[0]
    if family not in FAMILIES:
        raise InputError(f"unknown peer instance {name!r}: names start with one of "
                         f"{', '.join(FAMILIES)}.")
    return family


def _files(folder: Any, family: str) -> dict[str, Any]:
    """Instance name → file in one family folder (compact .npz preferred over the toolbox's
    .mat)."""
    out: dict[str, Any] = {}
    fam = folder.joinpath(family)
    if not fam.is_dir():
        return out
    for entry in sorted(fam.iterdir(), key=lambda e: e.name):
        stem, dot, ext = entry.name.rpartition(".")
        if ext not in ("npz", "mat") or not dot:
            continue
        name = stem.removesuffix(".mtx")
        if ext == "npz" or name not in out:
            out[name] = entry
    return out


def _size(name: str) -> int:
    """n from the name: the last number (RANDEICP_-1_1_50 → 50; NEP_ck400 → 400)."""
    return int(re.findall(r"(\d+)", name)[-1])


def names(family: str | None = None, max_n: int | None = None,
          data: str | os.PathLike[str] | None = None) -> list[str]:
    """The names of the instances present, by family (in FAMILIES' order), then size.

    Parameters
    ----------
    family : str, optional
        Only this family (one of FAMILIES).
    max_n : int, optional
        Only the instances with n ≤ max_n (n from the name: its last number).
    data : str or path-like, optional
        A folder of the test sets (compact .npz or the toolbox's .mat files, one subfolder per
        family). Default: $MEICP_PEER_DATA, else the package's own copy.

    Returns
    -------
    list of str
        The names, for :func:`load`.

    Raises
    ------
    InputError
        An unknown family.
    PeerDataMissing
        The test sets are not found.

    Examples
    --------
    >>> from meicp import peer
    >>> peer.names("RANDEICP", max_n=50)
    ['RANDEICP_-10_10_50', 'RANDEICP_-1_1_50']
    """
    folder = data_dir(data)
    families = FAMILIES if family is None else (_family(family + "_"),)
    out = [nm for fam in families for nm in _files(folder, fam)]
    out.sort(key=lambda nm: (FAMILIES.index(_family(nm)), _size(nm), nm))
    return [nm for nm in out if max_n is None or _size(nm) <= max_n]


def _figures_file():
    return _package_copy().joinpath("peer_figures.csv")


def _optional_float(text) -> float | None:
    return float(text) if text not in (None, "") else None


def peer_figures() -> dict[str, dict[str, Any]]:
    """The peer's stored figures (peer_figures.csv beside the package's copy), by instance.

    Returns
    -------
    dict
        Instance name → a dict of n, seconds (wall), iterations, capped, lam (λ, unshifted),
        residual (meicp's, of the peer's x on the instance) and where they were measured
        (machine, date, settings); with cpu_seconds, repeats and, on RANDQEICP,
        quadratic_residual (of the quadratic itself) where the file has them, else None.
        Empty when the file is not there.
    """
    path = _figures_file()
    if not path.is_file():
        return {}
    out = {}
    with path.open("r", encoding="utf-8") as f:
        for row in csv.DictReader(line for line in f if not line.startswith("#")):
            repeats = row.get("repeats")
            out[row["instance"]] = dict(
                n=int(row["n"]), seconds=float(row["seconds"]), iterations=int(row["iterations"]),
                capped=row["capped"] == "yes", lam=float(row["lam"]),
                residual=float(row["residual"]),
                machine=row["machine"], date=row["date"], settings=row["settings"],
                cpu_seconds=_optional_float(row.get("cpu_seconds")),
                repeats=int(repeats) if repeats else None,
                quadratic_residual=_optional_float(row.get("quadratic_residual")))
    return out


def toolbox_reduction(damping: Any, K: Any, shift: float) -> tuple[sp.csr_array, sp.csr_array]:
    """The toolbox's symmetric 2n reduction of (λ²I + λ·damping + K)x = w, shifted by μ.

    G = [[μI − damping, −K], [−K, −μK]], D = [[I, 0], [0, −K]], with z = (x, x/λ)
    (QuadraticMEiCP.symmetric_reduction with M = I); λ_G = λ + μ.

    Parameters
    ----------
    damping : array_like or sparse matrix
        The n × n damping matrix (the toolbox's B), symmetric.
    K : array_like or sparse matrix
        The n × n stiffness-like matrix (the toolbox's C), −K symmetric positive definite.
    shift : float
        The shift μ.

    Returns
    -------
    G : scipy.sparse.csr_array
        The 2n × 2n matrix G of EiCP(G, D).
    D : scipy.sparse.csr_array
        The 2n × 2n matrix D.

    Raises
    ------
    InputError
        damping or K not real, square, finite or of one shape.
    """
    n = damping.shape[0]
    return QuadraticMEiCP(sp.identity(n, format="csr"), damping, K).symmetric_reduction(shift)


def _csr(d, prefix: str) -> sp.csr_matrix:
    shape = tuple(int(s) for s in d[f"{prefix}_shape"])
    return sp.csr_matrix((d[f"{prefix}_data"], d[f"{prefix}_indices"], d[f"{prefix}_indptr"]),
                         shape=shape)


def _read_npz(entry) -> dict:
    with entry.open("rb") as f:
        with np.load(io.BytesIO(f.read())) as d:
            return {k: d[k] for k in d.files}


def _read_mat(entry) -> dict:
    """The toolbox's own file, turned into the compact form's arrays."""
    import scipy.io as sio
    with entry.open("rb") as f:
        d = sio.loadmat(io.BytesIO(f.read()))
    out = dict(mu=np.asarray(d["mu"], dtype=np.float64).ravel()[0])
    if "z0" in d:
        out["z0"] = np.asarray(d["z0"], dtype=np.float64).ravel()
        out["B"] = sp.csr_matrix(d["B"], dtype=np.float64)
        out["C"] = sp.csr_matrix(d["C"], dtype=np.float64)
    else:
        out["x0"] = np.asarray(d["x0"], dtype=np.float64).ravel()
        out["A"] = np.asarray(d["A"], dtype=np.float64)
    return out


def load(name: str, data: str | os.PathLike[str] | None = None) -> PeerInstance:
    """One instance of the test sets, by name.

    Parameters
    ----------
    name : str
        One of :func:`names`.
    data : str or path-like, optional
        A folder of the test sets (compact .npz or the toolbox's .mat files, one subfolder per
        family). Default: $MEICP_PEER_DATA, else the package's own copy.

    Returns
    -------
    PeerInstance
        The problem (shifted), its shift, the toolbox's start and the peer's figures.

    Raises
    ------
    InputError
        An unknown family or instance (the message lists the family's instances).
    PeerDataMissing
        The test sets are not found.

    Examples
    --------
    >>> from meicp import peer
    >>> inst = peer.load("RANDEICP_-1_1_50")
    >>> inst.problem
    MEiCP(n=50, |F|=0, |C|=50, dense, symmetric=True, name='RANDEICP_-1_1_50')
    >>> inst.x0.shape
    (50,)
    """
    family = _family(name)
    entry = _files(data_dir(data), family).get(name)
    if entry is None:
        raise InputError(f"peer instance {name!r} is not in the test sets; the {family} instances "
                         f"are {', '.join(names(family, data=data))}.")
    d = _read_npz(entry) if entry.name.endswith(".npz") else _read_mat(entry)
    shift = float(d["mu"])
    if family == "RANDQEICP":
        damping = d["B"] if "B" in d else _csr(d, "B")
        K = d["C"] if "C" in d else _csr(d, "C")
        n = damping.shape[0]
        quadratic = QuadraticMEiCP(sp.identity(n, format="csr"), damping, K,
                                   name=f"{name} (quadratic)")
        G, D = quadratic.symmetric_reduction(shift)
        return PeerInstance(name, family, MEiCP(G, D, name=name), shift, d["z0"],
                            peer=peer_figures().get(name, {}), quadratic=quadratic)
    if "A" in d:
        A = d["A"]
    elif family == "NEP":
        A = _csr(d, "A")
    else:
        n = d["x0"].size
        A = np.zeros((n, n))
        A[np.triu_indices(n)] = d["A_triu"]
        A = A + np.triu(A, 1).T
    if family == "NEP" and not sp.issparse(A):
        A = sp.csr_matrix(A)
    B = sp.identity(A.shape[0], format="csr") if sp.issparse(A) else np.eye(A.shape[0])
    return PeerInstance(name, family, MEiCP(A, B, name=name), shift, d["x0"],
                        peer=peer_figures().get(name, {}))
