"""Convert the public EiCP test sets of the BDCA_SEiCP_SQEiCP toolbox to meicp's compact form.

    python tools/convert_peer_data.py TOOLBOX_DIR [--out meicp/data/peer]

TOOLBOX_DIR is a checkout of https://github.com/niuyishuai/BDCA_SEiCP_SQEiCP (MIT licence);
its RANDEICP/, NEP/ and RANDQEICP/ folders hold MATLAB v5 files. Each instance becomes one
compressed ``.npz`` in the same family folder, holding exactly the same numbers:

* RANDEICP (A dense and symmetric, B = I): the packed upper triangle of A (``A_triu``, row by row
  as numpy.triu_indices orders it), ``mu``, ``x0``;
* NEP (A 1–15 % full and symmetric, B = I; the toolbox stores it dense): A as CSR
  (``A_data``, ``A_indices``, ``A_indptr``), ``mu``, ``x0``;
* RANDQEICP (w = λ²Ix + λBx + Cx): B and C as CSR, ``mu``, ``z0``. The toolbox's symmetric 2n
  reduction G, D is not stored: ``meicp.peer`` rebuilds it from B, C and μ, and this script
  checks that the rebuilt matrices equal the stored ones bit for bit.

Every assumption the compact form makes (B = I, A symmetric, the quadratic's leading matrix I,
G and D as rebuilt) is checked here, and a file that breaks one is refused.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import scipy.io as sio
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from meicp.peer import toolbox_reduction  # noqa: E402  (the one construction of G, D)

FAMILIES = ("RANDEICP", "NEP", "RANDQEICP")


def _csr(prefix: str, M) -> dict:
    M = sp.csr_matrix(M, dtype=np.float64)
    M.sum_duplicates()
    M.sort_indices()
    return {f"{prefix}_data": M.data, f"{prefix}_indices": M.indices.astype(np.int32),
            f"{prefix}_indptr": M.indptr.astype(np.int32), f"{prefix}_shape": np.array(M.shape)}


def convert(path: Path, family: str) -> dict:
    d = sio.loadmat(path)
    mu = np.float64(np.asarray(d["mu"]).ravel()[0])
    if family == "RANDQEICP":
        n = int(np.asarray(d["n"]).ravel()[0])
        if not np.array_equal(np.asarray(d["A"], dtype=np.float64), np.eye(n)):
            raise SystemExit(f"{path}: the leading matrix A is not the identity")
        B, C = sp.csr_matrix(d["B"], dtype=np.float64), sp.csr_matrix(d["C"], dtype=np.float64)
        G, D = toolbox_reduction(B, C, float(mu))
        for name, rebuilt in (("G", G), ("D", D)):
            stored = sp.csr_matrix(d[name], dtype=np.float64)
            if (rebuilt != stored).nnz:
                raise SystemExit(f"{path}: the rebuilt {name} differs from the stored one")
        return dict(mu=mu, z0=np.asarray(d["z0"], dtype=np.float64).ravel(), **_csr("B", B),
                    **_csr("C", C))
    A = np.asarray(d["A"], dtype=np.float64)
    if not np.array_equal(np.asarray(d["B"], dtype=np.float64), np.eye(A.shape[0])):
        raise SystemExit(f"{path}: B is not the identity")
    if not np.array_equal(A, A.T):
        raise SystemExit(f"{path}: A is not exactly symmetric")
    x0 = np.asarray(d["x0"], dtype=np.float64).ravel()
    if family == "NEP":
        return dict(mu=mu, x0=x0, **_csr("A", A))
    return dict(mu=mu, x0=x0, A_triu=A[np.triu_indices(A.shape[0])])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("toolbox", type=Path, help="a checkout of niuyishuai/BDCA_SEiCP_SQEiCP")
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).resolve().parents[1] / "meicp" / "data" / "peer")
    ap.add_argument("--max-dense-n", type=int, default=600,
                    help="largest dense (RANDEICP) instance "
                    "kept (default 600: the two n = 800 files, 5 MB even packed, are left out)")
    args = ap.parse_args(argv)
    for family in FAMILIES:
        (args.out / family).mkdir(parents=True, exist_ok=True)
        for path in sorted((args.toolbox / family).glob("*.mat")):
            name = path.name.removesuffix(".mat").removesuffix(".mtx")
            arrays = convert(path, family)
            n = arrays["z0"].size // 2 if family == "RANDQEICP" else arrays["x0"].size
            if family == "RANDEICP" and n > args.max_dense_n:
                continue
            np.savez_compressed(args.out / family / f"{name}.npz", **arrays)
            print(f"{name}: n = {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
