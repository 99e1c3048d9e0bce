"""Results that are never lost or mixed: a CSV written row by row (appended and flushed as each
row finishes, so that Ctrl-C, a crash or a lost cluster leaves every finished row on disk), a
whole table replaced at once (a temporary file, then a rename), and an output folder that is
refused when it already holds a run's files unless the caller asks to overwrite them."""
from __future__ import annotations

import csv
import os
from pathlib import Path

from ._errors import InputError


class RowWriter:
    """A CSV with a fixed header; ``write`` appends one row and flushes it."""

    def __init__(self, path, fieldnames: list[str]):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=fieldnames, extrasaction="ignore")
        self._writer.writeheader()
        self._file.flush()
        self.count = 0

    def write(self, row: dict) -> None:
        self._writer.writerow(row)
        self._file.flush()
        self.count += 1

    def close(self) -> None:
        self._file.close()


def replace_csv(rows: list[dict], path, fieldnames: list[str]) -> Path:
    """Write the whole table to ``path.part``, then rename it over ``path``: an existing table is
    never left half-written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.name + ".part")
    with part.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fieldnames, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    os.replace(part, path)
    return path


def count_rows(path) -> int:
    """Data rows in a CSV with a header (0 when there is no file)."""
    path = Path(path)
    if not path.exists():
        return 0
    with path.open(newline="") as fh:
        return max(sum(1 for _ in csv.reader(fh)) - 1, 0)


def claim_folder(out, outputs, overwrite: bool, option: str = "--out") -> Path:
    """Make ``out`` ready for one run's ``outputs`` (file names), before any work: refused when it
    is a file, cannot be made or written, or already holds one of ``outputs`` (unless
    ``overwrite``, which removes them, so that the folder never mixes two runs)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{option} {out} is a file: give a folder for {', '.join(outputs)}.")
    held = [name for name in outputs if (out / name).exists()]
    if held and not overwrite:
        raise InputError(f"{option} {out} already holds results ({', '.join(held)}): choose "
                         "another "
                         "folder or pass --overwrite to replace them.")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{option} {out} cannot be made: {exc.strerror or exc}.") from None
    if not os.access(out, os.W_OK):
        raise InputError(f"{option} {out} is not writable: choose another folder.")
    for name in held:
        (out / name).unlink()
    return out
