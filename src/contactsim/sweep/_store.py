"""The sweep's result store: one zarr group written by xarray with a slot for every case.

The store is created whole before any case runs (every variable, every slot, fill values);
each finished case writes its own slots and then its ``done`` flag, so a store interrupted
at any point holds complete cases and pending ones, and a rerun of the same spec computes
only the cases not done. Chunks hold one case each along the case dimensions.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._version import __version__
from ._case import STATUS, CaseOutcome
from ._spec import AXES, SweepSpec

__all__ = ["CASE_DIMS", "METRICS", "TIMING_VARIABLES", "SweepStore", "template"]

#: dimensions of every per-case variable, in order
CASE_DIMS = tuple(AXES.values())
#: summary metrics kept with ``keep = ["summary"]``: name -> (long name, units)
METRICS = {
    "mean_force_N": ("mean total contact force", "N"),
    "force_std_N": ("standard deviation of the total contact force", "N"),
    "peak_force_N": ("peak total contact force", "N"),
    "min_force_N": ("minimum total contact force", "N"),
    "mean_contact_area_mm2": ("mean contact area", "mm^2"),
    "force_level_dB": ("level of the fluctuating total force", "dB re 1 N"),
}
#: variables holding wall times: they differ between any two runs of the same case
TIMING_VARIABLES = ("runtime_s",)


def _strings(values) -> np.ndarray:
    return np.array(list(values), dtype=object)


def template(spec: SweepSpec, bands: np.ndarray) -> Any:
    """The empty result :class:`xarray.Dataset` of ``spec``: every case pending."""
    import xarray as xr

    shape = spec.shape
    coords: dict[str, Any] = {
        "tyre": ("tyre", _strings(spec.tyre), {"long_name": "tyre spec"}),
        "load": (
            "load",
            np.array([np.nan if v is None else v for v in spec.load_n], float),
            {"long_name": "static load (NaN: the basis' own or 2750 N)", "units": "N"},
        ),
        "speed": (
            "speed",
            np.array(spec.speed_kmh, float),
            {"long_name": "speed", "units": "km/h"},
        ),
        "road": ("road", _strings(spec.road), {"long_name": "road spec"}),
        "seed": (
            "seed",
            np.array([-1 if s is None else s for s in spec.seed], np.int64),
            {"long_name": "road seed (-1: as the road spec says)"},
        ),
    }
    meanings = " ".join(STATUS)
    data: dict[str, Any] = {
        "status": (
            CASE_DIMS,
            np.zeros(shape, np.int8),
            {"flag_values": list(STATUS.values()), "flag_meanings": meanings},
        ),
        "done": (
            CASE_DIMS,
            np.zeros(shape, bool),
            {"long_name": "case finished (done/failed/skipped)"},
        ),
        "error": (
            CASE_DIMS,
            np.full(shape, "", dtype=object),
            {"long_name": "error of a failed case"},
        ),
        "run_params": (
            CASE_DIMS,
            np.full(shape, "", dtype=object),
            {"long_name": "RunParams of the case (JSON, units in the keys)"},
        ),
        "runtime_s": (
            CASE_DIMS,
            np.full(shape, np.nan),
            {"long_name": "wall time of the case (shared preparation not counted)", "units": "s"},
        ),
    }
    if "summary" in spec.keep:
        for name, (long, units) in METRICS.items():
            data[name] = (CASE_DIMS, np.full(shape, np.nan), {"long_name": long, "units": units})
    if "spectra" in spec.keep:
        coords["band"] = ("band", bands, {"long_name": "1/3-octave band centre", "units": "Hz"})
        sh = (*shape, bands.size)
        data["band_force_rms_N"] = (
            (*CASE_DIMS, "band"),
            np.full(sh, np.nan),
            {"long_name": "1/3-octave band RMS of the total force (mean removed)", "units": "N"},
        )
        data["band_force_level_dB"] = (
            (*CASE_DIMS, "band"),
            np.full(sh, np.nan),
            {"long_name": "1/3-octave band level of the total force", "units": "dB re 1 N"},
        )
    if "time" in spec.keep:
        nt = int(round(spec.options["duration"] / spec.options["dt"])) + 1
        t = np.arange(nt) * spec.options["dt"]
        coords["time"] = ("time", t, {"long_name": "time", "units": "s"})
        data["total_force_N"] = (
            (*CASE_DIMS, "time"),
            np.full((*shape, nt), np.nan),
            {"long_name": "total contact force", "units": "N"},
        )
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        {
            "title": "contactsim sweep",
            "contactsim_version": __version__,
            "spec": spec.to_json(),
            "spec_sha256": spec.digest,
            "conventions": "SI inside; speed km/h, load N, forces N (+z: road pushes tyre up)",
        }
    )
    return ds


def _encoding(ds) -> dict[str, dict]:
    n_case = len(CASE_DIMS)
    enc = {}
    for name, var in ds.data_vars.items():
        enc[name] = {"chunks": (1,) * n_case + tuple(var.shape[n_case:])}
    return enc


class SweepStore:
    """A sweep's zarr store, created whole or reopened to resume.

    Parameters
    ----------
    path : path or None
        The ``.zarr`` directory; None keeps the store in memory (no restart).
    spec : SweepSpec
    bands : (nb,) array
        Band centres, Hz.
    """

    def __init__(self, path: str | os.PathLike | None, spec: SweepSpec, bands: np.ndarray) -> None:
        import zarr

        self.spec = spec
        if path is None:
            self.store: Any = zarr.storage.MemoryStore()
            self.path = None
        else:
            self.path = Path(path)
            self.store = str(self.path)
        if self.path is not None and self.path.exists():
            self._check_same(self.path)
        else:
            ds = template(spec, bands)
            ds.to_zarr(self.store, mode="w-", encoding=_encoding(ds), consolidated=False)
        self.group = zarr.open_group(self.store, mode="r+")

    def _check_same(self, path: Path) -> None:
        import zarr

        try:
            g = zarr.open_group(str(path), mode="r")
            digest = g.attrs.get("spec_sha256")
            stored = g.attrs.get("spec", "")
        except Exception as exc:  # noqa: BLE001 - any unreadable store is refused the same way
            raise ValueError(
                f"{path} exists and is not a sweep store ({type(exc).__name__}: {exc}); "
                "choose another --out or remove it"
            ) from None
        if digest != self.spec.digest:
            diff = _spec_diff(stored, self.spec.to_json())
            raise ValueError(
                f"{path} holds another sweep (spec differs: {diff}); rerun with the same spec "
                "to resume it, or choose another --out"
            )

    def status(self) -> np.ndarray:
        """Status codes of every case (:data:`contactsim.sweep.STATUS`)."""
        return np.asarray(self.group["status"][...])

    def done(self) -> np.ndarray:
        """True for the finished cases (done, failed or skipped)."""
        return np.asarray(self.group["done"][...], bool)

    def write(self, outcome: CaseOutcome) -> None:
        """Write one case's slots, then its ``done`` flag (last: a case interrupted while
        being written stays pending)."""
        g, idx = self.group, tuple(outcome.index)
        for name, value in outcome.metrics.items():
            if name in g:
                g[name][idx] = value
        if outcome.band_rms is not None and "band_force_rms_N" in g:
            g["band_force_rms_N"][idx] = outcome.band_rms
            g["band_force_level_dB"][idx] = outcome.band_level
        if outcome.total_force is not None and "total_force_N" in g:
            g["total_force_N"][idx] = outcome.total_force
        g["run_params"][idx] = outcome.run_params
        g["error"][idx] = outcome.error
        g["runtime_s"][idx] = outcome.runtime_s
        g["status"][idx] = STATUS[outcome.status]
        g["done"][idx] = True

    def dataset(self) -> Any:
        """The store as an in-memory :class:`xarray.Dataset`."""
        import xarray as xr

        return xr.open_zarr(self.store, consolidated=False).load()


def _spec_diff(old: str, new: str) -> str:
    try:
        a, b = json.loads(old), json.loads(new)
    except (TypeError, ValueError):
        return "no readable spec stored"
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    return ", ".join(f"{k}: {a.get(k)!r} -> {b.get(k)!r}" for k in keys) or "unknown"
