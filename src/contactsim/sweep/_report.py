"""Tables of a sweep's result: statistics over seeds per (tyre, load, speed, road), as
rows (:func:`summary_rows`), CSV and markdown (:func:`write_summary`)."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ._case import STATUS

__all__ = ["seed_statistics", "summary_rows", "write_summary"]

#: columns of the summary table, with units
COLUMNS = (
    "tyre",
    "load_N",
    "speed_kmh",
    "road",
    "seeds_done",
    "failed",
    "mean_force_N",
    "force_std_N",
    "force_level_dB",
    "force_level_ci95_dB",
    "peak_force_N",
    "mean_contact_area_mm2",
)


def seed_statistics(
    values: np.ndarray, axis: int = -1
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over seeds, half-width of its 95 % confidence interval (Student t, NaN with
    fewer than 2 values) and the number of values, ignoring NaN (cases not done).

    Parameters
    ----------
    values : array
        Values with the seeds along ``axis``.
    axis : int
        The seed axis.

    Returns
    -------
    mean, half_width : arrays
        In the units of ``values``.
    count : int array
    """
    from scipy.stats import t as student_t

    v = np.asarray(values, float)
    n = np.sum(np.isfinite(v), axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.nansum(v, axis=axis) / n
        var = np.nansum((v - np.expand_dims(mean, axis)) ** 2, axis=axis) / (n - 1)
        half = student_t.ppf(0.975, np.maximum(n - 1, 1)) * np.sqrt(var / n)
    half = np.where(n >= 2, half, np.nan)
    return mean, half, n


def summary_rows(ds: Any) -> list[dict[str, Any]]:
    """One row per (tyre, load, speed, road): the seeds done, the failed cases and the
    mean over seeds of each summary metric (``force_level_ci95_dB``: half-width of the
    95 % confidence interval of the level over seeds)."""
    status = ds["status"].values
    rows = []
    has = "mean_force_N" in ds
    stats = {}
    if has:
        for name in ("mean_force_N", "force_std_N", "force_level_dB", "peak_force_N"):
            stats[name] = seed_statistics(ds[name].values)
        stats["mean_contact_area_mm2"] = seed_statistics(ds["mean_contact_area_mm2"].values)
    for it, tyre in enumerate(ds["tyre"].values):
        for il, load in enumerate(ds["load"].values):
            for iv, speed in enumerate(ds["speed"].values):
                for ir, road in enumerate(ds["road"].values):
                    idx = (it, il, iv, ir)
                    st = status[idx]
                    row: dict[str, Any] = {
                        "tyre": str(tyre),
                        "load_N": float(load),
                        "speed_kmh": float(speed),
                        "road": str(road),
                        "seeds_done": int(np.count_nonzero(st == STATUS["done"])),
                        "failed": int(np.count_nonzero(st == STATUS["failed"])),
                    }
                    if has:
                        for name in ("mean_force_N", "force_std_N", "peak_force_N"):
                            row[name] = float(stats[name][0][idx])
                        row["force_level_dB"] = float(stats["force_level_dB"][0][idx])
                        row["force_level_ci95_dB"] = float(stats["force_level_dB"][1][idx])
                        row["mean_contact_area_mm2"] = float(stats["mean_contact_area_mm2"][0][idx])
                    rows.append(row)
    return rows


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def write_summary(ds: Any, prefix: str | os.PathLike) -> tuple[Path, Path]:
    """Write the summary table as ``PREFIX-summary.csv`` and ``PREFIX-summary.md``.

    Returns the two paths.
    """
    rows = summary_rows(ds)
    cols = [c for c in COLUMNS if not rows or c in rows[0]]
    prefix = Path(prefix)
    csv_path = prefix.with_name(prefix.name + "-summary.csv")
    md_path = prefix.with_name(prefix.name + "-summary.md")
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") for c in cols})
    lines = [
        "| " + " | ".join(cols) + " |",
        "|" + "|".join("---" for _ in cols) + "|",
    ]
    lines += ["| " + " | ".join(_fmt(r.get(c, "")) for c in cols) + " |" for r in rows]
    md_path.write_text(
        "Sweep summary: mean over seeds per case (load NaN: the basis' own load or 2750 N; "
        "force_level_ci95_dB: half-width of the 95 % confidence interval over seeds).\n\n"
        + "\n".join(lines)
        + "\n",
        encoding="utf-8",
    )
    return csv_path, md_path
