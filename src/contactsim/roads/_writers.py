"""Writing a road to the package's ``.npz``/``.h5`` files (m) or text tables (mm).

Works on any :class:`~contactsim.roads._types.RoadLike` (a :class:`contactsim.roads.Road`),
so :meth:`Road.save` and :func:`contactsim.roads.save_road` share it and the readers stay
above the ``Road`` class.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ._types import RoadError, RoadLike

__all__ = ["save_road"]


def save_road(road: RoadLike, path: str | Path, *, compact: bool = False) -> Path:
    """Write a sampled road to ``.npz``, ``.h5``/``.hdf5`` (m) or ``.csv``/``.tsv`` (mm).

    Binary files: heights in m (``units='m'``), ``spacing``/``x0``/``y`` in m, ``name``,
    ``provenance``, ``periodic``, ``meta`` (JSON) and, if not 0, ``datum_m`` (m). Text
    files get a ``# datum keep (datum_m ...)`` line, so the readers keep the heights as
    written. ``compact=True`` stores heights as
    int16 micrometres (``z_um``; range +-32 mm, 1 um resolution), for the curated files.
    """
    if road.is_analytic:
        return road.save(path)
    path = Path(path)
    d: dict[str, Any] = {
        "spacing": road.spacing,
        "x0": road.x0,
        "units": "m",
        "name": road.name,
        "provenance": road.provenance,
        "periodic": road.periodic,
        "meta": json.dumps(road.meta, default=str),
    }
    datum_m = float(getattr(road, "datum_m", 0.0))
    if datum_m:  # only when a datum was removed: files of roads built in code stay as before
        d["datum_m"] = datum_m
    if compact:
        zu = np.round(road.z * 1e6)
        if np.max(np.abs(zu)) > 32767:
            raise RoadError("heights beyond +-32.7 mm cannot be stored compactly (int16 um)")
        d["z_um"] = zu.astype(np.int16)
    else:
        d["z"] = road.z
    if road.y is not None:
        d["y"] = road.y
    suf = path.suffix.lower()
    path.parent.mkdir(parents=True, exist_ok=True)
    if suf == ".npz":
        np.savez_compressed(path, **d)
    elif suf in (".h5", ".hdf5"):
        import h5py

        with h5py.File(path, "w") as f:
            g = f.create_group("road")
            for k, v in d.items():
                if isinstance(v, np.ndarray):
                    g.create_dataset(k, data=v, compression="gzip", compression_opts=6)
                else:
                    g.attrs[k] = v
    elif suf in (".csv", ".tsv", ".txt"):
        sep = "\t" if suf == ".tsv" else ","
        x = road.x * 1e3
        note = " ".join(f"{road.name}: {road.provenance}".splitlines())  # one comment line
        head = f"# {note}\n"
        head += "# periodic\n" if road.periodic else ""
        head += f"# datum keep (datum_m {datum_m:.17g} m)\n"
        if road.y is None:
            data = np.column_stack([x, road.z * 1e3])
            cols = ["x_mm", "z_mm"]
        else:
            xx, yy = np.meshgrid(x, road.y * 1e3)
            data = np.column_stack([xx.ravel(), yy.ravel(), road.z.ravel() * 1e3])
            cols = ["x_mm", "y_mm", "z_mm"]
        with open(path, "w") as fh:
            fh.write(head + sep.join(cols) + "\n")
            np.savetxt(fh, data, fmt="%.6f", delimiter=sep)
    else:
        raise RoadError(f"cannot save a road as {suf!r}: use .npz, .h5 or .csv/.tsv (mm)")
    return path
