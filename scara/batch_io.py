"""Files of many rows for the batch command line: CSV with units in the header, or NPY.

A CSV file names each column with its unit, ``theta1_rad,theta2_rad,theta3_rad,d4_mm``;
angles may be given in ``_deg`` and lengths in ``_m`` instead, and the reader converts.
An NPY file has no header: it holds a float array of shape (N, k) in the command
line's units (mm, and rad or deg by ``--deg``).

Reading never stops at a bad row (unless ``strict``): a row that is not k finite numbers
becomes a row of NaN and its reason is kept by row number, so that every input row has
an output row and nothing is dropped silently. Rows are read in chunks through
``numpy.loadtxt`` (fast, in C), falling back to a row-by-row parse only inside a chunk
that has a bad row.
"""

from __future__ import annotations

import io
import math
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from scara.errors import ScaraError

#: Rows per chunk while reading and writing: large enough for numpy, small enough to
#: keep temporaries far below the data's size.
CHUNK_ROWS = 65_536

_ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
_LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}


class BatchFileError(ScaraError):
    """A batch input or output file cannot be used.

    Attributes:
        path: The file.
        row: 1-based data row (the header is row 0), or None for the whole file.
        reason: What is wrong.
    """

    def __init__(self, path: str | Path, reason: str, row: int | None = None) -> None:
        self.path = str(path)
        self.row = row
        self.reason = reason
        where = f"{path}, row {row}" if row is not None else str(path)
        super().__init__(f"{where}: {reason}")


@dataclass(frozen=True)
class Column:
    """One column of a batch file.

    Attributes:
        name: Base name, e.g. ``theta1``.
        kind: ``"angle"``, ``"length"`` or ``"none"`` (no unit).
    """

    name: str
    kind: str

    def header(self, angle_unit: str) -> str:
        """Column name with the output unit suffix, e.g. ``theta1_rad`` or ``d4_mm``."""
        if self.kind == "angle":
            return f"{self.name}_{angle_unit}"
        if self.kind == "length":
            return f"{self.name}_mm"
        return self.name


@dataclass
class Rows:
    """Rows read from a batch file, in SI.

    Attributes:
        values: (N, k) values in SI (rad, m); NaN in every column of a bad row.
        bad: 1-based row number -> reason, for every bad row.
    """

    values: np.ndarray
    bad: dict[int, str] = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        """(N,) True for the rows that were read."""
        mask = np.ones(len(self.values), dtype=bool)
        mask[[r - 1 for r in self.bad]] = False
        return mask


def file_format(path: str | Path) -> str:
    """``"csv"`` or ``"npy"`` from a file name.

    Raises:
        BatchFileError: Another extension.
    """
    suffix = Path(path).suffix.lower()
    if suffix in (".csv", ".npy"):
        return suffix[1:]
    raise BatchFileError(path, f"unknown file type {suffix or '(none)'!r}: use .csv or .npy")


def read_rows(path: str | Path, columns: Sequence[Column], *, angle_unit: str = "rad",
              strict: bool = False, progress: bool | None = None) -> Rows:
    """Read a batch input file into SI values.

    Args:
        path: A ``.csv`` file (header names the columns and their units) or ``.npy``
            file ((N, k) floats in mm and ``angle_unit``).
        columns: The expected columns, in order.
        angle_unit: Unit of angles in an NPY file (``"rad"`` or ``"deg"``).
        strict: Raise at the first bad row instead of recording it.
        progress: Show a progress bar on stderr; None shows one when stderr is a terminal.

    Returns:
        The values in SI and the bad rows.

    Raises:
        BatchFileError: The file cannot be read, its header is wrong, or (``strict``) a
            row is bad.
    """
    kind = file_format(path)
    try:
        if kind == "npy":
            return _read_npy(path, columns, angle_unit, strict)
        with open(path, encoding="utf-8-sig", newline="") as f:  # -sig: a BOM is skipped
            return _read_csv(f, path, columns, strict, progress)
    except OSError as e:
        raise BatchFileError(path, f"cannot read ({e.strerror or e})") from e


def _read_npy(path: str | Path, columns: Sequence[Column], angle_unit: str, strict: bool
              ) -> Rows:
    try:
        array = np.load(path, allow_pickle=False)
    except ValueError as e:
        raise BatchFileError(path, f"not a numeric .npy file ({e})") from e
    k = len(columns)
    if array.ndim != 2 or array.shape[1] != k or not np.issubdtype(array.dtype, np.number):
        raise BatchFileError(path, f"must hold a numeric (N, {k}) array, got {array.dtype} "
                             f"{array.shape}")
    values = array.astype(float) * _scales(columns, [angle_unit] * k)
    return _mark_nonfinite(Rows(values), path, columns, strict)


def _read_csv(f: TextIO, path: str | Path, columns: Sequence[Column], strict: bool,
              progress: bool | None) -> Rows:
    header = f.readline()
    if not header.strip():
        raise BatchFileError(path, "empty file: expected a header line "
                             f"({','.join(c.header('rad') for c in columns)})")
    scales = _parse_header(path, header, columns)
    chunks: list[np.ndarray] = []
    bad: dict[int, str] = {}
    first_row = 1
    bar = _progress(path, progress)
    for lines in _chunks(f):
        values = _parse_chunk(lines, len(columns), first_row, bad)
        if strict and bad:
            row = min(bad)
            raise BatchFileError(path, bad[row], row)
        chunks.append(values)
        first_row += len(lines)
        bar.update(len(lines))
    bar.close()
    values = np.concatenate(chunks) if chunks else np.empty((0, len(columns)))
    values *= scales
    return _mark_nonfinite(Rows(values, bad), path, columns, strict)


def _parse_header(path: str | Path, header: str, columns: Sequence[Column]) -> np.ndarray:
    names = [h.strip() for h in header.strip().split(",")]
    expected = ",".join(c.header("rad") for c in columns)
    if len(names) != len(columns):
        raise BatchFileError(path, f"header has {len(names)} columns, expected {len(columns)}: "
                             f"{expected}", 0)
    units = []
    for name, column in zip(names, columns, strict=True):
        base, _, unit = name.rpartition("_")
        table = {"angle": _ANGLE_UNITS, "length": _LENGTH_UNITS}.get(column.kind)
        if table is None:
            if name != column.name:
                raise BatchFileError(path, f"column {name!r} should be {column.name!r}", 0)
            units.append("")
            continue
        if base != column.name or unit not in table:
            raise BatchFileError(path, f"column {name!r} should be {column.name}_<unit> with "
                                 f"unit {' or '.join(table)} (expected header: {expected})", 0)
        units.append(unit)
    return _scales(columns, units)


def _scales(columns: Sequence[Column], units: Sequence[str]) -> np.ndarray:
    scales = []
    for column, unit in zip(columns, units, strict=True):
        if column.kind == "angle":
            scales.append(_ANGLE_UNITS[unit])
        elif column.kind == "length":
            scales.append(_LENGTH_UNITS[unit or "mm"])
        else:
            scales.append(1.0)
    return np.array(scales)


def _chunks(f: TextIO) -> Iterator[list[str]]:
    while True:
        lines = list(islice(f, CHUNK_ROWS))
        if not lines:
            return
        yield lines


def _parse_chunk(lines: list[str], k: int, first_row: int, bad: dict[int, str]) -> np.ndarray:
    try:
        values = np.loadtxt(io.StringIO("".join(lines)), delimiter=",", ndmin=2,
                            dtype=float, comments=None)
        if values.shape == (len(lines), k):
            return values
    except ValueError:
        pass
    values = np.full((len(lines), k), np.nan)
    for i, line in enumerate(lines):
        fields = line.strip().split(",")
        row = first_row + i
        if fields == [""]:
            bad[row] = "empty row"
            continue
        if len(fields) != k:
            bad[row] = f"expected {k} numbers, got {len(fields)}"
            continue
        try:
            values[i] = [float(v) for v in fields]
        except ValueError:
            word = next(v for v in fields if not _is_float(v))
            bad[row] = f"{word.strip()!r} is not a number"
    return values


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _mark_nonfinite(rows: Rows, path: str | Path, columns: Sequence[Column], strict: bool
                    ) -> Rows:
    finite = np.isfinite(rows.values)
    for i in np.flatnonzero(~finite.all(axis=1)):
        row = int(i) + 1
        if row in rows.bad:
            continue
        j = int(np.flatnonzero(~finite[i])[0])
        reason = f"{columns[j].name} is not a finite number ({rows.values[i, j]})"
        if strict:
            raise BatchFileError(path, reason, row)
        rows.bad[row] = reason
    rows.values[[r - 1 for r in rows.bad]] = np.nan
    return rows


def write_rows(path: str | Path, headers: Sequence[str], values: np.ndarray,
               status: Sequence[str] | None = None, progress: bool | None = None) -> None:
    """Write a batch output file.

    Args:
        path: ``.csv`` (header line, shortest round-trip floats, an optional ``status``
            column) or ``.npy`` (the (N, k) array; bad rows are NaN).
        headers: Column names with units, e.g. ``T03_mm``.
        values: (N, k) values in the output units.
        status: Per-row text for the CSV ``status`` column (``ok`` or the reason).
        progress: Show a progress bar on stderr; None shows one when stderr is a terminal.

    Raises:
        BatchFileError: The file cannot be written.
    """
    kind = file_format(path)
    try:
        if kind == "npy":
            np.save(path, values, allow_pickle=False)
            return
        with open(path, "w", encoding="utf-8", newline="") as f:
            f.write(",".join([*headers, "status"] if status is not None else headers) + "\n")
            bar = _progress(path, progress, total=len(values))
            for start in range(0, len(values), CHUNK_ROWS):
                block = values[start:start + CHUNK_ROWS].tolist()
                tail = status[start:start + CHUNK_ROWS] if status is not None else None
                f.write(_format_block(block, tail))
                bar.update(len(block))
            bar.close()
    except OSError as e:
        raise BatchFileError(path, f"cannot write ({e.strerror or e})") from e


def _format_block(block: list[list[float]], status: Sequence[str] | None) -> str:
    out = []
    for i, row in enumerate(block):
        cells = ["" if v != v else repr(v) for v in row]  # v != v: NaN, written empty
        if status is not None:
            text = status[i].replace('"', "'")
            cells.append(f'"{text}"' if "," in text else text)
        out.append(",".join(cells))
    return "\n".join(out) + "\n" if out else ""


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(path: str | Path, enabled: bool | None, total: int | None = None) -> Any:
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit=" rows", desc=Path(path).name, file=sys.stderr,
                unit_scale=True, leave=False)
