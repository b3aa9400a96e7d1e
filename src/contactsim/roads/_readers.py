"""Readers of road files, and the cleaning every reader shares (writing: ``_writers``).

Text files (CSV/TSV/whitespace ``x, z`` or ``x, y, z``, ESRI ASCII grids, CAPTIF .dat) are
in millimetres unless told otherwise (``units=``); the package's own ``.npz``/``.h5`` files
are in metres and say so in a ``units`` attribute.

Datum rule (``datum=``): the contact engine places a loaded tyre at its static height over
road ``z = 0``, so a profile's mean height acts as a prescribed deflection. A measured text
profile's datum is arbitrary (the instrument's zero), so text readers default to
``datum="mean"``: the mean height of the cleaned profile (or map) is subtracted, recorded in
:attr:`Road.datum_m` and noted in ``provenance``. ``datum="keep"`` keeps the file's heights
and warns (:class:`RoadWarning`) when their mean lies further from 0 than
:data:`DATUM_WARN_STD` standard deviations (and 1 um). The package's own ``.npz``/``.h5``
files, and text files it wrote (a ``# datum keep`` comment line), hold heights already in
the road frame: they default to ``"keep"``, so a saved road reads back unchanged.

Every reader fails with one :class:`RoadError` naming the file and what was expected.
"""

from __future__ import annotations

import io
import json
import math
import re
import warnings
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .._io_errors import UNREADABLE_ERRORS as _UNREADABLE
from ._road import Road
from ._types import RoadError, RoadWarning

__all__ = [
    "read_road",
    "file_kind",
    "read_table",
    "read_asc",
    "read_captif",
    "read_captif_raw",
    "road_from_samples",
    "fill_gaps",
    "DEFAULT_MAX_GAP",
    "DEFAULT_MAX_ABS_HEIGHT",
    "PLATE_THRESHOLD",
    "apply_datum",
    "DATUMS",
    "DATUM_WARN_STD",
]

#: Longest run of drop-outs (NaN) a reader interpolates linearly, m. Longer gaps are refused.
DEFAULT_MAX_GAP = 10e-3
#: Heights beyond this (m, about the median) in a texture file look like a wrong unit.
DEFAULT_MAX_ABS_HEIGHT = 0.1
#: CAPTIF end plates read above this height, mm (captif-slp uses the same threshold).
PLATE_THRESHOLD = 30.0
#: Margin cut beyond each detected end-plate edge, mm.
PLATE_BUFFER = 2.0

#: Accepted ``datum=`` values: ``"mean"`` references the heights to their mean, ``"keep"``
#: keeps them as the file has them.
DATUMS = ("mean", "keep")
#: A kept datum further from 0 than this many standard deviations of the heights (and more
#: than :data:`_DATUM_WARN_FLOOR`) is announced by a :class:`RoadWarning`.
DATUM_WARN_STD = 3.0
_DATUM_WARN_FLOOR = 1e-6
#: Mean heights below this (m, the CSV writer's 1 nm resolution) are removed without a note.
_DATUM_NOTE_MIN = 1e-9

_UNIT = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6}
#: relative spread of the sample spacing above which resampling is announced by a warning
_UNEVEN_WARN = 0.05


def _unit_factor(units: str) -> float:
    try:
        return _UNIT[units]
    except KeyError:
        raise RoadError(f"units must be one of 'mm', 'm', 'um', got {units!r}") from None


_COMPRESSED = {".gz": "gzip", ".xz": "lzma", ".bz2": "bz2"}


def file_kind(path: str | Path) -> str:
    """The data suffix of a road file, ignoring a compression suffix (``a.dat.xz`` ->
    ``.dat``)."""
    sufs = [s.lower() for s in Path(path).suffixes]
    if sufs and sufs[-1] in _COMPRESSED:
        sufs = sufs[:-1]
    return sufs[-1] if sufs else ""


def _open_text(path: Path, encoding: str = "utf-8"):
    """Open a text file, transparently decompressing ``.gz``, ``.xz`` and ``.bz2``."""
    import importlib

    comp = path.suffix.lower()
    if comp in _COMPRESSED:
        mod = importlib.import_module(_COMPRESSED[comp])
        return mod.open(path, "rt", encoding=encoding, errors="replace")
    return open(path, encoding=encoding, errors="replace")


# --------------------------------------------------------------------------- cleaning
def fill_gaps(
    x: np.ndarray, z: np.ndarray, max_gap: float = DEFAULT_MAX_GAP, *, name: str = "road"
) -> np.ndarray:
    """Interpolate NaN drop-outs linearly where the gap is at most ``max_gap`` (m).

    The gap length is the distance between the valid samples either side. Leading and
    trailing NaNs must have been trimmed by the caller.

    Raises
    ------
    RoadError
        If a gap is longer than ``max_gap``, naming its position and length.
    """
    z = np.array(z, dtype=float)
    bad = np.isnan(z)
    if not bad.any():
        return z
    if bad[0] or bad[-1]:
        raise RoadError(f"road {name!r}: leading/trailing drop-outs must be trimmed first")
    edges = np.diff(bad.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1) + 1  # first valid after each run
    gap = x[ends] - x[starts - 1]
    worst = int(np.argmax(gap))
    if gap[worst] > max_gap * (1 + 1e-9):
        raise RoadError(
            f"road {name!r}: a drop-out gap of {gap[worst] * 1e3:.3g} mm at x = "
            f"{x[starts[worst]]:.4g} m is longer than the interpolation limit "
            f"max_gap = {max_gap * 1e3:.3g} mm ({starts.size} gap(s) in all); refusing to "
            f"invent that much road. Raise max_gap (CLI: --max-gap-mm) or crop the profile"
        )
    good = ~bad
    z[bad] = np.interp(x[bad], x[good], z[good])
    return z


def _check_units(z: np.ndarray, name: str, max_abs_height: float | None) -> None:
    finite = z[np.isfinite(z)]
    if finite.size == 0:
        raise RoadError(f"road {name!r}: no valid heights (all NaN)")
    dev = np.abs(finite - np.median(finite))
    if max_abs_height is not None and dev.max() > max_abs_height:
        raise RoadError(
            f"road {name!r}: heights reach {dev.max():.4g} m from the median, beyond "
            f"{max_abs_height:.3g} m: this looks like the wrong unit (text files are read "
            f"in mm: is it in um? pass units='um', CLI --units um), or end plates/outliers "
            f"left in. For a long unevenness profile raise max_abs_height (CLI "
            f"--max-height-mm)"
        )
    span = finite.max() - finite.min()
    if 0 < span < 1e-6:
        warnings.warn(
            f"road {name!r}: heights span only {span * 1e9:.3g} nm; if the file is in "
            f"metres, read it with units='m' (CLI --units m)",
            RoadWarning,
            stacklevel=3,
        )


def _check_datum(datum: str | None) -> str | None:
    if datum is None or datum in DATUMS:
        return datum
    raise RoadError(
        f"datum must be 'mean' (subtract the mean height) or 'keep' (the file's heights), "
        f"got {datum!r}"
    )


def apply_datum(road: Road, datum: str, *, source: str = "") -> Road:
    """Reference ``road``'s heights by the datum rule (in place; returns ``road``).

    Parameters
    ----------
    road : Road
        A sampled road just read from a file.
    datum : {"mean", "keep"}
        ``"mean"``: subtract the mean height (of the whole profile or map, m) from ``z``
        (and from ``raw``), add it to :attr:`Road.datum_m` and note it in ``provenance``
        (if at least 1 nm). ``"keep"``: leave the heights and warn with a
        :class:`RoadWarning` when their mean is further from 0 than
        :data:`DATUM_WARN_STD` standard deviations and 1 um.
    source : str
        Name of the file, for the warning.
    """
    datum = _check_datum(datum)
    m = float(np.mean(road.z))
    if datum == "mean":
        road.z = road.z - m
        if road.raw is not None:
            road.raw = (road.raw[0], road.raw[1] - m)
        road.datum_m = road.datum_m + m
        if abs(m) >= _DATUM_NOTE_MIN:
            note = (
                f"mean height {m * 1e3:+.6g} mm removed (datum='mean'; datum='keep' keeps "
                f"the file's heights)"
            )
            road.provenance = f"{road.provenance}; {note}" if road.provenance else note
        return road
    sd = float(np.std(road.z))
    if abs(m) > max(DATUM_WARN_STD * sd, _DATUM_WARN_FLOOR):
        what = f"{road.name!r}" + (f" ({source})" if source else "")
        spread = f"{abs(m) / sd:.3g} standard deviations" if sd > 0 else "a constant height"
        warnings.warn(
            f"road {what}: the heights are kept (datum='keep') and their mean is "
            f"{m * 1e3:+.4g} mm from z = 0 ({spread}); the contact engine places the loaded "
            f"tyre over z = 0, so this offset acts as a {abs(m) * 1e3:.4g} mm prescribed "
            f"{'deflection (more load)' if m > 0 else 'lift (less load)'}. Read it with "
            f"datum='mean' (spec option datum=mean, CLI --datum mean) to reference the "
            f"profile to its mean height",
            RoadWarning,
            stacklevel=3,
        )
    return road


def _looks_like_metres(path: Path, dx: float, span: float) -> None:
    """Refuse a text file read in the default mm whose numbers look like metres.

    ``dx`` (median sample spacing) and ``span`` (peak-to-valley of the heights) are in the
    file's numbers. Read as mm, a spacing under 1 um or a non-zero span under 10 um is no
    road texture, while in metres they are ordinary (0.5 mm spacing, 5 mm texture).
    """
    if 0 < dx < 1e-3 or 0 < span < 1e-2:
        raise RoadError(
            f"{path}: heights look like metres: read as mm (the default for text files) "
            f"the samples are {dx * 1e3:.3g} um apart and the heights span "
            f"{span * 1e3:.3g} um. Pass units='m' (spec option units=m, CLI --units m), "
            f"or a header such as 'x (m), z (m)'; units='mm' reads them as mm anyway"
        )


def road_from_samples(
    x: Any,
    z: Any,
    *,
    y: Any = None,
    spacing: float | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    max_abs_height: float | None = DEFAULT_MAX_ABS_HEIGHT,
    name: str = "road",
    provenance: str = "",
    periodic: bool = False,
    raw: tuple[np.ndarray, np.ndarray] | None = None,
    meta: dict | None = None,
) -> Road:
    """Clean samples into a :class:`Road`: sort, fill gaps, check units, resample.

    Parameters
    ----------
    x : (nx,) array_like
        Road coordinates of the samples, m (any order; duplicates are averaged).
    z : (nx,) or (ny, nx) array_like
        Heights, m, NaN at drop-outs.
    y : (ny,) array_like, optional
        Lateral positions of the rows of a 2D ``z``, m.
    spacing : float, optional
        Resample onto this uniform spacing, m. Default: keep the samples if uniform,
        else resample at the mean spacing (with a :class:`RoadWarning` if the spacing
        varies by more than 5 %; within that it is rounding of the printed distances).
    max_gap : float
        Longest drop-out run interpolated, m; longer ones raise :class:`RoadError`.
    max_abs_height : float or None
        Wrong-unit guard, m: heights further than this from the median raise.
    name, provenance, periodic, raw, meta
        Passed to :class:`Road`.

    Notes
    -----
    The heights are kept as given; the file readers then apply the datum rule
    (:func:`apply_datum`, module notes).
    """
    x = np.asarray(x, dtype=float).ravel()
    z = np.asarray(z, dtype=float)
    if z.shape[-1] != x.size:
        raise RoadError(f"road {name!r}: x has {x.size} samples but z has {z.shape[-1]}")
    if x.size < 2:
        raise RoadError(f"road {name!r}: need at least 2 samples, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise RoadError(f"road {name!r}: the distance column holds NaN/Inf")
    note = []
    if np.any(np.diff(x) < 0):
        order = np.argsort(x, kind="stable")
        n_bad = int(np.sum(np.diff(x) < 0))
        warnings.warn(
            f"road {name!r}: {n_bad} row(s) out of order along x; sorted by distance",
            RoadWarning,
            stacklevel=2,
        )
        x, z = x[order], z[..., order]
        note.append("rows sorted by distance")
    dup = np.diff(x) == 0
    if dup.any():
        ux, inv = np.unique(x, return_inverse=True)
        cnt = np.bincount(inv).astype(float)
        acc = np.zeros((ux.size, *z.shape[:-1]))
        np.add.at(acc, inv, np.moveaxis(z, -1, 0))  # NaN (a drop-out) in a pair stays NaN
        zz = np.moveaxis(acc / cnt.reshape((-1,) + (1,) * (z.ndim - 1)), 0, -1)
        warnings.warn(
            f"road {name!r}: {int(dup.sum())} duplicated distance(s); heights averaged",
            RoadWarning,
            stacklevel=2,
        )
        x, z = ux, zz
        note.append("duplicate distances averaged")
    _check_units(z, name, max_abs_height)
    # trim leading/trailing columns that are NaN anywhere, then fill interior gaps
    valid_col = np.all(np.isfinite(z), axis=0) if z.ndim == 2 else np.isfinite(z)
    if not valid_col.any():
        raise RoadError(f"road {name!r}: no column without drop-outs")
    i0 = int(np.argmax(valid_col))
    i1 = int(valid_col.size - np.argmax(valid_col[::-1]))
    if i0 > 0 or i1 < x.size:
        note.append(f"{i0 + x.size - i1} edge sample(s) with drop-outs trimmed")
        x, z = x[i0:i1], z[..., i0:i1]
    if z.ndim == 1:
        z = fill_gaps(x, z, max_gap, name=name)
    else:
        z = np.stack([fill_gaps(x, row, max_gap, name=name) for row in z])
    if x.size < 2:
        raise RoadError(
            f"road {name!r}: only {x.size} distinct distance(s) with valid heights; need at "
            f"least 2 samples"
        )
    dx = np.diff(x)
    med = float(np.median(dx))
    if med <= 0:
        raise RoadError(f"road {name!r}: distances do not increase")
    spread = float(np.max(np.abs(dx - med)) / med)
    if spacing is None and spread <= 1e-4:  # uniform up to the printed digits
        step = float((x[-1] - x[0]) / (x.size - 1))
        return Road(
            z, step, x0=float(x[0]), y=y, name=name, provenance=_prov(provenance, note),
            periodic=periodic, raw=raw, meta=meta,
        )  # fmt: skip
    mean_dx = float((x[-1] - x[0]) / (x.size - 1))
    step = mean_dx if spacing is None else float(spacing)
    if not (math.isfinite(step) and step > 0):
        raise RoadError(f"spacing must be a positive length in m, got {spacing}")
    n = int(math.floor((x[-1] - x[0]) / step * (1 + 1e-12))) + 1
    xs = x[0] + step * np.arange(n)
    if spacing is None and spread > _UNEVEN_WARN:
        warnings.warn(
            f"road {name!r}: uneven spacing ({dx.min() * 1e3:.4g} .. {dx.max() * 1e3:.4g} "
            f"mm); resampled linearly to a uniform {step * 1e3:.4g} mm",
            RoadWarning,
            stacklevel=2,
        )
    note.append(f"resampled linearly to {step * 1e3:.4g} mm")
    if z.ndim == 1:
        zs = np.interp(xs, x, z)
    else:
        zs = np.stack([np.interp(xs, x, row) for row in z])
    return Road(
        zs, step, x0=float(x[0]), y=y, name=name, provenance=_prov(provenance, note),
        periodic=periodic, raw=raw, meta=meta,
    )  # fmt: skip


def _prov(provenance: str, note: list[str]) -> str:
    if not note:
        return provenance
    return f"{provenance} [{'; '.join(note)}]" if provenance else "; ".join(note)


# --------------------------------------------------------------------------- text tables
_SPLIT = re.compile(r"[,\t; ]+")


def _header_units(tokens: list[str]) -> str | None:
    text = " ".join(tokens).lower()
    for unit, pat in (
        ("um", r"(\(|\[|_)(um|µm)\b"),
        ("mm", r"(\(|\[|_)mm\b"),
        ("m", r"(\(|\[|_)m\b"),
    ):
        if re.search(pat, text):
            return unit
    return None


_DATUM_LINE = re.compile(
    r"^[ \t]*#[ \t]*datum[ \t]+(mean|keep)\b(?:.*?\bdatum_m[ \t]+([-+0-9.eE]+))?",
    re.IGNORECASE | re.MULTILINE,
)
_PERIODIC_LINE = re.compile(r"^[ \t\r\f\v]*# periodic[ \t\r\f\v]*$", re.IGNORECASE | re.MULTILINE)


def _table_rows_slow(path: Path, text: str) -> tuple[list[str] | None, np.ndarray]:
    """Line-by-line parse with exact messages (the fallback of :func:`_table_rows`)."""
    header: list[str] | None = None
    rows: list[list[float]] = []
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        tok = [t for t in _SPLIT.split(s)] if "," not in s else [t.strip() for t in s.split(",")]
        try:
            vals = [float(t) if t.strip() else math.nan for t in tok]
        except ValueError:
            if not rows and header is None:
                header = tok
                continue
            raise RoadError(
                f"{path}: line {lineno} is not numeric: {line.strip()[:60]!r}; expected "
                f"x, z (or x, y, z) numbers in mm"
            ) from None
        rows.append(vals)
    if not rows:
        raise RoadError(
            f"{path}: no numeric rows found; expected x, z (profile) or x, y, z (map) rows "
            f"in mm, '#' comments and an optional header line"
        )
    ncol = {len(r) for r in rows}
    if len(ncol) != 1:
        raise RoadError(f"{path}: rows have different numbers of columns {sorted(ncol)}")
    return header, np.asarray(rows, dtype=float)


def _table_rows(path: Path, text: str) -> tuple[list[str] | None, np.ndarray]:
    """Header tokens (or None) and the (rows, columns) numbers of a text table.

    The common case (one delimiter throughout, no empty fields) is parsed by
    ``np.loadtxt`` in C; anything it refuses goes through the line-by-line parser, which
    gives the same numbers and the exact message (line number, column counts).
    """
    header: list[str] | None = None
    start = 0
    first = None
    for m in re.finditer(r"[^\n]*(?:\n|$)", text):
        line = m.group(0)
        if not line:
            break
        s = line.split("#", 1)[0].strip()
        if s:
            tok = (
                [t for t in _SPLIT.split(s)] if "," not in s else [t.strip() for t in s.split(",")]
            )
            try:
                [float(t) for t in tok]
            except ValueError:
                if header is not None:
                    return _table_rows_slow(path, text)  # two non-numeric lines: exact message
                header = tok
                start = m.end()
                continue
            first = s
            break
    if first is None:
        return _table_rows_slow(path, text)
    delim = "," if "," in first else (None if ";" not in first else ";")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # e.g. "input contained no data": take the slow path
            data = np.loadtxt(
                io.StringIO(text[start:]), delimiter=delim, comments="#", ndmin=2, dtype=float
            )
    except (ValueError, UserWarning):
        return _table_rows_slow(path, text)
    return header, data


def read_table(
    path: str | Path,
    *,
    units: str | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    max_abs_height: float | None = DEFAULT_MAX_ABS_HEIGHT,
    name: str | None = None,
    datum: str | None = None,
) -> Road:
    """Read a CSV/TSV/whitespace table of ``x, z`` (profile) or ``x, y, z`` (map) rows.

    Parameters
    ----------
    path : path
        Text file; ``#`` starts a comment; a non-numeric first line is a header; empty
        fields and ``nan`` are drop-outs. A ``# periodic`` line declares the profile
        periodic; a ``# datum keep`` line (written by :func:`save_road`) makes ``keep``
        the default datum.
    units : {"mm", "m", "um"}, optional
        Unit of every column. Default: from a header such as ``x_mm,z_mm`` or
        ``x (m), z (m)``, else mm; a file read in that default mm whose numbers look like
        metres (spacing under 1 um, or heights spanning under 10 um) is refused with a
        :class:`RoadError` that says to pass ``units='m'``.
    max_gap, max_abs_height
        See :func:`road_from_samples` (m).
    name : str, optional
        Road name; default the file stem.
    datum : {"mean", "keep"}, optional
        Height reference (module notes): ``"mean"`` (the default) subtracts the mean
        height and records it in :attr:`Road.datum_m`; ``"keep"`` keeps the file's
        heights (warning if their mean is far from 0).
    """
    path = Path(path)
    name = name or path.stem
    datum = _check_datum(datum)
    with _open_text(path, "utf-8-sig") as fh:
        text = fh.read()
    periodic = _PERIODIC_LINE.search(text) is not None
    mark = _DATUM_LINE.search(text)
    if datum is None:
        datum = mark.group(1).lower() if mark else "mean"
    datum0 = float(mark.group(2)) if mark and mark.group(2) else 0.0
    header, data = _table_rows(path, text)
    nc = data.shape[1]
    if nc not in (2, 3):
        raise RoadError(
            f"{path}: expected 2 columns (x, z) or 3 (x, y, z) in mm, got {nc}; for CAPTIF "
            f"profilometer files use the .dat reader"
        )
    hinted = _header_units(header) if header else None
    if units is None and hinted is None:
        xc = data[:, 0][np.isfinite(data[:, 0])]
        if nc == 3:  # a map's rows come in any order: its distinct x positions
            xc = np.unique(xc)
        steps = np.abs(np.diff(xc))
        steps = steps[steps > 0]
        zf = data[:, -1][np.isfinite(data[:, -1])]
        dx = float(np.median(steps)) if steps.size else 0.0
        _looks_like_metres(path, dx, float(np.ptp(zf)) if zf.size else 0.0)
    if units is None:
        units = hinted or "mm"
    f = _unit_factor(units)
    data = data * f
    prov = f"read from {path.name} ({units})"
    if nc == 2:
        road = road_from_samples(
            data[:, 0], data[:, 1], max_gap=max_gap, max_abs_height=max_abs_height,
            name=name, provenance=prov, periodic=periodic,
        )  # fmt: skip
    else:
        x, y, z = data.T
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise RoadError(f"{path}: x or y column holds NaN")
        ux, ix = np.unique(x, return_inverse=True)
        uy, iy = np.unique(y, return_inverse=True)
        if ux.size * uy.size != x.size:
            raise RoadError(
                f"{path}: (x, y, z) rows do not form a full grid: {ux.size} x positions "
                f"times {uy.size} y positions != {x.size} rows; give every (x, y) once (NaN "
                f"for gaps)"
            )
        grid = np.full((uy.size, ux.size), np.nan)
        grid[iy, ix] = z
        if np.any(np.isnan(grid)) and np.count_nonzero(~np.isnan(z)) == z.size:
            raise RoadError(f"{path}: duplicated (x, y) pairs in the grid")
        road = _grid_road(ux, uy, grid, name, prov, max_gap, max_abs_height, periodic)
    road.datum_m = datum0
    return apply_datum(road, datum, source=path.name)


def _grid_road(x, y, grid, name, prov, max_gap, max_abs_height, periodic=False) -> Road:
    dy = np.diff(y)
    if dy.size == 0:
        raise RoadError(f"road {name!r}: a map needs at least 2 lateral rows")
    if np.max(np.abs(dy - np.median(dy))) > 1e-6 * np.median(dy):
        ys = y[0] + np.median(dy) * np.arange(int(round((y[-1] - y[0]) / np.median(dy))) + 1)
        warnings.warn(
            f"road {name!r}: uneven lateral spacing; rows resampled linearly to "
            f"{np.median(dy) * 1e3:.4g} mm",
            RoadWarning,
            stacklevel=3,
        )
        cols = []
        for j in range(grid.shape[1]):
            col = grid[:, j]
            ok = np.isfinite(col)
            cols.append(
                np.interp(ys, y[ok], col[ok]) if ok.sum() >= 2 else np.full(ys.size, np.nan)
            )
        grid, y = np.stack(cols, axis=1), ys
    return road_from_samples(
        x, grid, y=y, max_gap=max_gap, max_abs_height=max_abs_height, name=name,
        provenance=prov, periodic=periodic,
    )  # fmt: skip


# --------------------------------------------------------------------------- ESRI ASCII
def read_asc(
    path: str | Path,
    *,
    units: str | None = None,
    max_gap: float = DEFAULT_MAX_GAP,
    max_abs_height: float | None = DEFAULT_MAX_ABS_HEIGHT,
    name: str | None = None,
    datum: str = "mean",
) -> Road:
    """Read an ESRI ASCII grid (``.asc``) as a 2D map: columns along ``xi``, rows lateral.

    Header keys ``ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize``
    (or ``dx``/``dy``) and optional ``NODATA_value`` (drop-outs). The first data row is the
    largest ``y``. ``units`` (default mm) applies to the coordinates and heights; in that
    default a grid whose numbers look like metres is refused (as :func:`read_table`).
    ``datum``: ``"mean"`` (default) subtracts the map's mean height (recorded in
    :attr:`Road.datum_m`), ``"keep"`` keeps the file's heights (module notes).
    """
    path = Path(path)
    name = name or path.stem
    _check_datum(datum)
    f = _unit_factor(units or "mm")
    head: dict[str, float] = {}
    with _open_text(path) as fh:
        lines = fh.read().splitlines()
    i = 0
    while i < len(lines):
        tok = lines[i].split()
        if len(tok) == 2 and re.match(r"^[a-zA-Z_]+$", tok[0]):
            try:
                head[tok[0].lower()] = float(tok[1])
            except ValueError:
                raise RoadError(f"{path}: bad header line {lines[i]!r}") from None
            i += 1
        else:
            break
    for key in ("ncols", "nrows"):
        if key not in head:
            raise RoadError(
                f"{path}: ESRI ASCII header lacks {key!r}; expected 'ncols N', 'nrows N', "
                f"'cellsize D' lines, then the grid"
            )
    nx, ny = int(head["ncols"]), int(head["nrows"])
    if nx < 1 or ny < 1:
        raise RoadError(f"{path}: ncols and nrows must be positive, got {nx} and {ny}")
    dx = head.get("cellsize", head.get("dx"))
    dyy = head.get("cellsize", head.get("dy"))
    if dx is None or dyy is None or not (0 < dx < math.inf and 0 < dyy < math.inf):
        raise RoadError(f"{path}: header needs a positive cellsize (or dx and dy)")
    try:
        vals = np.array(" ".join(lines[i:]).split(), dtype=float)
    except ValueError as exc:
        raise RoadError(f"{path}: non-numeric grid data ({exc})") from None
    if vals.size != nx * ny:
        raise RoadError(f"{path}: header says {ny} x {nx} = {nx * ny} values, found {vals.size}")
    grid = vals.reshape(ny, nx)[::-1].copy()  # first row is the top (largest y)
    nodata = head.get("nodata_value")
    if nodata is not None:
        grid[grid == nodata] = np.nan
    if units is None:
        zf = grid[np.isfinite(grid)]
        _looks_like_metres(path, float(dx), float(np.ptp(zf)) if zf.size else 0.0)
        units = "mm"
    xc = head.get("xllcenter", head.get("xllcorner", 0.0) + 0.5 * dx)
    yc = head.get("yllcenter", head.get("yllcorner", 0.0) + 0.5 * dyy)
    x = (xc + dx * np.arange(nx)) * f
    y = (yc + dyy * np.arange(ny)) * f
    road = _grid_road(
        x, y, grid * f, name, f"read from {path.name} (ESRI ASCII grid, {units})", max_gap,
        max_abs_height,
    )  # fmt: skip
    return apply_datum(road, datum, source=path.name)


# --------------------------------------------------------------------------- CAPTIF .dat
def read_captif_raw(path: str | Path) -> tuple[dict, np.ndarray, np.ndarray]:
    """Parse a CAPTIF stationary-laser-profilometer file, without cleaning.

    Returns
    -------
    meta : dict
        Header fields (``Road Name``, ``Ref Station``, ...).
    x, z : numpy.ndarray
        Distance and height, mm, sorted by distance; NaN at drop-outs. The column headed
        ``Depth (mm)`` is a height, positive up (CONVENTIONS section 6).
    """
    path = Path(path)
    meta: dict[str, str] = {}
    with _open_text(path) as fh:
        text = fh.read()
    head, sep, body = text.partition("*****DATA*****")
    if not sep:
        raise RoadError(
            f"{path}: no '*****DATA*****' line: not a CAPTIF profilometer file (for x, z "
            f"tables use .csv/.tsv/.txt)"
        )
    for line in head.splitlines():
        parts = [p.strip() for p in line.split("\t") if p.strip()]
        if len(parts) >= 2:
            meta[parts[0]] = parts[1]
    lines = body.splitlines()
    rows = []
    for line in lines:
        parts = line.replace(",", "\t").split()
        if len(parts) < 3:
            continue
        try:
            rows.append((float(parts[1]), float(parts[2])))
        except ValueError:
            if rows:
                raise RoadError(f"{path}: unreadable data row {line.strip()[:60]!r}") from None
            continue  # the column header line
    if len(rows) < 10:
        raise RoadError(
            f"{path}: only {len(rows)} data rows; expected a CAPTIF profilometer trace "
            f"(point, distance mm, height mm per row after '*****DATA*****')"
        )
    data = np.asarray(rows)
    order = np.argsort(data[:, 0], kind="stable")
    meta["rows_out_of_order"] = str(int(np.sum(np.diff(data[:, 0]) < 0)))
    return meta, data[order, 0], data[order, 1]


def _find_plates(z_mm: np.ndarray) -> tuple[int | None, int | None]:
    """Index ranges of the end plates: (last plate edge in the first half, first in the
    second half) after forward-filling drop-outs, or None where no plate is found."""
    zz = z_mm.copy()
    idx = np.where(np.isnan(zz), 0, np.arange(zz.size))
    np.maximum.accumulate(idx, out=idx)
    zz = zz[idx]
    plate = np.nan_to_num(zz, nan=-np.inf) > PLATE_THRESHOLD
    change = np.flatnonzero(plate[1:] != plate[:-1]) + 1
    mid = int(math.ceil(zz.size / 2))
    first = change[change < mid]
    second = change[change >= mid]
    return (int(first[-1]) if first.size else None, int(second[0]) if second.size else None)


def captif_trim(x_mm: np.ndarray, z_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
    """Cut the end plates (with a 2 mm margin) and shift the start to 0 (mm in, mm out)."""
    i0, i1 = _find_plates(z_mm)
    start = x_mm[i0] + PLATE_BUFFER if i0 is not None else None
    end = x_mm[i1] - PLATE_BUFFER if i1 is not None else None
    keep = np.ones(x_mm.size, bool)
    if end is not None:
        keep &= x_mm < end
    if start is not None:
        keep &= x_mm >= start
    x, z = x_mm[keep], z_mm[keep]
    if start is not None:
        x = x - start
    info = {"plate_start_mm": start, "plate_end_mm": end}
    if x.size < 100:
        raise RoadError("CAPTIF trace: almost nothing left between the end plates")
    return x, z, info


def read_captif(
    path: str | Path,
    *,
    spacing: float | None = 0.5e-3,
    spike_alpha: float | None = 6.0,
    max_gap: float = DEFAULT_MAX_GAP,
    name: str | None = None,
    datum: str = "mean",
) -> Road:
    """Read and clean a CAPTIF profilometer ``.dat`` file into a 1D :class:`Road`.

    Cleaning, in the order of ISO 13473-1 as captif-slp implements it: sort rows by
    distance; cut the end plates (heights > 30 mm, 2 mm margin) and start at 0; fill
    drop-outs linearly (gaps up to ``max_gap``; edges held); resample by averaging into
    ``spacing`` bins; remove spikes (``|dz| >= spike_alpha * spacing``) by interpolation.

    Parameters
    ----------
    path : path
        The ``.dat`` file (heights in mm, positive up).
    spacing : float or None
        Resampling spacing, m (0.5 mm as ISO 13473-1); None keeps the native ~0.0375 mm
        (then no spike removal).
    spike_alpha : float or None
        Spike threshold slope (ISO 13473-1: 3; captif-slp's batch mode: 6, the default
        here because chip edges exceed slope 3); None disables spike removal.
    max_gap : float
        Longest drop-out run interpolated, m.
    name : str, optional
        Road name; default the file stem.
    datum : {"mean", "keep"}
        ``"mean"`` (default) subtracts the mean height of the cleaned trace (recorded in
        :attr:`Road.datum_m`; ``raw`` is shifted with it), ``"keep"`` keeps the
        profilometer's zero (module notes).

    Notes
    -----
    The as-measured trace (plates cut, m, NaN at drop-outs) is kept in ``road.raw`` so
    :func:`contactsim.roads.mpd` can apply the ISO validity rules to it.
    """
    from ._mpd import bin_resample, remove_spikes

    path = Path(path)
    name = name or path.stem
    _check_datum(datum)
    meta, x_mm, z_mm = read_captif_raw(path)
    x_mm, z_mm, pinfo = captif_trim(x_mm, z_mm)
    name = name.removesuffix(".dat")
    x, z = x_mm * 1e-3, z_mm * 1e-3
    raw = (x.copy(), z.copy())
    ok = np.isfinite(z)
    if not ok.any():
        raise RoadError(f"{path}: no valid heights between the end plates")
    # edge drop-outs are held at the nearest valid value (ISO 13473-1 start/end correction)
    z = z.copy()
    first, last = int(np.argmax(ok)), int(ok.size - np.argmax(ok[::-1]) - 1)
    z[:first] = z[first]
    z[last + 1 :] = z[last]
    z = fill_gaps(x, z, max_gap, name=name)
    note = [f"{path.name}: CAPTIF SLP, end plates cut at {pinfo['plate_start_mm']} / "
            f"{pinfo['plate_end_mm']} mm, drop-outs interpolated"]  # fmt: skip
    if spacing is not None:
        x, z = bin_resample(x, z, spacing)
        note.append(f"bin-averaged to {spacing * 1e3:.4g} mm")
        if spike_alpha is not None:
            z, nspk = remove_spikes(z, spacing, spike_alpha)
            note.append(f"{nspk} spike point(s) removed (alpha {spike_alpha:g})")
    meta = {**meta, **{k: v for k, v in pinfo.items() if v is not None}}
    road = road_from_samples(
        x, z, max_gap=max_gap, name=name, provenance="; ".join(note), raw=raw, meta=meta
    )
    return apply_datum(road, datum, source=path.name)


# --------------------------------------------------------------------------- npz / h5
_PACKAGE_FILE = (
    "a road written by contactsim (Road.save, contactsim road make): a 'z' array (heights, "
    "m) with 'spacing' (m) or an 'x' array"
)
#: What each kind of road file should hold, for the messages of :func:`read_road`.
_EXPECTED = {
    ".csv": "x, z (profile) or x, y, z (map) rows in mm",
    ".tsv": "x, z (profile) or x, y, z (map) rows in mm",
    ".txt": "x, z (profile) or x, y, z (map) rows in mm, or a CAPTIF trace",
    ".asc": "an ESRI ASCII grid (ncols, nrows, cellsize header, then heights in mm)",
    ".dat": "a CAPTIF profilometer file ('*****DATA*****', then distance and height in mm)",
    ".npz": _PACKAGE_FILE,
    ".h5": _PACKAGE_FILE,
    ".hdf5": _PACKAGE_FILE,
}


def _scalar(d: dict, key: str, path: Path, default: Any = None) -> Any:
    v = d.get(key, default)
    if isinstance(v, np.ndarray):
        if v.size != 1:
            raise RoadError(f"{path}: {key!r} must be one value, got an array of shape {v.shape}")
        v = v.reshape(()).item()
    return v.decode(errors="replace") if isinstance(v, bytes) else v


def _number(d: dict, key: str, path: Path, default: float | None = None) -> float:
    v = _scalar(d, key, path, default)
    try:
        return float(v)
    except (TypeError, ValueError):
        raise RoadError(f"{path}: {key!r} must be a number (m), got {v!r:.40}") from None


def _array(d: dict, key: str, path: Path) -> np.ndarray:
    try:
        return np.asarray(d[key], dtype=float)
    except (TypeError, ValueError):
        raise RoadError(f"{path}: {key!r} must be a numeric array, got {d[key]!r:.40}") from None


def _from_arrays(d: dict, name: str, path: Path, datum: str | None) -> Road:
    units = str(_scalar(d, "units", path, "m"))
    f = _unit_factor(units)
    prov = str(_scalar(d, "provenance", path, f"read from {path.name}"))
    nm = str(_scalar(d, "name", path, name))
    periodic = bool(_scalar(d, "periodic", path, False))
    meta = {}
    if "meta" in d:
        try:
            meta = json.loads(str(_scalar(d, "meta", path)))
        except ValueError:
            meta = {}
        if not isinstance(meta, dict):
            meta = {}
    if "z" not in d:
        raise RoadError(
            f"{path}: no 'z' array (heights); found {sorted(d)}; expected {_PACKAGE_FILE}"
        )
    z = _array(d, "z", path) * f
    y = _array(d, "y", path) * f if "y" in d else None
    if "spacing" in d:
        road = Road(
            z, _number(d, "spacing", path) * f, x0=_number(d, "x0", path, 0.0) * f, y=y,
            name=nm, provenance=prov, periodic=periodic, meta=meta,
        )  # fmt: skip
    elif "x" in d:
        road = road_from_samples(
            _array(d, "x", path) * f, z, y=y, name=nm, provenance=prov, periodic=periodic,
            meta=meta,
        )  # fmt: skip
    else:
        raise RoadError(f"{path}: needs 'spacing' (m) or an 'x' array next to 'z'")
    road.datum_m = _number(d, "datum_m", path, 0.0) * f
    return apply_datum(road, datum or "keep", source=path.name)


def _read_npz(path: Path, name: str, datum: str | None = None) -> Road:
    if not zipfile.is_zipfile(path):
        raise RoadError(
            f"{path}: not an .npz archive (no zip directory: truncated or another format?); "
            f"expected {_PACKAGE_FILE}"
        )
    try:
        with np.load(path, allow_pickle=False) as f:
            d = {}
            for k in f.files:
                a = f[k]  # each access decompresses the member again: read it once
                d[k] = a if a.ndim else a[()]
    except ValueError as exc:
        if "pickle" not in str(exc):
            raise
        # numpy took the file or a member for a pickle: never load one, never advise it
        raise RoadError(
            f"{path}: not a plain .npz of numpy arrays (corrupted, or pickled objects, which "
            f"contactsim never loads); expected {_PACKAGE_FILE}"
        ) from None
    if "z_um" in d:  # compact int16 micrometre storage of the curated maps
        d["z"] = _array(d, "z_um", path) * 1e-6
        del d["z_um"]
    return _from_arrays(d, name, path, datum)


def _read_h5(path: Path, name: str, datum: str | None = None) -> Road:
    import h5py

    if not h5py.is_hdf5(path):
        raise RoadError(f"{path}: not an HDF5 file (no HDF5 signature); expected {_PACKAGE_FILE}")
    with h5py.File(path, "r") as f:
        grp = f["road"] if "road" in f else f
        if not isinstance(grp, h5py.Group):
            raise RoadError(f"{path}: 'road' is not a group; expected {_PACKAGE_FILE}")
        d: dict[str, Any] = {k: grp[k][()] for k in grp.keys() if isinstance(grp[k], h5py.Dataset)}
        for k, v in grp.attrs.items():
            d[k] = v.decode(errors="replace") if isinstance(v, bytes) else v
    if "z_um" in d:
        d["z"] = _array(d, "z_um", path) * 1e-6
        del d["z_um"]
    return _from_arrays(d, name, path, datum)


# --------------------------------------------------------------------------- dispatch


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def read_road(path: str | Path, *, datum: str | None = None, **kw: Any) -> Road:
    """Read a road file, choosing the reader by extension (see :data:`SPEC_HELP`).

    ``.csv/.tsv/.txt`` -> :func:`read_table` (a ``.txt`` holding ``*****DATA*****`` is
    read as CAPTIF), ``.asc`` -> :func:`read_asc`, ``.dat`` -> :func:`read_captif`,
    ``.npz``/``.h5``/``.hdf5`` -> the package's own format. Text files may be compressed
    (``.gz``, ``.xz``, ``.bz2``). Keyword arguments go to the reader.

    Parameters
    ----------
    path : path
        The road file.
    datum : {"mean", "keep"}, optional
        Height reference (module notes). Default: ``"mean"`` for measured text files
        (CSV/TSV/TXT, .asc, CAPTIF; unless the file says ``# datum keep``), ``"keep"`` for
        the package's ``.npz``/``.h5``.
    **kw
        Reader options (``units``, ``max_gap``, ``max_abs_height``, ``name``; CAPTIF
        files take ``spacing``, ``spike_alpha``, ``max_gap``, ``name``). The package's
        binary files carry their unit: ``units`` is refused for them.

    Raises
    ------
    RoadError
        One line naming the file and what was expected, for a missing, empty, truncated,
        garbage or inconsistent file.
    """
    path = Path(path)
    if not path.is_file():
        raise RoadError(f"road file not found: {path}")
    datum = _check_datum(datum)
    suf = file_kind(path)
    if suf not in _EXPECTED:
        raise RoadError(
            f"unknown road file type {suf!r} ({path}); use .csv/.tsv/.txt (x,z or x,y,z in "
            f"mm), .asc, .npz, .h5 or a CAPTIF .dat"
        )
    expect = _EXPECTED[suf]
    unknown = sorted(set(kw) - {"units", "max_gap", "max_abs_height", "name", "spacing",
                                "spike_alpha"})  # fmt: skip
    if unknown:
        raise TypeError(f"read_road() got unexpected keyword argument(s) {unknown}")
    text_kw = {k: v for k, v in kw.items() if k in ("units", "max_gap", "max_abs_height", "name")}
    if path.stat().st_size == 0:
        raise RoadError(f"{path}: the file is empty; expected {expect}")
    captif_kw = {k: v for k, v in kw.items() if k in ("spacing", "spike_alpha", "max_gap", "name")}
    if datum is not None:
        captif_kw["datum"] = datum
    try:
        if suf == ".dat":
            return read_captif(path, **captif_kw)
        if suf in (".csv", ".tsv", ".txt"):
            with _open_text(path) as fh:
                head = fh.read(4096)
            if "*****DATA*****" in head:
                return read_captif(path, **captif_kw)
            return read_table(path, datum=datum, **text_kw)
        if suf == ".asc":
            return read_asc(path, datum=datum or "mean", **text_kw)
        if kw.get("units") not in (None, "m"):
            raise RoadError(
                f"{path}: a {suf} road file carries its unit (m); units={kw['units']!r} "
                f"applies to text files only"
            )
        if suf == ".npz":
            return _read_npz(path, kw.get("name") or path.stem, datum)
        return _read_h5(path, kw.get("name") or path.stem, datum)
    except RoadError as exc:
        msg = _one_line(exc)
        if str(path) not in msg:
            msg = f"{path}: {msg}"
        raise RoadError(msg) from None
    except _UNREADABLE as exc:
        raise RoadError(
            f"cannot read road file {path}: {_one_line(exc) or type(exc).__name__}; expected "
            f"{expect}"
        ) from None
