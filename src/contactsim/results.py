"""Results of a contact simulation: arrays, derived quantities, HDF5 I/O, spectra, plots.

Datasets (CONVENTIONS section 5): ``t`` (nt,) s; ``node_force`` (nt, nc) N (+z, the road
pushing the tyre up); ``node_disp`` (nt, nc) m, vertical displacement of the contact nodes
relative to the basis' static configuration (+z up); ``total_force`` (nt,) N;
``centroid`` (nt, 2) m, force centroid (x, y) in the vehicle frame (NaN without contact);
``contact_area`` (nt,) m^2; ``residual`` (nt,) m, LCP natural residual; ``iterations``
(nt,) LCP iterations (negative: the cap was hit); node data ``node_xy`` (nc, 2) m,
``node_z`` (nc,) m, ``node_area`` (nc,) m^2, ``node_ids`` (nc,), ``f0`` (nc,) N (static
force of a loaded basis), ``static_disp`` (nc,) m; the run's parameters as attributes.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SimulationResult", "third_octave_bands"]

_ARRAYS = (
    "t",
    "node_force",
    "node_disp",
    "total_force",
    "contact_area",
    "centroid",
    "residual",
    "iterations",
    "node_xy",
    "node_z",
    "node_area",
    "node_ids",
    "f0",
    "static_disp",
)


def third_octave_bands(f_min: float, f_max: float) -> np.ndarray:
    """Base-10 one-third-octave band centres ``10^(k/10)`` Hz covering [f_min, f_max]
    (the centres of ``contactsim.roads._spectra.third_octave_centres``)."""
    from .roads import third_octave_centres

    k0 = int(np.ceil(10 * np.log10(f_min)))
    k1 = int(np.floor(10 * np.log10(f_max)))
    return third_octave_centres(np.arange(k0, k1 + 1))


@dataclass(eq=False)
class SimulationResult:
    """Time history of a contact simulation (module docstring for the fields and units)."""

    t: np.ndarray
    node_force: np.ndarray
    node_disp: np.ndarray
    total_force: np.ndarray
    contact_area: np.ndarray
    centroid: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    node_xy: np.ndarray
    node_z: np.ndarray
    node_area: np.ndarray
    node_ids: np.ndarray
    f0: np.ndarray
    static_disp: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_arrays(
        cls,
        *,
        t,
        node_force,
        node_disp,
        residual,
        iterations,
        node_xy,
        node_z,
        node_area,
        node_ids=None,
        f0=None,
        static_disp=None,
        params=None,
    ):
        """Build a result, deriving total force (N), contact area (m^2) and centroid (m)."""
        F = np.asarray(node_force, dtype=float)
        xy = np.asarray(node_xy, dtype=float)
        area = np.asarray(node_area, dtype=float)
        nc = F.shape[1]
        tot = F.sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cen = (F @ xy) / tot[:, None]
        cen[tot <= 0] = np.nan
        return cls(
            t=np.asarray(t, dtype=float),
            node_force=F,
            node_disp=np.asarray(node_disp, dtype=float),
            total_force=tot,
            contact_area=(F > 0) @ area,
            centroid=cen,
            residual=np.asarray(residual, dtype=float),
            iterations=np.asarray(iterations, dtype=np.int64),
            node_xy=xy,
            node_z=np.asarray(node_z, dtype=float),
            node_area=area,
            node_ids=np.arange(nc) if node_ids is None else np.asarray(node_ids, np.int64),
            f0=np.zeros(nc) if f0 is None else np.asarray(f0, dtype=float),
            static_disp=np.zeros(nc) if static_disp is None else np.asarray(static_disp, float),
            params=dict(params or {}),
        )

    # ------------------------------------------------------------------ summaries
    @property
    def n_steps(self) -> int:
        """Number of computed steps after the static start."""
        return self.t.size - 1

    @property
    def interrupted(self) -> bool:
        """True when the run was stopped (Ctrl-C) before its end."""
        return bool(self.params.get("interrupted", False))

    @property
    def dt(self) -> float:
        """Time step, s."""
        return float(self.params.get("dt", self.t[1] - self.t[0] if self.t.size > 1 else 0.0))

    def summary(self) -> dict[str, float]:
        """Mean, peak and RMS total force (N), mean contact area (mm^2), runtime (s),
        real-time factor (simulated time / runtime) and the number of steps."""
        F = self.total_force
        runtime = float(self.params.get("runtime_s", float("nan")))
        sim_time = float(self.t[-1] - self.t[0]) if self.t.size else 0.0
        return {
            "mean_force_N": float(np.mean(F)),
            "peak_force_N": float(np.max(F)),
            "rms_force_N": float(np.sqrt(np.mean(F * F))),
            "mean_contact_area_mm2": float(np.mean(self.contact_area) * 1e6),
            "runtime_s": runtime,
            "realtime_factor": sim_time / runtime if runtime > 0 else float("nan"),
            "steps": int(self.n_steps),
            "interrupted": self.interrupted,
        }

    def third_octave_spectrum(
        self,
        *,
        ref: float = 1.0,
        detrend: bool = True,
        f_min: float | None = None,
        f_max: float | None = None,
    ):
        """One-third-octave band RMS of the total force.

        Parameters
        ----------
        ref : float
            Reference force for the levels, N (default 1 N: dB re 1 N).
        detrend : bool
            Remove the mean force first (default True).
        f_min, f_max : float, optional
            Band range, Hz, by band centre. Without them only the bands the data resolve
            are kept, the rule of :func:`contactsim.roads.texture_spectrum`: without
            ``f_min`` a band needs at least 4 FFT bins (width >= 4 / duration), without
            ``f_max`` its upper edge must be <= 0.8 x the Nyquist frequency.

        Returns
        -------
        centres : (nb,) array, Hz
            Base-10 band centres ``10^(k/10)``.
        rms : (nb,) array, N
            Band RMS (the bands' powers sum to the signal's variance within the range).
        level : (nb,) array, dB re ``ref``
        """
        x = np.asarray(self.total_force, dtype=float)
        if x.size < 4:
            raise ValueError("the spectrum needs at least 4 time steps")
        if detrend:
            x = x - x.mean()
        n = x.size
        dt = self.dt
        X = np.fft.rfft(x)
        freqs = np.fft.rfftfreq(n, dt)
        # one-sided power per bin, normalised so sum(power) = mean(x^2)
        power = np.abs(X) ** 2 / n**2
        power[1:] *= 2.0
        if n % 2 == 0:
            power[-1] /= 2.0
        from .roads import MIN_BAND_BINS as _MIN_BINS
        from .roads import band_edges

        f_lo = f_min if f_min is not None else max(1.0 / (n * dt), freqs[1])
        f_hi = f_max if f_max is not None else freqs[-1]
        centres = third_octave_bands(f_lo, f_hi)
        lo, hi = band_edges(centres)
        ok = np.ones(centres.size, dtype=bool)
        if f_min is None:
            ok &= (hi - lo) * (n * dt) >= _MIN_BINS
        if f_max is None:
            ok &= hi <= 0.8 * 0.5 / dt
        centres, lo, hi = centres[ok], lo[ok], hi[ok]
        rms = np.array(
            [np.sqrt(power[(freqs >= a) & (freqs < c)].sum()) for a, c in zip(lo, hi, strict=True)]
        )
        with np.errstate(divide="ignore"):
            level = 20.0 * np.log10(rms / ref)
        return centres, rms, level

    # ------------------------------------------------------------------ I/O
    def save(self, path: str | os.PathLike) -> Path:
        """Write the result to HDF5 (datasets of the module docstring, params as attributes)."""
        import h5py

        path = Path(path)
        with h5py.File(path, "w") as f:
            f.attrs["contactsim_kind"] = "SimulationResult"
            f.attrs["units"] = "SI: s, N, m, m^2"
            for k in _ARRAYS:
                f.create_dataset(k, data=getattr(self, k))
            for k, v in self.params.items():
                f.attrs[k] = (
                    v if isinstance(v, str | int | float | bool | np.generic) else (json.dumps(v))
                )
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a result written by :meth:`save`."""
        import h5py

        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"result file {str(path)!r} does not exist")
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("contactsim_kind", "")
            if kind != "SimulationResult":
                raise ValueError(f"{path} holds a {kind or 'foreign file'}, not a SimulationResult")
            missing = [k for k in _ARRAYS if k not in f]
            if missing:
                raise ValueError(f"{path} lacks dataset(s) {missing}: not a complete result")
            arrays = {k: f[k][()] for k in _ARRAYS}
            params = {}
            for k, v in f.attrs.items():
                if k in ("contactsim_kind", "units"):
                    continue
                if isinstance(v, bytes):
                    v = v.decode()
                if isinstance(v, np.generic):
                    v = v.item()
                params[k] = v
        return cls(**arrays, params=params)

    # ------------------------------------------------------------------ views
    def plot(self, path: str | os.PathLike | None = None):
        """Quick figure: total force, contact area, centroid x and the last force map.

        Returns the matplotlib Figure; saved to ``path`` (png, pdf, ...) when given. Drawn
        by :func:`contactsim.viz.plot_result`.
        """
        from .viz import plot_result

        return plot_result(self, path)

    def log_rerun(self, path: str | os.PathLike | None, **kwargs):
        """Write an .rrd recording (total force and centroid series, the contact patch as
        points coloured by force with force arrows, the road strip) via
        :func:`contactsim.viz.log_result`; keyword arguments (``spawn=True``, ``tyre=``,
        ``road_strip=``, ``campbell=``, ...) are passed on unchanged. The road strip and
        the Campbell panel are drawn only when given:
        ``result.log_rerun(path, **contactsim.study.viewer_inputs(result, road=...))``."""
        try:
            from .viz import log_result
        except ImportError as exc:
            raise ImportError(
                "SimulationResult.log_rerun needs contactsim.viz.log_result (the viewer "
                f"module) and rerun-sdk: {exc}"
            ) from exc
        return log_result(self, path, **kwargs)
