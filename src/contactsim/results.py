"""Results of a contact simulation: arrays, derived quantities, HDF5 I/O, spectra, plots.

Datasets (docs/conventions.md section 5): ``t`` (nt,) s; ``node_force`` (nt, nc) N (+z, the road
pushing the tyre up); ``node_disp`` (nt, nc) m, vertical displacement of the contact nodes
relative to the basis' static configuration (+z up); ``total_force`` (nt,) N;
``centroid`` (nt, 2) m, force centroid (x, y) in the vehicle frame (NaN without contact);
``contact_area`` (nt,) m^2; ``residual`` (nt,) m, LCP natural residual; ``iterations``
(nt,) LCP iterations (negative: the cap was hit); node data ``node_xy`` (nc, 2) m,
``node_z`` (nc,) m, ``node_area`` (nc,) m^2, ``node_ids`` (nc,), ``f0`` (nc,) N (static
force of a loaded basis), ``static_disp`` (nc,) m; with a moving axle (docs/axle.md) also
``axle_disp`` (nt,) m, the rim's vertical displacement from the static start (+z up), and
``suspension_force`` (nt,) N, the force of the suspension on the rim (the load it carries,
positive down; optional datasets: None for a fixed axle and for older files); the run's
parameters as attributes of
the file (the ``params`` dict, keys of the first file version) and, typed, as attributes of
the group ``run_params`` (:class:`RunParams`, NaN for an unset float); which 1/3-octave
bands are converged in the group ``bands`` (:func:`read_band_convergence`).

Since layout 2 (:data:`RESULT_LAYOUT`, the file's attribute ``result_layout``) the file is
also a netCDF-4 file: ``xarray.open_dataset("run.h5", engine="h5netcdf")`` opens its root
with the dimensions ``time`` (nt), ``node`` (nc), ``component`` (2: x, y), ``band`` (nb)
and, for a result that keeps frames, ``frame`` (nf), each an HDF5 dimension scale and
coordinate variable: ``time`` s (the values of ``t``), ``node`` (of ``node_ids``),
``frame`` (of ``frame_index``; ``frame_time`` s beside it), ``component`` ("x", "y") and
``band`` Hz, the 1/3-octave centres of :meth:`SimulationResult.third_octave_spectrum`,
whose band RMS ``third_octave_rms`` N and level ``third_octave_level`` dB re 1 N are stored
with them. ``t``, ``node_ids`` and ``frame_index`` stay as datasets of their own (readers
of layout 1 find every dataset they knew; the file's attribute ``coordinates`` lists them
and ``frame_time``, which xarray then shows as coordinates, not data). ``speed`` is the
travel speed, m/s, the one speed variable (``run_params`` keeps the command line's
``speed_kmh`` as an attribute). Every dataset has ``units`` (SI; "1" for a count, an
index, a flag or a label) and ``long_name`` attributes; the group ``bands`` opens with
``group="bands"``. :meth:`SimulationResult.load` reads both layouts the same way.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import options as _opts
from .options import RunOptions

__all__ = [
    "RESULT_LAYOUT",
    "RunParams",
    "SimulationResult",
    "read_band_convergence",
    "third_octave_bands",
]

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
#: datasets a result may lack (a fixed axle, files written before the moving axle)
_OPTIONAL_ARRAYS = ("axle_disp", "suspension_force", "frame_index")

#: version of the file layout, the file's ``result_layout`` attribute: 1 (no attribute) the
#: datasets of the fields; 2 the same datasets, netCDF-4 readable (dimension scales and
#: their coordinate variables, ``units`` and ``long_name`` on every dataset, the spectrum
#: and the speed stored)
RESULT_LAYOUT = 2
#: coordinate variable of layout 2 -> the field whose values it holds (the field's own
#: dataset stays, for the readers of layout 1)
_COORD_OF = {"time": "t", "node": "node_ids", "frame": "frame_index"}
#: root attributes of the file that are not the result's ``params``
_FILE_ATTRS = ("contactsim_kind", "units", "result_layout", "coordinates")
#: dataset of layout 2 -> (dimensions, units, long_name); "frames" is ``time`` or, for a
#: result that keeps frames, ``frame``
_LAYOUT: dict[str, tuple[tuple[str, ...], str, str]] = {
    "time": (("time",), "s", "time"),
    "node": (("node",), "1", "contact node id (FE node id or regular-grid cell index)"),
    "t": (("time",), "s", "time (the coordinate time under its layout-1 name)"),
    "node_ids": (("node",), "1", "contact node id (the coordinate node, layout-1 name)"),
    "frame_index": (("frame",), "1", "step of each kept frame (the coordinate frame)"),
    "component": (("component",), "1", "vehicle-frame axis of a position (x, y)"),
    "frame": (("frame",), "1", "step index of each kept frame of the node series"),
    "frame_time": (("frame",), "s", "time of each kept frame of the node series"),
    "band": (("band",), "Hz", "1/3-octave band centre frequency"),
    "total_force": (("time",), "N", "total vertical contact force on the tyre (+z up)"),
    "contact_area": (("time",), "m^2", "contact area (area of the nodes in contact)"),
    "centroid": (("time", "component"), "m", "force centroid in the vehicle frame"),
    "residual": (("time",), "m", "LCP natural residual"),
    "iterations": (("time",), "1", "LCP iterations (negative: the iteration cap was hit)"),
    "node_force": (("frames", "node"), "N", "vertical contact force at each node (+z up)"),
    "node_disp": (
        ("frames", "node"),
        "m",
        "vertical displacement of each contact node from the static configuration (+z up)",
    ),
    "node_xy": (("node", "component"), "m", "contact node position in the vehicle frame"),
    "node_z": (("node",), "m", "static height of each contact node (+z up)"),
    "node_area": (("node",), "m^2", "area of each contact node"),
    "f0": (("node",), "N", "static contact force of a loaded basis at each node"),
    "static_disp": (("node",), "m", "static vertical displacement of each contact node"),
    "axle_disp": (("time",), "m", "rim vertical displacement from the static start (+z up)"),
    "suspension_force": (("time",), "N", "force of the suspension on the rim (positive down)"),
    "third_octave_rms": (("band",), "N", "1/3-octave band RMS of the total force (mean removed)"),
    "third_octave_level": (
        ("band",),
        "dB re 1 N",
        "1/3-octave band level of the total force (mean removed)",
    ),
    "speed": ((), "m/s", "travel speed"),
}


#: version of the ``run_params`` group's layout, stored as its ``version`` attribute:
#: 1 flat fields (0.3-0.4), 2 computed fields plus the resolved ``options`` (JSON)
RUN_PARAMS_VERSION = 2


@dataclass(frozen=True)
class RunParams:
    """Parameters of one contact simulation: the resolved :class:`~contactsim.options.RunOptions`
    (``options``: the time step a number, the axle model and the load decided) plus the
    values the set-up computed (``contactsim.contact.prepare_run``).

    Units are in the field names; an unset optional float is None (NaN in the file). The
    option values are read through properties of their earlier flat names (``dt_s``,
    ``engine``, ``axle``, ``load_N``, ...), which are the resolved options' fields.
    """

    #: name of the tyre model
    tyre: str
    #: where the tyre model came from (file, builder and its options)
    tyre_provenance: str
    #: name of the road
    road: str
    #: travel speed, km/h
    speed_kmh: float
    #: travel speed, m/s
    speed_m_s: float
    #: angular speed of the wheel, rad/s
    spin_rad_s: float
    #: time steps after the start (the run's plan; an interrupted run has fewer)
    n_steps: int
    #: height of the road plane the static contact sits on, m (+z up)
    road_z_m: float
    #: LCP solver used: "bpp" or "pgs" on the FE nodes, "pcg" or "dense" on a regular grid
    lcp: str
    #: LCP iteration cap (pivoting iterations, Gauss-Seidel sweeps or CG iterations)
    lcp_max_iter: int
    #: poles of the tyre model (one of each conjugate pair)
    n_modes: int
    #: contact nodes of the grid the LCP is solved on (FE nodes or regular-grid cells)
    n_contact: int
    #: True when the basis carries its own static contact force
    loaded_basis: bool
    #: True when a residual static flexibility of truncated modes was added
    residual_flexibility: bool
    #: the options as resolved by the set-up
    options: RunOptions = field(default_factory=RunOptions)
    #: tyre spec string the run was given ("" when it was given an object)
    tyre_spec: str = ""
    #: road spec string the run was given ("" when it was given an object)
    road_spec: str = ""
    #: spectral radius of the contact system's step map at dt_s, dimensionless (None: not
    #: checked)
    stability_radius: float | None = None
    #: largest stable dt found, s (None: not searched; it is searched when dt_s is unstable)
    dt_stable_max_s: float | None = None
    #: highest mode of the rolling tyre in the vehicle frame, max |Im s| / 2 pi of the
    #: run's poles, Hz (None: not recorded, files before issue 23)
    top_mode_hz: float | None = None
    #: spacing of the FE contact nodes along x, m (they pass the road at speed / this; None:
    #: not recorded)
    fe_spacing_m: float | None = None

    # -- the resolved options under their earlier flat names --------------------------
    @property
    def dt_s(self) -> float:
        """Time step, s."""
        return float(self.options.steps.dt_s)

    @property
    def duration_s(self) -> float:
        """Simulated time ``n_steps * dt_s``, s."""
        return float(self.options.steps.duration_s)

    @property
    def allow_coarse_dt(self) -> bool:
        """True when ``speed * dt`` was allowed to exceed the contact grid spacing."""
        return self.options.steps.allow_coarse_dt

    @property
    def allow_unstable_dt(self) -> bool:
        """True when a dt above the stability limit was allowed."""
        return self.options.steps.allow_unstable_dt

    @property
    def engine(self) -> str:
        """Contact engine: "recursive", "direct" or "table"."""
        return self.options.engine.kind

    @property
    def history_steps(self) -> int:
        """Convolution length of direct/table, steps (0 for recursive: no history)."""
        return int(self.options.engine.history_steps or 0)

    @property
    def tread(self) -> str:
        """Tread compliance model used: "winkler", "halfspace", "layer", "none" or, on a
        regular grid, "auto" (its sub-node layer)."""
        return self.options.tread.model

    @property
    def tread_modulus_Pa(self) -> float:
        """Tread rubber Young's modulus, Pa."""
        return float(self.options.tread.modulus_Pa)

    @property
    def tread_thickness_m(self) -> float:
        """Tread rubber thickness, m (on a regular grid its layer's)."""
        t = self.options.tread
        if self.grid == "regular" and t.layer_thickness_m is not None:
            return float(t.layer_thickness_m)
        return 0.0 if t.model == "none" else float(t.thickness_m)

    @property
    def k_winkler_N_m3(self) -> float:
        """Winkler modulus of the tread, N/m^3."""
        k = self.options.tread.k_winkler_N_m3
        return float(k) if k is not None else 0.0

    @property
    def nu(self) -> float:
        """Poisson's ratio of the half-space / layer tread."""
        return float(self.options.tread.nu)

    @property
    def deflection_m(self) -> float | None:
        """Press-in depth of an unloaded basis beyond first touch, m (None: not given)."""
        return self.options.load.deflection_m

    @property
    def load_N(self) -> float | None:
        """Prescribed static load, N: the suspension's load with a moving axle, else the
        load the basis was pressed to (None: not given)."""
        return self.options.load.load_N

    @property
    def xi0_m(self) -> float:
        """Road coordinate under the vehicle-frame origin at t = 0, m."""
        return float(self.options.start.xi0_m)

    @property
    def lcp_tol(self) -> float:
        """LCP relative tolerance, dimensionless."""
        return float(self.options.lcp.tol)

    @property
    def steady_convective(self) -> bool:
        """True when the steady convective response of the static deformation was added."""
        return self.options.tyre.steady_convective

    @property
    def start(self) -> str:
        """Initial state: "rolling", "ramp" or "static"."""
        return self.options.start.kind

    @property
    def axle(self) -> str:
        """Axle model: "suspension" or "fixed"."""
        return self.options.axle.model or "fixed"

    @property
    def unsprung_mass_kg(self) -> float | None:
        """Rigid mass moving with the rim besides the tyre, kg (None: fixed axle)."""
        return self.options.axle.unsprung_mass_kg if self.axle == "suspension" else None

    @property
    def suspension_stiffness_N_m(self) -> float | None:
        """Suspension spring rate at the wheel, N/m (None: fixed axle)."""
        return self.options.axle.stiffness_N_m if self.axle == "suspension" else None

    @property
    def suspension_damping_N_s_m(self) -> float | None:
        """Suspension damper rate at the wheel, N s/m (None: fixed axle)."""
        return self.options.axle.damping_N_s_m if self.axle == "suspension" else None

    @property
    def grid(self) -> str:
        """Contact grid: "nodes" (the FE contact nodes) or "regular"."""
        return self.options.grid.kind

    @property
    def grid_mm(self) -> float | None:
        """Spacing of a regular contact grid, mm (None on the FE nodes)."""
        return self.options.grid.spacing_mm

    # -- file and JSON form ------------------------------------------------------------
    def to_attrs(self) -> dict[str, str | int | float | bool]:
        """JSON- and HDF5-safe dict: the computed fields (None floats as NaN) and the
        resolved options as one JSON string under ``options``."""
        out: dict[str, Any] = {}
        for fld in fields(self):
            v = getattr(self, fld.name)
            if fld.name == "options":
                out["options"] = json.dumps(v.to_dict(), sort_keys=True)
            else:
                out[fld.name] = float("nan") if v is None else v
        return out

    @classmethod
    def from_attrs(cls, attrs: Mapping[str, Any]) -> RunParams:
        """Inverse of :meth:`to_attrs` (also accepts NumPy scalars and bytes as h5py
        returns them, and the flat layout of version 1); unknown keys are ignored,
        missing required ones raise ValueError."""
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in attrs.items()}
        if "options" in attrs:
            opts = RunOptions.from_dict(json.loads(str(attrs["options"])))
        else:
            opts = _options_v1(attrs)
        kw: dict[str, Any] = {"options": opts}
        missing = []
        for fld in fields(cls):
            if fld.name == "options":
                continue
            if fld.name not in attrs:
                if fld.default is not MISSING:
                    continue
                missing.append(fld.name)
                continue
            kw[fld.name] = _coerce(fld.type, attrs[fld.name], fld.name)
        if missing:
            raise ValueError(f"run parameters lack {missing}")
        return cls(**kw)

    @classmethod
    def from_legacy(cls, params: dict) -> RunParams | None:
        """RunParams from the ``params`` dict of the first file version (read only: files
        written before 0.3), None when it lacks keys (a result not written by
        ``simulate``)."""
        if not all(old in params for old, _ in _LEGACY_KEYS):
            return None
        attrs = {new: params[old] for old, new in _LEGACY_KEYS}
        attrs["n_steps"] = int(round(float(params["duration"]) / float(params["dt"])))
        for k in ("tyre_spec", "road_spec"):
            if k in params:
                attrs[k] = params[k]
        return cls.from_attrs(attrs)


def _nan_none(v):
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and math.isnan(v):
        return None
    return v


#: version-1 flat field -> (options group, field), for files written by 0.3-0.4
_V1_OPTIONS = {
    "dt_s": ("steps", "dt_s"),
    "duration_s": ("steps", "duration_s"),
    "allow_coarse_dt": ("steps", "allow_coarse_dt"),
    "allow_unstable_dt": ("steps", "allow_unstable_dt"),
    "engine": ("engine", "kind"),
    "history_steps": ("engine", "history_steps"),
    "tread": ("tread", "model"),
    "tread_modulus_Pa": ("tread", "modulus_Pa"),
    "tread_thickness_m": ("tread", "thickness_m"),
    "k_winkler_N_m3": ("tread", "k_winkler_N_m3"),
    "nu": ("tread", "nu"),
    "steady_convective": ("tyre", "steady_convective"),
    "deflection_m": ("load", "deflection_m"),
    "load_N": ("load", "load_N"),
    "xi0_m": ("start", "xi0_m"),
    "start": ("start", "kind"),
    "lcp_tol": ("lcp", "tol"),
    "axle": ("axle", "model"),
    "unsprung_mass_kg": ("axle", "unsprung_mass_kg"),
    "suspension_stiffness_N_m": ("axle", "stiffness_N_m"),
    "suspension_damping_N_s_m": ("axle", "damping_N_s_m"),
}
#: the version-1 fields a file must have (the others took defaults in that version)
_V1_REQUIRED = (
    "dt_s", "duration_s", "engine", "history_steps", "tread", "tread_modulus_Pa",
    "tread_thickness_m", "k_winkler_N_m3", "nu", "xi0_m", "lcp_tol", "allow_coarse_dt",
    "steady_convective",
)  # fmt: skip


def _options_v1(attrs: Mapping[str, Any]) -> RunOptions:
    """The resolved options of a version-1 ``run_params`` group (flat fields)."""
    missing = [k for k in _V1_REQUIRED if k not in attrs]
    if missing:
        raise ValueError(f"run parameters lack {missing}")
    groups: dict[str, dict[str, Any]] = {}
    for k, (g, f) in _V1_OPTIONS.items():
        if k in attrs:
            v = _nan_none(attrs[k])
            if v is not None:
                groups.setdefault(g, {})[f] = v
    # files before issue 10 had no start field: they started static
    groups.setdefault("start", {}).setdefault("kind", "static")
    if "residual_flexibility" in attrs:
        groups.setdefault("tyre", {})["residual"] = (
            "auto" if bool(_nan_none(attrs["residual_flexibility"])) else "off"
        )
    eng = groups.setdefault("engine", {})
    eng["history_steps"] = int(eng.get("history_steps", 0)) or None
    for g, f in (("steps", "allow_coarse_dt"), ("steps", "allow_unstable_dt"),
                 ("tyre", "steady_convective")):  # fmt: skip
        if f in groups.get(g, {}):
            groups[g][f] = bool(groups[g][f])
    for f in ("k_winkler_N_m3", "thickness_m"):  # 0 recorded for "no tread layer"
        if groups.get("tread", {}).get(f) == 0.0:
            groups["tread"].pop(f)
    if groups.get("axle", {}).get("model") != "suspension":
        groups["axle"] = {"model": groups.get("axle", {}).get("model", "fixed")}
    return RunOptions(**{g: _opts._GROUPS[g](**kw) for g, kw in groups.items()})


#: (key of the first file version's ``params``, version-1 field)
_LEGACY_KEYS = (
    ("speed_kmh", "speed_kmh"),
    ("speed", "speed_m_s"),
    ("spin", "spin_rad_s"),
    ("dt", "dt_s"),
    ("duration", "duration_s"),
    ("engine", "engine"),
    ("history", "history_steps"),
    ("tyre", "tyre"),
    ("tyre_provenance", "tyre_provenance"),
    ("road", "road"),
    ("tread", "tread"),
    ("tread_modulus", "tread_modulus_Pa"),
    ("tread_thickness", "tread_thickness_m"),
    ("k_winkler", "k_winkler_N_m3"),
    ("nu", "nu"),
    ("residual_flexibility", "residual_flexibility"),
    ("deflection", "deflection_m"),
    ("load", "load_N"),
    ("road_z", "road_z_m"),
    ("xi0", "xi0_m"),
    ("lcp", "lcp"),
    ("lcp_tol", "lcp_tol"),
    ("lcp_max_iter", "lcp_max_iter"),
    ("n_modes", "n_modes"),
    ("n_contact", "n_contact"),
    ("loaded_basis", "loaded_basis"),
    ("allow_coarse_dt", "allow_coarse_dt"),
    ("steady_convective", "steady_convective"),
)


def _coerce(kind: str, v, name: str):
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        v = v.item()
    if kind == "str":
        return str(v)
    if kind == "bool":
        if not isinstance(v, bool | int):
            raise ValueError(f"run parameter {name} must be a bool, got {v!r}")
        return bool(v)
    if kind == "int":
        if isinstance(v, float) and not v.is_integer():
            raise ValueError(f"run parameter {name} must be an integer, got {v!r}")
        return int(v)
    if kind == "float":
        return float(v)
    if kind == "float | None":
        v = None if v is None else float(v)
        return None if v is None or math.isnan(v) else v
    raise TypeError(f"no conversion for field type {kind!r}")  # pragma: no cover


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
    #: the typed parameters of the run (None for a result not made by ``simulate``)
    run_params: RunParams | None = None
    #: (nt,) rim displacement from the static start, m (None: fixed axle / older file)
    axle_disp: np.ndarray | None = None
    #: (nt,) suspension force on the rim, N (None: fixed axle / older file)
    suspension_force: np.ndarray | None = None
    #: (nf,) steps whose ``node_force`` and ``node_disp`` rows are kept (a regular grid
    #: keeps a few hundred frames of its cells; None: every step, rows as ``t``)
    frame_index: np.ndarray | None = None

    @classmethod
    def from_arrays(
        cls,
        *,
        t: ArrayLike,
        node_force: ArrayLike,
        node_disp: ArrayLike,
        residual: ArrayLike,
        iterations: ArrayLike,
        node_xy: ArrayLike,
        node_z: ArrayLike,
        node_area: ArrayLike,
        node_ids: ArrayLike | None = None,
        f0: ArrayLike | None = None,
        static_disp: ArrayLike | None = None,
        params: Mapping[str, Any] | None = None,
        run_params: RunParams | None = None,
        axle_disp: ArrayLike | None = None,
        suspension_force: ArrayLike | None = None,
    ) -> SimulationResult:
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
            run_params=run_params,
            axle_disp=None if axle_disp is None else np.asarray(axle_disp, dtype=float),
            suspension_force=(
                None if suspension_force is None else np.asarray(suspension_force, dtype=float)
            ),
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
        if self.run_params is not None:
            return self.run_params.dt_s
        return float(self.params.get("dt", self.t[1] - self.t[0] if self.t.size > 1 else 0.0))

    @property
    def frame_times(self) -> np.ndarray:
        """Times of the rows of ``node_force`` and ``node_disp``, s."""
        return self.t if self.frame_index is None else self.t[self.frame_index]

    def summary(self) -> dict[str, Any]:
        """Mean, peak and RMS total force (N), mean contact area (mm^2), runtime (s),
        real-time factor (simulated time / runtime), the number of steps, and the
        1/3-octave levels of the total force; with a moving axle also the axle model, the
        prescribed load (N), the mean suspension force (N) and the mean and range of the
        axle displacement (mm).

        ``third_octave`` holds ``centre_hz``, ``rms_N`` and ``level_db`` (dB re 1 N, None
        for a band with no power) of the bands the run resolves
        (:meth:`third_octave_spectrum`, mean removed); all empty for fewer than 4 steps.
        It also holds, from :meth:`band_convergence` (rules: ``contactsim._bands``,
        docs/convergence/index.md), ``converged`` (per band ``{"grid", "dt", "modes",
        "tread": bool}``), ``trusted_band_hz`` ([lowest, highest] centre of the bands
        converged in all four, None: no band), ``limit_hz`` (each criterion's highest
        upper band edge, None: no limit) and ``reasons`` (one line per failing criterion).
        ``peak_force_band_limited_N`` is the peak of the total force low-passed at
        ``band_limit_hz``, the upper edge of the highest trusted band (both None without
        a trusted band): the peak of what the run resolves.
        ``realtime_factor_loop`` and ``realtime_factor_total`` are the real-time factors of
        the loop alone and end to end.
        """
        F = self.total_force
        runtime = float(self.params.get("runtime_s", float("nan")))
        sim_time = float(self.t[-1] - self.t[0]) if self.t.size else 0.0
        bands: dict[str, list] = {"centre_hz": [], "rms_N": [], "level_db": []}
        if self.t.size >= 4:
            centres, rms, level = self.third_octave_spectrum()
            bands = {
                "centre_hz": [float(c) for c in centres],
                "rms_N": [float(r) for r in rms],
                "level_db": [float(v) if math.isfinite(v) else None for v in level],
            }
        conv = self.band_convergence(bands["centre_hz"])
        bands.update(conv.to_dict())
        f_cut, peak_bl = self._band_limited_peak(conv)
        axle = {}
        if self.axle_disp is not None and self.suspension_force is not None:
            rp = self.run_params
            axle = {
                "axle": rp.axle if rp is not None else "suspension",
                "load_N": float(rp.load_N) if rp is not None and rp.load_N else float("nan"),
                "mean_suspension_force_N": float(np.mean(self.suspension_force)),
                "mean_axle_disp_mm": float(np.mean(self.axle_disp) * 1e3),
                "axle_disp_range_mm": float(np.ptp(self.axle_disp) * 1e3),
            }
        out = {
            "mean_force_N": float(np.mean(F)),
            "peak_force_N": float(np.max(F)),
            "peak_force_band_limited_N": peak_bl,
            "band_limit_hz": f_cut,
            "rms_force_N": float(np.sqrt(np.mean(F * F))),
            "std_force_N": float(np.std(F)),
            "mean_contact_area_mm2": float(np.mean(self.contact_area) * 1e6),
            "runtime_s": runtime,
            "realtime_factor": sim_time / runtime if runtime > 0 else float("nan"),
            "steps": int(self.n_steps),
            "interrupted": self.interrupted,
            **axle,
            "third_octave": bands,
        }
        # real-time factors (issue 12): of the time loop alone (params "loop_s", s) and end
        # to end (params "total_s", the whole process as the CLI measured it; else
        # runtime_s); NaN when the time is not known
        loop_s = float(self.params.get("loop_s", float("nan")))
        total_s = float(self.params.get("total_s", runtime))
        out["realtime_factor_loop"] = sim_time / loop_s if loop_s > 0 else float("nan")
        out["realtime_factor_total"] = sim_time / total_s if total_s > 0 else float("nan")
        return out

    def band_convergence(self, centres_hz: ArrayLike | None = None) -> BandConvergence:  # noqa: F821
        """Which 1/3-octave bands (``centres_hz``, Hz; default those of
        :meth:`third_octave_spectrum`) are converged in grid, time step, modes and tread,
        by the rules of ``contactsim._bands`` on this run's parameters (a result without
        ``run_params`` or a fact of them not recorded: not converged in that criterion)."""
        from ._bands import band_convergence

        if centres_hz is None:
            centres_hz = self.third_octave_spectrum()[0] if self.t.size >= 4 else []
        rp = self.run_params
        if rp is None:
            facts = dict(grid="nodes", spacing_m=float("nan"), speed_m_s=float("nan"),
                         tread="unknown", top_mode_hz=None)  # fmt: skip
        else:
            regular = rp.grid == "regular" and rp.grid_mm is not None
            fe = float("nan") if rp.fe_spacing_m is None else rp.fe_spacing_m
            facts = dict(
                grid=rp.grid,
                spacing_m=rp.grid_mm * 1e-3 if regular else fe,
                fe_spacing_m=rp.fe_spacing_m,
                speed_m_s=rp.speed_m_s,
                tread=rp.tread,
                top_mode_hz=rp.top_mode_hz,
            )
        return band_convergence(centres_hz, dt_s=self.dt, **facts)

    def _band_limited_peak(self, conv) -> tuple[float | None, float | None]:
        """``(cut-off, peak)``: the total force low-passed at the upper edge of the highest
        trusted band of ``conv`` (Hz, N); ``(None, None)`` without a trusted band."""
        from ._bands import band_limited_peak

        if conv.trusted_band_hz is None:
            return None, None
        f_cut = float(conv.trusted_band_hz[1] * 10.0 ** (1.0 / 20.0))
        return f_cut, band_limited_peak(self.total_force, self.dt, f_cut)

    def third_octave_spectrum(
        self,
        *,
        ref: float = 1.0,
        detrend: bool = True,
        f_min: float | None = None,
        f_max: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        """Write the result to HDF5 (datasets of the module docstring, ``params`` as the
        file's attributes, ``run_params`` as the attributes of the group ``run_params``).

        The file is netCDF-4 readable (layout :data:`RESULT_LAYOUT`, module docstring):
        ``xarray.open_dataset(path, engine="h5netcdf")`` gives its named dimensions,
        coordinates and ``units``.

        Parameters
        ----------
        path : path
            The file to write (replaced if it exists).

        Returns
        -------
        Path
            ``path``.
        """
        import h5py

        path = Path(path)
        if self.t.size >= 4:
            centres, rms, level = self.third_octave_spectrum()
        else:
            centres = rms = level = np.zeros(0)
        with h5py.File(path, "w") as f:
            f.attrs["contactsim_kind"] = "SimulationResult"
            f.attrs["units"] = "SI: s, N, m, m^2"
            f.attrs["result_layout"] = RESULT_LAYOUT
            values = {k: getattr(self, k) for k in _ARRAYS + _OPTIONAL_ARRAYS}
            values.update({c: getattr(self, k) for c, k in _COORD_OF.items()})
            values["component"] = np.array(["x", "y"], dtype=object)
            values["band"] = np.asarray(centres, dtype=float)
            values["third_octave_rms"] = np.asarray(rms, dtype=float)
            values["third_octave_level"] = np.asarray(level, dtype=float)
            if self.frame_index is not None:
                values["frame_time"] = self.frame_times
            if self.run_params is not None:
                values["speed"] = np.float64(self.run_params.speed_m_s)
            _write_layout(f, values, frames="time" if self.frame_index is None else "frame")
            # the layout-1 twins of the coordinates (and the frames' times) are coordinates
            # too, not data (the file's "coordinates", as xarray reads it)
            twins = [k for k in ("t", "node_ids", "frame_index", "frame_time") if k in f]
            f.attrs["coordinates"] = " ".join(twins)
            if "speed" in f:
                f["speed"].attrs["comment"] = (
                    "the speed given in km/h is the attribute speed_kmh of the group run_params"
                )
            for k, v in self.params.items():
                f.attrs[k] = (
                    v if isinstance(v, str | int | float | bool | np.generic) else (json.dumps(v))
                )
            if self.run_params is not None:
                g = f.create_group("run_params")
                g.attrs["version"] = RUN_PARAMS_VERSION
                for k, v in self.run_params.to_attrs().items():
                    g.attrs[k] = v
            _save_bands(f.create_group("bands"), self.band_convergence(centres), f)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a result written by :meth:`save` (by this or an earlier version: without a
        ``run_params`` group, :class:`RunParams` is rebuilt from the file's ``params``)."""
        import h5py

        from .basis import UNREADABLE_ERRORS, check_file_signature

        path = Path(path)
        if not path.exists():
            raise FileNotFoundError(f"result file {str(path)!r} does not exist")
        expected = "an HDF5 SimulationResult written by contactsim simulate / result.save"
        check_file_signature(path, "result file", expected, ValueError)
        try:
            return cls._load_h5(h5py, path)
        except UNREADABLE_ERRORS as exc:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ValueError(
                f"cannot read result file {str(path)!r} ({msg}): truncated or damaged? "
                f"expected {expected}"
            ) from None

    @classmethod
    def _load_h5(cls, h5py, path: Path) -> SimulationResult:
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("contactsim_kind", "")
            if not kind and "grid_spacing_m" in f.attrs and "n_active" in f:
                return _load_fine_v04(f)
            if kind != "SimulationResult":
                raise ValueError(f"{path} holds a {kind or 'foreign file'}, not a SimulationResult")
            missing = [k for k in _ARRAYS if k not in f]
            if missing:
                raise ValueError(f"{path} lacks dataset(s) {missing}: not a complete result")
            arrays = {k: f[k][()] for k in _ARRAYS}
            arrays.update({k: f[k][()] for k in _OPTIONAL_ARRAYS if k in f})
            params = {}
            for k, v in f.attrs.items():
                if k in _FILE_ATTRS:
                    continue
                if isinstance(v, bytes):
                    v = v.decode()
                if isinstance(v, np.generic):
                    v = v.item()
                params[k] = v
            if "run_params" in f:
                run_params = RunParams.from_attrs(dict(f["run_params"].attrs))
            else:
                run_params = RunParams.from_legacy(params)
        return cls(**arrays, params=params, run_params=run_params)

    # ------------------------------------------------------------------ views
    def plot(self, path: str | os.PathLike | None = None) -> matplotlib.figure.Figure:  # noqa: F821
        """Quick figure: total force, contact area, centroid x, the last force map and the
        1/3-octave spectrum of the total force (:meth:`third_octave_spectrum`), its bands
        converged in all four criteria (:meth:`band_convergence`) drawn apart from the rest.

        Returns the matplotlib Figure; saved to ``path`` (png, pdf, ...) when given. Drawn
        by :func:`contactsim.viz.plot_result`.
        """
        from .viz import plot_result

        spectrum = converged = None
        if self.t.size >= 4:
            centres, _, level = self.third_octave_spectrum()
            spectrum = (centres, level)
            conv = self.band_convergence(centres)
            converged = np.array([all(f.values()) for f in conv.flags], dtype=bool)
        return plot_result(self, path, spectrum=spectrum, converged=converged)

    def log_rerun(self, path: str | os.PathLike | None, **kwargs) -> LogStats:  # noqa: F821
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


def _write_layout(f, values: Mapping[str, Any], frames: str) -> None:
    """Write the datasets of ``values`` (name -> array, None: not written) into the h5py
    group ``f`` with the dimensions, ``units`` and ``long_name`` of :data:`_LAYOUT`: the
    coordinate variables first, made dimension scales (their own names), then every other
    dataset with its axes attached to them (``frames``: the dimension of the node series)."""
    import h5py

    def create(name: str, value) -> None:
        value = np.asarray(value)
        if value.dtype == object:  # labels: variable-length UTF-8 strings
            f.create_dataset(name, data=value.astype(str).tolist(), dtype=h5py.string_dtype())
        else:
            f.create_dataset(name, data=value)
        _, units, long_name = _LAYOUT[name]
        f[name].attrs["units"] = units
        f[name].attrs["long_name"] = long_name

    coords = [k for k, (dims, _, _) in _LAYOUT.items() if dims == (k,)]
    for name in coords:
        if values.get(name) is not None:
            create(name, values[name])
            f[name].make_scale(name)
    for name, value in values.items():
        if value is None or name in coords:
            continue
        create(name, value)
        dims = tuple(frames if d == "frames" else d for d in _LAYOUT[name][0])
        ds = f[name]
        scales = [
            f[d] if f[d].shape[0] == ds.shape[axis] else _spare_dimension(f, d, ds.shape[axis])
            for axis, d in enumerate(dims)
        ]
        _attach(ds, scales)


#: the NAME of a netCDF-4 dimension that has no coordinate variable (netCDF-C's words)
_NO_VARIABLE = "This is a netCDF dimension but not a netCDF variable."


def _spare_dimension(f, dim: str, size: int):
    """A dimension ``<dim>_<size>`` without a coordinate variable, for a dataset whose axis
    does not match its dimension (the node series of a 0.4 fine-grid file that kept no
    frame: one row of zeros)."""
    name = f"{dim}_{size}"
    if name not in f:
        f.create_dataset(name, shape=(size,), dtype="f4")
        f[name].make_scale(f"{_NO_VARIABLE}{size:10d}")
        f[name].attrs["units"] = "1"
        f[name].attrs["long_name"] = f"dimension of {size} entries where {dim} was expected"
    return f[name]


def _attach(ds, scales) -> None:
    """Attach the dimension scales ``scales`` to the axes of the h5py dataset ``ds``."""
    for axis, scale in enumerate(scales):
        ds.dims[axis].attach_scale(scale)


def _save_bands(g, conv, root=None) -> None:
    """The group ``bands``: ``centre_hz`` (nb,) Hz, ``converged`` (nb, 4) bool in the
    order of the attribute ``criteria`` (JSON), and ``trusted_band_hz``, ``limit_hz`` and
    ``reasons`` as JSON attributes (the summary's ``third_octave`` entries). With ``root``
    (the file, whose ``band`` dimension scale holds the same centres) the two datasets get
    ``units``, ``long_name`` and dimensions (``band``; ``criterion``, a coordinate of the
    group with the criteria's names)."""
    import h5py

    from ._bands import CRITERIA

    d = conv.to_dict()
    g.attrs["criteria"] = json.dumps(list(CRITERIA))
    g.create_dataset("centre_hz", data=np.asarray(conv.centre_hz, dtype=float))
    flags = [[f[c] for c in CRITERIA] for f in conv.flags]
    g.create_dataset("converged", data=np.array(flags, dtype=bool).reshape(-1, len(CRITERIA)))
    for k in ("trusted_band_hz", "limit_hz", "reasons"):
        g.attrs[k] = json.dumps(d[k])
    if root is None:
        return
    g.create_dataset("criterion", data=list(CRITERIA), dtype=h5py.string_dtype())
    g["criterion"].make_scale("criterion")
    meta = {
        "criterion": ("1", "convergence criterion of a band"),
        "centre_hz": ("Hz", "1/3-octave band centre frequency"),
        "converged": ("1", "band converged in the criterion (1: yes, 0: no)"),
    }
    for name, (units, long_name) in meta.items():
        g[name].attrs["units"] = units
        g[name].attrs["long_name"] = long_name
    _attach(g["centre_hz"], [root["band"]])
    _attach(g["converged"], [root["band"], g["criterion"]])


def read_band_convergence(path: str | os.PathLike) -> dict[str, Any] | None:
    """The band flags a result file holds (group ``bands``, :meth:`SimulationResult.save`)
    as the summary's ``third_octave`` has them: ``centre_hz``, ``converged`` (per band
    ``{criterion: bool}``), ``trusted_band_hz``, ``limit_hz``, ``reasons``; None for a
    file written before issue 23."""
    import h5py

    with h5py.File(path, "r") as f:
        if "bands" not in f:
            return None
        g = f["bands"]
        crit = json.loads(g.attrs["criteria"])
        out: dict[str, Any] = {"centre_hz": [float(c) for c in g["centre_hz"][()]]}
        out["converged"] = [
            {c: bool(v) for c, v in zip(crit, row, strict=True)} for row in g["converged"][()]
        ]
        for k in ("trusted_band_hz", "limit_hz", "reasons"):
            out[k] = json.loads(g.attrs[k])
    return out


def _load_fine_v04(f) -> SimulationResult:
    """A result written by the 0.4 fine grid (its ``FineResult.save``): its series, its grid
    and the kept pressure frames; the parameters it recorded stay in ``params``."""
    params = {}
    for k, v in f.attrs.items():
        v = v.decode() if isinstance(v, bytes) else v
        params[k] = v.item() if isinstance(v, np.generic) else v
    t = f["t"][()]
    xy = f["node_xy"][()]
    n = xy.shape[0]
    h = float(params["grid_spacing_m"])
    if "node_force" in f:
        F, idx = f["node_force"][()], None
    elif "frame_force" in f:
        F, idx = f["frame_force"][()], f["frame_index"][()].astype(np.int64)
    else:
        F, idx = np.zeros((1, n)), np.array([0], np.int64)
    tot = f["total_force"][()]
    with np.errstate(invalid="ignore", divide="ignore"):
        cen_rows = (F @ xy) / F.sum(axis=1)[:, None]
    cen = np.full((t.size, 2), np.nan)
    if idx is None:
        cen = cen_rows
    else:
        cen[idx] = cen_rows
    params.setdefault("steps", int(t.size - 1))
    return SimulationResult(
        t=t,
        node_force=F,
        node_disp=np.zeros_like(F),
        total_force=tot,
        contact_area=f["n_active"][()] * h * h,
        centroid=cen,
        residual=f["residual"][()],
        iterations=f["iterations"][()].astype(np.int64),
        node_xy=xy,
        node_z=np.zeros(n),
        node_area=np.full(n, h * h),
        node_ids=np.arange(n),
        f0=np.zeros(n),
        static_disp=np.zeros(n),
        params=params,
        run_params=None,
        frame_index=idx,
    )
