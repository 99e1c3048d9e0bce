"""The public EiCP test sets in ../shared/peer-data (see its README.md) as MEiCP instances.

RANDEICP and NEP are symmetric EiCPs (free set empty) w = λBx − Ax with B = I and A already
shifted by μ: the stored problem's λ is the original one plus μ. The toolbox stores the NEP
matrices dense although they are 1–15 % full; they are loaded as scipy.sparse (same entries). RANDQEICP holds quadratic EiCPs
w = λ²Ax + λBx + Cx (A = I, B symmetric, C = −SPD) with the toolbox's symmetric 2n reduction:
EiCP(G, D) with D = [[A, 0], [0, −C]], G = [[μA − B, −C], [−C, −μC]] and z = (x, x/λ) ≥ 0,
whose λ is the original one plus μ.

The folder is found from MEICP_PEER_DATA, else ../shared/peer-data beside the project.
The peer's published figures (seconds, iterations, λ, residual) are read from that README.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp

from .problem import MEiCP, MEiCPError

FAMILIES = ("RANDEICP", "NEP", "RANDQEICP")
#: instances with fewer nonzeros than this fraction are handed over as scipy.sparse
SPARSE_BELOW = 0.2


def data_dir() -> Path:
    env = os.environ.get("MEICP_PEER_DATA")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "shared" / "peer-data"


@dataclass
class PeerInstance:
    name: str            # e.g. "RANDEICP_-1_1_50", "NEP_ck400", "RANDQEICP_0.05_50"
    family: str
    problem: MEiCP       # as stored (shifted): λ_original = λ − shift
    shift: float
    x0: np.ndarray       # the toolbox's starting point
    peer: dict = field(default_factory=dict)  # the peer's figures from the README, if any
    quadratic: dict | None = None  # RANDQEICP: M, damping, K of (λ²M + λ·damping + K)x = w

    @property
    def n(self) -> int:
        return self.problem.n


def _path_of(name: str) -> Path:
    family = name.split("_", 1)[0]
    if family not in FAMILIES:
        raise MEiCPError(f"unknown peer instance {name!r}: names start with one of {', '.join(FAMILIES)}.")
    stem = f"{name}.mtx.mat" if family == "NEP" else f"{name}.mat"
    path = data_dir() / family / stem
    if not path.exists():
        raise MEiCPError(f"peer instance {name!r} not found at {path}; set MEICP_PEER_DATA to the "
                         "peer-data folder (see ../shared/peer-data/README.md).")
    return path


def names(family: str | None = None, max_n: int | None = None) -> list[str]:
    """Instances present on disk, smallest first; optionally one family and n <= max_n."""
    out = []
    for fam in FAMILIES if family is None else (family,):
        for p in sorted((data_dir() / fam).glob("*.mat")):
            out.append(p.name.removesuffix(".mat").removesuffix(".mtx"))
    def size(nm):
        m = re.search(r"_(\d+)$", nm)
        return int(m.group(1)) if m and not nm.startswith("NEP") else _nep_size(nm)
    out = sorted(out, key=lambda nm: (FAMILIES.index(nm.split("_", 1)[0]), size(nm), nm))
    if max_n is not None:
        out = [nm for nm in out if size(nm) <= max_n]
    return out


def _nep_size(name: str) -> int:
    m = re.search(r"(\d+)", name.split("_", 1)[1])
    return int(m.group(1)) if m else 0


def peer_figures() -> dict[str, dict]:
    """The peer's table from the README: instance → seconds, iterations, λ, residual."""
    readme = data_dir() / "README.md"
    out = {}
    if not readme.exists():
        return out
    for line in readme.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 6 or not re.match(r"^(RANDEICP|NEP)", cells[0]):
            continue
        inst = cells[0].replace("NEP ", "NEP_")
        try:
            out[inst] = dict(n=int(cells[1]), seconds=float(cells[2]),
                             iterations=int(cells[3].split()[0]), lam=float(cells[4]),
                             residual=float(cells[5]), capped="cap" in cells[3])
        except ValueError:
            continue
    return out


def load(name: str) -> PeerInstance:
    """One instance by name (see ``names()``)."""
    path = _path_of(name)
    d = sio.loadmat(path)
    family = name.split("_", 1)[0]
    shift = float(np.asarray(d["mu"]).ravel()[0])
    if family == "RANDQEICP":
        M = sp.csr_matrix(np.asarray(d["A"], dtype=np.float64))
        damping = sp.csr_matrix(d["B"], dtype=np.float64)
        K = sp.csr_matrix(d["C"], dtype=np.float64)
        problem = MEiCP(sp.csr_matrix(d["G"], dtype=np.float64), sp.csr_matrix(d["D"], dtype=np.float64),
                        name=name)
        x0 = np.asarray(d["z0"], dtype=np.float64).ravel()
        return PeerInstance(name, family, problem, shift, x0,
                            quadratic=dict(M=M, damping=damping, K=K))
    A = np.asarray(d["A"], dtype=np.float64)
    B = np.asarray(d["B"], dtype=np.float64)
    if np.count_nonzero(A) < SPARSE_BELOW * A.size:  # the NEP matrices are sparse, stored dense
        A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    problem = MEiCP(A, B, name=name)
    x0 = np.asarray(d["x0"], dtype=np.float64).ravel()
    return PeerInstance(name, family, problem, shift, x0, peer=peer_figures().get(name, {}))
