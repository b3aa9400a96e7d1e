"""The sweep spec: a TOML table ``[sweep]`` (or a dict) of swept lists and fixed options,
checked with clear errors, and the cases it spans.

Swept axes, in the order of the result's dimensions: ``tyre`` (specs or files), ``load_n``
(N, unloaded bases only), ``speed_kmh`` (km/h), ``road`` (specs or files) and ``seed``
(integers, put into synthesised road specs ``texture:`` / ``iso8608:``). A list is swept, a
scalar is one fixed value. Fixed options: ``duration`` and ``dt`` (s), the options of
``contactsim simulate`` with their CLI names and units (``engine``, ``history``, ``tread``,
``tread_modulus_mpa``, ``tread_thickness_mm``, ``lcp``, ``allow_coarse_dt``,
``steady_convective``, ``alpha``, ``beta``, ``damping_form``, ``rolling_radius``) and
``keep`` (any of ``summary``, ``spectra``, ``time``).
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import os
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._config import DEFAULT_TREAD_MODULUS, DEFAULT_TREAD_THICKNESS

__all__ = [
    "AXES",
    "KEEP",
    "SYNTHESISED_ROADS",
    "Case",
    "SpecError",
    "SweepSpec",
    "load_spec",
    "seeded_road",
]

#: swept axes: spec key -> dimension name of the result
AXES = {"tyre": "tyre", "load_n": "load", "speed_kmh": "speed", "road": "road", "seed": "seed"}
#: what a sweep may keep of each case
KEEP = ("summary", "spectra", "time")
#: road spec kinds that take ``seed=``
SYNTHESISED_ROADS = ("texture", "iso8608")
#: the tables a spec file may hold
TABLES = ("sweep",)

#: fixed options: key -> (type check, default, description with unit)
_OPTIONS: dict[str, tuple[type | tuple[type, ...], Any, str]] = {
    "duration": ((int, float), None, "simulated time per case, s"),
    "dt": ((int, float, str), "auto", "time step, s, or auto"),
    "engine": (str, "recursive", "contact engine: recursive, direct or table"),
    "history": ((int, type(None)), None, "convolution length of direct/table, steps"),
    "tread": (
        str,
        "auto",
        "tread compliance: auto, winkler, halfspace, layer, none or viscoelastic",
    ),
    "tread_spread": (
        str,
        "nominal",
        "parameter set of the viscoelastic compound: low, nominal or high",
    ),
    "tread_modulus_mpa": ((int, float), DEFAULT_TREAD_MODULUS / 1e6, "tread modulus, MPa"),
    "tread_thickness_mm": ((int, float), DEFAULT_TREAD_THICKNESS * 1e3, "tread thickness, mm"),
    "lcp": (str, "auto", "contact solver: auto, bpp or pgs"),
    "allow_coarse_dt": (bool, False, "accept speed * dt above the grid spacing"),
    "steady_convective": (bool, False, "add the steady convective response"),
    "alpha": ((int, float), 30.0, "Rayleigh alpha, 1/s"),
    "beta": ((int, float), 1e-4, "Rayleigh beta, s"),
    "damping_form": (str, "paper", "damping form: paper or relative"),
    "rolling_radius": ((int, float, type(None)), None, "rolling radius, m"),
    "grid_mm": (
        (int, float, type(None)),
        None,
        "regular contact grid spacing, mm (none: FE nodes)",
    ),
    "converged": (
        bool,
        False,
        "the converged configuration: grid_mm and tread of RunOptions.converged where "
        "the spec does not give them; its roads 2D maps",
    ),
}
_CHOICES = {
    "engine": ("recursive", "direct", "table"),
    "dt": ("auto",),
    "tread": ("auto", "winkler", "halfspace", "layer", "none", "viscoelastic"),
    "tread_spread": ("low", "nominal", "high"),
    "lcp": ("auto", "bpp", "pgs"),
    "damping_form": ("paper", "relative"),
}


class SpecError(ValueError):
    """A sweep spec that cannot be run; the message names the key and what is expected."""


@dataclass(frozen=True)
class Case:
    """One simulation of a sweep: its index along every axis and its values."""

    #: index along (tyre, load, speed, road, seed)
    index: tuple[int, int, int, int, int]
    tyre: str
    #: static load, N (None: the basis' own load, or the default for an unloaded basis)
    load_n: float | None
    speed_kmh: float
    #: the road spec as given in the spec
    road: str
    #: the seed (None: no seed axis)
    seed: int | None
    #: the road spec the case runs (seed put in), None when the seed does not apply
    road_spec: str | None

    @property
    def label(self) -> str:
        """A short human-readable name of the case."""
        load = "" if self.load_n is None else f", {self.load_n:g} N"
        seed = "" if self.seed is None else f", seed {self.seed}"
        return f"{self.tyre}{load}, {self.speed_kmh:g} km/h, {self.road}{seed}"


@dataclass(frozen=True)
class SweepSpec:
    """A checked sweep spec (:func:`load_spec`).

    Attributes
    ----------
    tyre, road : tuple of str
        Tyre and road specs (files resolved against the spec file's folder).
    load_n : tuple of float or None
        Static loads, N; ``(None,)`` when not swept.
    speed_kmh : tuple of float
        Speeds, km/h.
    seed : tuple of int or None
        Road seeds; ``(None,)`` when not swept.
    options : dict
        Fixed options (units in the keys, module docstring).
    keep : tuple of str
        What is kept of each case (:data:`KEEP`).
    """

    tyre: tuple[str, ...]
    load_n: tuple[float | None, ...]
    speed_kmh: tuple[float, ...]
    road: tuple[str, ...]
    seed: tuple[int | None, ...]
    options: dict[str, Any] = field(default_factory=dict)
    keep: tuple[str, ...] = ("summary", "spectra")

    @property
    def shape(self) -> tuple[int, int, int, int, int]:
        """Cases along (tyre, load, speed, road, seed)."""
        return tuple(len(getattr(self, k)) for k in AXES)  # type: ignore[return-value]

    @property
    def n_cases(self) -> int:
        """Number of cases (product of :attr:`shape`)."""
        return math.prod(self.shape)

    def to_dict(self) -> dict[str, Any]:
        """The spec as a plain JSON-safe dict (the ``[sweep]`` table, every default filled)."""
        out: dict[str, Any] = {k: list(getattr(self, k)) for k in AXES}
        out.update(self.options)
        out["keep"] = list(self.keep)
        return out

    def to_json(self) -> str:
        """Canonical JSON of :meth:`to_dict` (sorted keys): stored in the result."""
        return json.dumps(self.to_dict(), sort_keys=True)

    @property
    def digest(self) -> str:
        """SHA-256 of :meth:`to_json`: a store is resumed only by the same spec."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()

    def cases(self) -> Iterator[Case]:
        """Every case, in C order over (tyre, load, speed, road, seed)."""
        for idx in itertools.product(*(range(n) for n in self.shape)):
            it, il, iv, ir, iseed = idx
            road, seed = self.road[ir], self.seed[iseed]
            yield Case(
                index=idx,
                tyre=self.tyre[it],
                load_n=self.load_n[il],
                speed_kmh=self.speed_kmh[iv],
                road=road,
                seed=seed,
                road_spec=seeded_road(road, seed, first=iseed == 0),
            )


def seeded_road(road: str, seed: int | None, *, first: bool = True) -> str | None:
    """The road spec a case runs: ``road`` with ``seed=`` put in for a synthesised road.

    A road that takes no seed (flat, a file, a curated name) is the same for every seed:
    it runs once, at the first seed (``first``), and ``None`` marks the other slots.
    """
    if seed is None:
        return road
    kind, sep, body = road.partition(":")
    if kind.strip() in SYNTHESISED_ROADS:
        return f"{road},seed={seed}" if sep and body.strip() else f"{kind}:seed={seed}"
    return road if first else None


def _as_list(key: str, value: Any, kind: type | tuple[type, ...], what: str) -> list:
    items = value if isinstance(value, list) else [value]
    if not items:
        raise SpecError(f"sweep spec: {key} is an empty list: give at least one {what}")
    for v in items:
        if isinstance(v, bool) or not isinstance(v, kind):
            raise SpecError(
                f"sweep spec: {key} must be a {what} or a list of them, got {v!r} "
                f"({type(v).__name__})"
            )
    if len(set(map(repr, items))) != len(items):
        raise SpecError(f"sweep spec: {key} lists a value twice: {items}")
    return items


def _resolve_file(spec: str, base: Path | None) -> str:
    """A relative file spec (with an optional ``:options`` tail) against the spec's folder;
    builtin names, curated names and road specs are left as they are."""
    if base is None or spec.startswith("builtin:"):
        return spec
    path, sep, opts = spec.partition(":")
    cand = base / path
    if not os.path.isabs(path) and cand.exists():
        return str(cand.resolve()) + sep + opts
    return spec


def _unknown(key: str) -> SpecError:
    known = list(AXES) + list(_OPTIONS) + ["keep"]
    near = difflib.get_close_matches(key, known, n=1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    return SpecError(f"sweep spec: unknown key {key!r}{hint}; known keys: {', '.join(known)}")


def load_spec(
    spec: str | os.PathLike | Mapping[str, Any] | SweepSpec,
) -> SweepSpec:
    """Read and check a sweep spec.

    Parameters
    ----------
    spec : path, dict or SweepSpec
        A TOML file with a ``[sweep]`` table, a dict holding that table (``{"sweep":
        {...}}``) or the table itself, or a checked spec (returned unchanged). Keys may be
        written with dashes (``tread-modulus-mpa``).

    Returns
    -------
    SweepSpec

    Raises
    ------
    SpecError
        For an unreadable file, an unknown key, a missing ``tyre``/``speed_kmh``/``road``/
        ``duration``, a value of the wrong type or out of range, or a road that fixes its
        own ``seed=`` while seeds are swept.
    """
    if isinstance(spec, SweepSpec):
        return spec
    base = None
    if isinstance(spec, str | os.PathLike):
        path = Path(spec)
        if not path.is_file():
            raise SpecError(f"sweep spec {str(path)!r} does not exist (expected a TOML file)")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise SpecError(f"sweep spec {str(path)!r} is not valid TOML: {exc}") from None
        base = path.resolve().parent
    elif isinstance(spec, Mapping):
        data = dict(spec)
    else:
        raise SpecError(f"a sweep spec is a TOML file or a dict, got a {type(spec).__name__}")
    if "sweep" in data:
        extra = sorted(set(data) - {"sweep"})
        if extra:
            raise SpecError(f"sweep spec: only a [sweep] table is read, found also {extra}")
        data = data["sweep"]
    else:
        tables = [str(k) for k, v in data.items() if isinstance(v, Mapping)]
        if tables:
            # a table by another name ([sweeep]): matched against the table names, not
            # against the keys inside the table (which suggested 'seed')
            near = difflib.get_close_matches(tables[0], TABLES, n=1)
            hint = f" (did you mean [{near[0]}]?)" if near else ""
            raise SpecError(
                f"sweep spec: unknown table [{tables[0]}]{hint}; a spec is one [sweep] table "
                "of keys"
            )
    if not isinstance(data, Mapping):
        raise SpecError("sweep spec: [sweep] must be a table of keys")
    table = {str(k).replace("-", "_"): v for k, v in data.items()}
    for key in table:
        if key not in AXES and key not in _OPTIONS and key != "keep":
            raise _unknown(key)
    for key in ("tyre", "speed_kmh", "road", "duration"):
        if key not in table:
            raise SpecError(f"sweep spec: {key!r} is required")

    tyres = [_resolve_file(t, base) for t in _as_list("tyre", table["tyre"], str, "tyre spec")]
    roads = [_resolve_file(r, base) for r in _as_list("road", table["road"], str, "road spec")]
    speeds = [float(v) for v in _as_list("speed_kmh", table["speed_kmh"], (int, float), "speed")]
    for v in speeds:
        if not (math.isfinite(v) and v >= 0):
            raise SpecError(f"sweep spec: speed_kmh must be finite and >= 0 km/h, got {v}")
    loads: list[float | None] = [None]
    if "load_n" in table:
        loads = [float(v) for v in _as_list("load_n", table["load_n"], (int, float), "load")]
        for v in loads:
            if not (math.isfinite(v) and v > 0):
                raise SpecError(f"sweep spec: load_n must be a positive load in N, got {v}")
    seeds: list[int | None] = [None]
    if "seed" in table:
        seeds = _as_list("seed", table["seed"], int, "non-negative integer seed")
        if any(s < 0 for s in seeds):
            raise SpecError(f"sweep spec: seeds must be non-negative integers, got {seeds}")
        for r in roads:
            kind, _, body = r.partition(":")
            if kind in SYNTHESISED_ROADS and "seed=" in body.replace(" ", ""):
                raise SpecError(
                    f"sweep spec: road {r!r} fixes its own seed= while seed is swept: remove "
                    "seed= from the road or the seed list"
                )

    options: dict[str, Any] = {}
    for key, (kind, default, what) in _OPTIONS.items():
        v = table.get(key, default)
        if v is None and key == "duration":
            raise SpecError("sweep spec: 'duration' is required")
        if (isinstance(v, bool) and kind is not bool) or not isinstance(v, kind):
            raise SpecError(f"sweep spec: {key} ({what}) got {v!r} ({type(v).__name__})")
        if key in _CHOICES and (key != "dt" or isinstance(v, str)) and v not in _CHOICES[key]:
            raise SpecError(
                f"sweep spec: {key} must be one of {', '.join(_CHOICES[key])}, got {v!r}"
            )
        if isinstance(v, float | int) and not isinstance(v, bool):
            if not math.isfinite(v) or (v <= 0 and key not in ("alpha", "beta")) or v < 0:
                raise SpecError(f"sweep spec: {key} ({what}) must be finite and > 0, got {v!r}")
            v = int(v) if key == "history" else float(v)
        options[key] = v
    if options["converged"]:
        _converged(options, table, roads)
    if "tread_spread" in table and options["tread"] != "viscoelastic":
        raise SpecError(
            f"sweep spec: tread_spread applies to tread = 'viscoelastic' only (this spec's "
            f"tread is {options['tread']!r}): set tread = 'viscoelastic' or drop it"
        )
    if "tread_modulus_mpa" in table and options["tread"] in ("none", "viscoelastic"):
        raise SpecError(
            f"sweep spec: tread_modulus_mpa is the modulus of an elastic tread; tread = "
            f"{options['tread']!r} has none (the compound's spread: tread_spread): drop it"
        )
    if options["dt"] == "auto":
        from ..contact import auto_dt

        # one time axis for every case: simulate's default at the sweep's highest speed
        # (on a regular grid its grid rule, as simulate's: contact.grid_auto_dt)
        vmax = max(speeds) / 3.6
        options["dt"] = auto_dt(vmax)
        if options.get("grid_mm") is not None and vmax > 0:
            from ..contact import grid_auto_dt

            visco = options["tread"] == "viscoelastic"
            h = float(options["grid_mm"]) * 1e-3
            options["dt"] = grid_auto_dt(vmax, h, whole_cells=visco)
    if options["duration"] < options["dt"]:
        raise SpecError(
            f"sweep spec: duration {options['duration']} s is shorter than one step dt = "
            f"{options['dt']} s"
        )

    keep = _as_list("keep", table.get("keep", ["summary", "spectra"]), str, "keep item")
    for k in keep:
        if k not in KEEP:
            raise SpecError(f"sweep spec: keep items are {', '.join(KEEP)}, got {k!r}")
    return SweepSpec(
        tyre=tuple(tyres),
        load_n=tuple(loads),
        speed_kmh=tuple(speeds),
        road=tuple(roads),
        seed=tuple(seeds),
        options=options,
        keep=tuple(k for k in KEEP if k in keep),
    )


def _converged(options: dict[str, Any], table: Mapping, roads: list[str]) -> None:
    """``converged = true``: the grid and tread of
    :meth:`~contactsim.options.RunOptions.converged` where the spec does not give them, and
    a refusal of a 1D curated road that has a 2D map (the grid would read it laterally
    uniform)."""
    from ..options import CONVERGED_GRID_MM
    from ..roads import map_of

    if "grid_mm" not in table:
        options["grid_mm"] = CONVERGED_GRID_MM
    if "tread" not in table:
        options["tread"] = "viscoelastic"
    for r in roads:
        if map_of(r):
            raise SpecError(
                f"sweep spec: converged = true runs a regular grid, which reads road {r!r} "
                f"laterally uniform; give its 2D map, road = {map_of(r)!r}"
            )


def run_options(options: dict[str, Any], load_n: float | None = None) -> RunOptions:  # noqa: F821
    """The :class:`~contactsim.options.RunOptions` of a case: the spec's fixed options
    (units in their keys, converted here once) and the case's load (N; None: the basis'
    own, or :data:`contactsim.options.DEFAULT_LOAD_N` for an unloaded basis)."""
    from ..options import RunOptions

    kw = {
        "duration": float(options["duration"]),
        "dt": options["dt"],
        "engine": options["engine"],
        "history": options["history"],
        "tread": options["tread"],
        "tread_spread": options["tread_spread"],
        "tread_modulus": float(options["tread_modulus_mpa"]) * 1e6,
        "tread_thickness": float(options["tread_thickness_mm"]) * 1e-3,
        "lcp": options["lcp"],
        "allow_coarse_dt": bool(options["allow_coarse_dt"]),
        "load": load_n,
        "grid_mm": options.get("grid_mm"),
        "chunk": 1000,
    }
    return RunOptions.from_keywords(**kw)
