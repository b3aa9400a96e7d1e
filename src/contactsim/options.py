"""What a run is asked for: small frozen option groups that validate themselves.

Every number carries its unit in its field name (``duration_s``, ``modulus_Pa``,
``spacing_mm``); every choice is checked against its admissible values on construction, so
a :class:`RunOptions` that exists is a valid request. :func:`contactsim.contact.prepare_run`
resolves it (``"auto"`` time step, the axle model, the load of an unloaded basis) into the
:class:`~contactsim.results.RunParams` that the result file keeps.

The command line, the sweep spec and the paper study each build one :class:`RunOptions`
(their unit conversions done there, once); :func:`contactsim.simulate` takes the flat
keywords of earlier releases and builds one with :meth:`RunOptions.from_keywords`.

Groups: :class:`StepOptions` (duration, time step and its guards), :class:`TreadOptions`,
:class:`TyreOptions` (damping, rolling radius, residual flexibility, steady convective
load, eigen cache), :class:`AxleOptions`, :class:`StartOptions`, :class:`LoadOptions`,
:class:`LCPOptions`, :class:`EngineOptions`, :class:`GridOptions` (the contact grid: the FE
nodes or a regular grid) and :class:`OutputOptions`.
"""

from __future__ import annotations

import difflib
import math
import numbers
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from ._config import (
    DEFAULT_LOAD_N,
    DEFAULT_TREAD_MODULUS,
    DEFAULT_TREAD_THICKNESS,
)

__all__ = [
    "AXLES",
    "ENGINES",
    "GRIDS",
    "LCP_METHODS",
    "PRECISIONS",
    "STARTS",
    "TREADS",
    "TREAD_COMPOUNDS",
    "TREAD_SPREADS",
    "AxleOptions",
    "CheckOptions",
    "EngineOptions",
    "GridOptions",
    "LCPOptions",
    "LoadOptions",
    "OutputOptions",
    "RunOptions",
    "StartOptions",
    "StepOptions",
    "TreadOptions",
    "TyreOptions",
    "CONVERGED_GRID_MM",
    "DEFAULT_LOAD_N",
    "NODES_LCP_TOL",
    "REGULAR_LCP_TOL",
    "ImplausibleInputError",
    "check_plausible",
    "plausibility_rules",
]

#: contact engines: exact FOH recursion, on-demand convolution, stored Green's function table
ENGINES = ("recursive", "direct", "table")
#: storage and arithmetic of the recursive engine's factors L, R ("single": float32)
PRECISIONS = ("single", "double")
#: initial states (docs/start.md)
STARTS = ("rolling", "static", "ramp")
#: axle models (docs/axle.md); None resolves to "suspension" when the model carries its rim
#: participation, else "fixed"
AXLES = ("suspension", "fixed")
#: tread compliance models ("viscoelastic": the regular grid's layer as a Prony series,
#: docs/tread.md)
TREADS = ("auto", "winkler", "halfspace", "layer", "none", "viscoelastic")
#: tread compounds of ``tread="viscoelastic"`` (package data ``data/tread/<name>.json``)
TREAD_COMPOUNDS = ("standard-tread-20c",)
#: parameter sets of a compound: the spread of its published ranges
TREAD_SPREADS = ("low", "nominal", "high")
#: LCP solvers of the FE-node grid
LCP_METHODS = ("auto", "bpp", "pgs")
#: contact grids: the FE contact nodes, or a regular grid over the patch (docs/fine-grid.md)
GRIDS = ("nodes", "regular")
#: LCP solvers of the regular grid: matrix-free projected CG, or pivoting on the dense C
GRID_SOLVERS = ("pcg", "dense")
#: residual flexibility choices besides an explicit (nc, nc) array
RESIDUALS = ("auto", "off")
#: damping forms of the rolling tyre
DAMPING_FORMS = ("paper", "relative")


# --------------------------------------------------------------------------- checks
def _number(
    owner: str,
    name: str,
    v: Any,
    unit: str,
    *,
    low: float | None = 0.0,
    strict: bool = True,
    high: float | None = None,
    whole: bool = False,
    optional: bool = False,
) -> None:
    """TypeError for a value that is not a real (whole) number, ValueError for NaN, an
    infinity or a value out of range; each names ``owner.name`` and the unit."""
    if v is None and optional:
        return
    kind = "a whole number" if whole else "a real number"
    label = _label(owner, name)
    if isinstance(v, bool) or not isinstance(v, numbers.Integral if whole else numbers.Real):
        raise TypeError(f"{label} must be {kind} {unit}, got {type(v).__name__} {v!r}")
    bad = not math.isfinite(v)
    if low is not None:
        bad = bad or (v <= low if strict else v < low)
    if high is not None:
        bad = bad or v > high
    if bad:
        rng = "" if low is None else f" {'>' if strict else '>='} {low:g}"
        if high is not None:
            rng += f" and <= {high:g}"
        raise ValueError(f"{label} must be a finite number{rng} {unit}, got {v!r}")


def _label(owner: str, name: str) -> str:
    """``group.field`` and, where simulate has one, its flat keyword: ``"steps.duration_s
    (duration)"``."""
    kw = _KEYWORD_OF.get((owner, name))
    return f"{owner}.{name}" + (f" ({kw})" if kw else "")


def _choice(owner: str, name: str, v: Any, choices: tuple, what: str, optional=False) -> None:
    if v is None and optional:
        return
    if v not in choices:
        raise ValueError(f"unknown {what} {v!r}: use one of {', '.join(map(str, choices))}")


def _flag(owner: str, name: str, v: Any) -> None:
    if not isinstance(v, bool):
        label = _label(owner, name)
        raise TypeError(f"{label} must be True or False, got {type(v).__name__} {v!r}")


# --------------------------------------------------------------------------- groups
@dataclass(frozen=True)
class StepOptions:
    """Simulated time and time step.

    Parameters
    ----------
    duration_s : float
        Simulated time after the start, s.
    dt_s : float or "auto"
        Time step, s; ``"auto"``: ``min(1e-4 s, 1.1 mm / V)`` on the FE nodes,
        ``min(1e-4 s, 2 mm / V, 2 h / V)`` on a regular grid of spacing ``h``
        (:func:`contactsim.contact.grid_auto_dt`, docs/convergence).
    allow_coarse_dt : bool
        Knowingly let the road move more per step than the FE nodes' spacing (on a regular
        grid: two cells or 2 mm).
    allow_unstable_dt : bool
        Run a dt above the stability limit of the discretised contact system.
    """

    duration_s: float = 0.5
    dt_s: float | str = "auto"
    allow_coarse_dt: bool = False
    allow_unstable_dt: bool = False

    def __post_init__(self) -> None:
        _number("steps", "duration_s", self.duration_s, "in s")
        if isinstance(self.dt_s, str):
            if self.dt_s != "auto":
                raise ValueError(f"dt must be a number in s or 'auto', got {self.dt_s!r}")
        else:
            _number("steps", "dt_s", self.dt_s, "in s")
        _flag("steps", "allow_coarse_dt", self.allow_coarse_dt)
        _flag("steps", "allow_unstable_dt", self.allow_unstable_dt)

    @property
    def auto_dt(self) -> bool:
        """True when the time step is chosen by the run (``dt_s == "auto"``)."""
        return isinstance(self.dt_s, str)


@dataclass(frozen=True)
class TreadOptions:
    """Local tread compliance in series with the structure.

    Parameters
    ----------
    model : {"auto", "winkler", "halfspace", "layer", "none", "viscoelastic"}
        ``"auto"``: a Winkler layer of only the tread the model does not mesh (none for the
        FE tyres, whose tread is meshed; docs/residual.md). On a regular grid the tread is
        the sub-node layer of the grid: ``"auto"`` (elastic, ``modulus_Pa``) or
        ``"viscoelastic"`` (the layer's rubber a Prony series of ``compound`` and
        ``spread``, docs/tread.md; regular grid only).
    modulus_Pa : float
        Tread rubber Young's modulus, Pa (not used by ``"viscoelastic"``).
    thickness_m : float
        Tread rubber thickness, m (FE-node grid).
    k_winkler_N_m3 : float, optional
        Winkler modulus, N/m^3; default ``modulus_Pa / thickness_m``.
    nu : float
        Poisson's ratio of the half-space, layer and grid tread (at most 0.5).
    layer_thickness_m : float, optional
        Thickness of the regular grid's sub-node layer on a rigid base, m; default the FE
        contact nodes' spacing along x (docs/fine-grid.md).
    compound : str
        Tread compound of ``"viscoelastic"`` (:data:`TREAD_COMPOUNDS`).
    spread : {"low", "nominal", "high"}
        Parameter set of the compound (the spread of its published ranges; docs/tread.md).
    """

    model: str = "auto"
    modulus_Pa: float = DEFAULT_TREAD_MODULUS
    thickness_m: float = DEFAULT_TREAD_THICKNESS
    k_winkler_N_m3: float | None = None
    nu: float = 0.5
    layer_thickness_m: float | None = None
    compound: str = TREAD_COMPOUNDS[0]
    spread: str = "nominal"

    def __post_init__(self) -> None:
        _choice("tread", "model", self.model, TREADS, "tread model")
        _number("tread", "modulus_Pa", self.modulus_Pa, "in Pa")
        _number("tread", "thickness_m", self.thickness_m, "in m")
        _number("tread", "k_winkler_N_m3", self.k_winkler_N_m3, "in N/m^3", optional=True)
        _number("tread", "nu", self.nu, "(Poisson's ratio)", low=-1.0, high=0.5)
        _number("tread", "layer_thickness_m", self.layer_thickness_m, "in m", optional=True)
        _choice("tread", "compound", self.compound, TREAD_COMPOUNDS, "tread compound")
        _choice("tread", "spread", self.spread, TREAD_SPREADS, "tread spread")


@dataclass(frozen=True)
class TyreOptions:
    """How the rolling tyre is built from its model.

    Parameters
    ----------
    alpha_1_s, beta_s : float, optional
        Rayleigh damping coefficients, 1/s and s (default the paper's 30 1/s, 1e-4 s).
    damping_form : {"paper", "relative"}, optional
        Damping of the absolute velocity (paper) or of the velocity relative to the
        rotating material.
    rolling_radius_m : float, optional
        Rolling radius, m (default the model's).
    residual : "auto", "off" or (nc, nc) array
        Residual static flexibility of the truncated modes on the contact nodes, m/N:
        ``"auto"`` the model's own, ``"off"`` none, an array that one.
    steady_convective : bool
        Add the steady convective load of the static deformation (beyond the paper).
    cache : bool
        Read and write the on-disk eigen cache.
    """

    alpha_1_s: float | None = None
    beta_s: float | None = None
    damping_form: str | None = None
    rolling_radius_m: float | None = None
    residual: Any = "auto"
    steady_convective: bool = False
    cache: bool = True

    def __post_init__(self) -> None:
        _number("tyre", "alpha_1_s", self.alpha_1_s, "in 1/s", strict=False, optional=True)
        _number("tyre", "beta_s", self.beta_s, "in s", strict=False, optional=True)
        _choice("tyre", "damping_form", self.damping_form, DAMPING_FORMS, "damping form", True)
        _number("tyre", "rolling_radius_m", self.rolling_radius_m, "in m", optional=True)
        if self.residual is None:
            object.__setattr__(self, "residual", "off")
        if isinstance(self.residual, str) and self.residual not in RESIDUALS:
            raise ValueError(
                f"residual must be 'auto', 'off' or an (nc, nc) array (m/N), got {self.residual!r}"
            )
        _flag("tyre", "steady_convective", self.steady_convective)
        _flag("tyre", "cache", self.cache)

    def rolling_kw(self) -> dict[str, Any]:
        """The keywords of ``RollingTyre.from_speed`` that were given (alpha, beta,
        damping_form, rolling_radius)."""
        kw = {
            "alpha": self.alpha_1_s,
            "beta": self.beta_s,
            "damping_form": self.damping_form,
            "rolling_radius": self.rolling_radius_m,
        }
        return {k: v for k, v in kw.items() if v is not None}


@dataclass(frozen=True)
class AxleOptions:
    """The rim's vertical support (docs/axle.md).

    Parameters
    ----------
    model : {None, "suspension", "fixed"}
        ``"suspension"``: the rim moves on a suspension carrying the load; ``"fixed"``: it
        is held at its static height. None: suspension when the model carries its rim
        participation (the shipped and built-in tyres do), else fixed.
    unsprung_mass_kg : float
        Rigid mass moving with the rim besides the tyre, kg.
    stiffness_N_m : float
        Suspension spring rate at the wheel, N/m.
    damping_N_s_m : float
        Suspension damper rate at the wheel, N s/m.
    """

    model: str | None = None
    unsprung_mass_kg: float = 35.0
    stiffness_N_m: float = 25.0e3
    damping_N_s_m: float = 1.5e3

    def __post_init__(self) -> None:
        _choice("axle", "model", self.model, AXLES, "axle", optional=True)
        _number("axle", "unsprung_mass_kg", self.unsprung_mass_kg, "in kg", strict=False)
        _number("axle", "stiffness_N_m", self.stiffness_N_m, "in N/m")
        _number("axle", "damping_N_s_m", self.damping_N_s_m, "in N s/m", strict=False)


@dataclass(frozen=True)
class StartOptions:
    """The initial state and where the run starts on the road (docs/start.md).

    Parameters
    ----------
    kind : {"rolling", "static", "ramp"}
        ``"rolling"``: the end of a run-in over the road upstream; ``"static"``: static
        equilibrium on the road at t = 0; ``"ramp"``: a constant road rate under every node
        (fixed axle).
    run_in_s : float, optional
        Run-in of the rolling start, s (default: the patch's impulse-response decay to 1 %).
    xi0_m : float, optional
        Road coordinate under the vehicle-frame origin at t = 0, m (default: the trailing
        node on the road's start).
    """

    kind: str = "rolling"
    run_in_s: float | None = None
    xi0_m: float | None = None

    def __post_init__(self) -> None:
        _choice("start", "kind", self.kind, STARTS, "start")
        _number("start", "run_in_s", self.run_in_s, "in s", strict=False, optional=True)
        _number("start", "xi0_m", self.xi0_m, "in m", low=None, optional=True)
        if self.run_in_s is not None and self.kind != "rolling":
            raise ValueError(
                f"run_in applies to start='rolling' only (--run-in), not {self.kind!r}"
            )


@dataclass(frozen=True)
class LoadOptions:
    """The static load.

    Parameters
    ----------
    load_N : float, optional
        Static load, N: a loaded basis is pressed to it by moving the road plane, an
        unloaded one from first touch; default the loaded basis' own load, or
        :data:`DEFAULT_LOAD_N` (2750 N, the paper's) for an unloaded one.
    deflection_m : float, optional
        Press-in depth of an unloaded basis beyond first touch at t = 0, m (instead of a
        load).
    """

    load_N: float | None = None
    deflection_m: float | None = None

    def __post_init__(self) -> None:
        _number("load", "load_N", self.load_N, "in N", optional=True)
        _number("load", "deflection_m", self.deflection_m, "in m", optional=True)
        if self.load_N is not None and self.deflection_m is not None:
            raise ValueError("give a load (N) or a deflection (m), not both")

    def for_basis(self, loaded: bool) -> LoadOptions:
        """The load rule, in one place: an unloaded basis given neither a load nor a
        deflection is pressed to :data:`DEFAULT_LOAD_N`; a loaded basis keeps its own load
        unless one is given, and refuses a deflection."""
        if loaded:
            if self.deflection_m is not None:
                raise ValueError(
                    "this tyre is a loaded basis (it carries its static contact force): a "
                    "deflection (--deflection-mm) applies to unloaded bases only; give a load "
                    "(N, --load-n) instead"
                )
            return self
        if self.load_N is None and self.deflection_m is None:
            return replace(self, load_N=DEFAULT_LOAD_N)
        return self


#: LCP tolerance on the FE contact nodes (relative natural residual): the direct solvers
#: reach round-off in a few pivots, so they are asked for it
NODES_LCP_TOL = 1e-12
#: LCP tolerance on a regular grid: its projected CG pays for every decade (1 mm: 53
#: against 32 CG iterations a step at 1e-10 and 1e-6) and 1e-6 moves the total force by
#: less than 1e-4 of its std and no 1/3-octave band by 0.01 dB (converged configuration,
#: benchmarks/lcp_tolerance.py, docs/convergence/lcp-tolerance.md)
REGULAR_LCP_TOL = 1e-6


@dataclass(frozen=True)
class LCPOptions:
    """The non-penetration solve of every step.

    Parameters
    ----------
    method : {"auto", "bpp", "pgs"}
        Solver on the FE nodes (:mod:`contactsim.contact._lcp`).
    tol : float, optional
        Relative tolerance of the natural residual ``max |min(C_ii f_i, w_i)| / max|q|``;
        None (default): :data:`NODES_LCP_TOL` on the FE contact nodes,
        :data:`REGULAR_LCP_TOL` on a regular grid (:meth:`tol_for`). A regular grid floors
        a given value at 1e-10 (the FFT products' round-off).
    max_iter : int, optional
        Iteration cap (pivoting iterations, Gauss-Seidel sweeps or CG iterations).
    """

    method: str = "auto"
    tol: float | None = None
    max_iter: int | None = None

    def __post_init__(self) -> None:
        _choice("lcp", "method", self.method, LCP_METHODS, "lcp method")
        _number("lcp", "tol", self.tol, "(relative)", optional=True)
        _number("lcp", "max_iter", self.max_iter, "of iterations", whole=True, optional=True)

    def tol_for(self, kind: str) -> float:
        """The tolerance a grid of ``kind`` ("nodes" or "regular") solves to: the given
        one (floored at 1e-10 on a regular grid), else that grid's default."""
        if kind == "regular":
            return REGULAR_LCP_TOL if self.tol is None else max(float(self.tol), 1e-10)
        return NODES_LCP_TOL if self.tol is None else float(self.tol)


@dataclass(frozen=True)
class EngineOptions:
    """How the structure's response is stepped.

    Parameters
    ----------
    kind : {"recursive", "direct", "table"}
        Exact FOH recursion of the modal states, on-demand convolution (Eq. 26), or a
        stored Green's function table.
    precision : {"double", "single"}
        Storage of the recursive engine's factors L and R.
    history_steps : int, optional
        Convolution length of direct/table, steps (default the whole run).
    chunk_steps : int
        Steps per compiled call (the road is sampled per chunk: bounded memory).
    """

    kind: str = "recursive"
    precision: str = "double"
    history_steps: int | None = None
    chunk_steps: int = 500

    def __post_init__(self) -> None:
        _choice("engine", "kind", self.kind, ENGINES, "engine")
        _choice("engine", "precision", self.precision, PRECISIONS, "precision")
        _number("engine", "history_steps", self.history_steps, "of steps", whole=True,
                optional=True)  # fmt: skip
        if not (isinstance(self.chunk_steps, int) and self.chunk_steps >= 1):
            raise ValueError(f"chunk must be a positive number of steps, got {self.chunk_steps!r}")


@dataclass(frozen=True)
class GridOptions:
    """The contact grid: the FE contact nodes, or a regular grid over the static patch.

    Parameters
    ----------
    kind : {"nodes", "regular"}
        ``"nodes"``: the model's contact nodes; ``"regular"``: a texture-resolving regular
        grid of ``spacing_mm`` interpolated from them, matrix-free (docs/fine-grid.md).
    spacing_mm : float, optional
        Grid spacing of the regular grid, mm (required there).
    margin_mm : float
        Margin of the regular grid around the static patch, mm.
    solver : {"pcg", "dense"}
        LCP of the regular grid: matrix-free projected CG, or pivoting on the dense C
        (grids of a few thousand cells, for comparison).
    precondition : bool
        Woodbury-precondition the projected CG (off: it halves the iterations but not the
        time on builtin:fe3d).
    """

    kind: str = "nodes"
    spacing_mm: float | None = None
    margin_mm: float = 5.0
    solver: str = "pcg"
    precondition: bool = False

    def __post_init__(self) -> None:
        _choice("grid", "kind", self.kind, GRIDS, "contact grid")
        _number("grid", "spacing_mm", self.spacing_mm, "in mm", optional=True)
        _number("grid", "margin_mm", self.margin_mm, "in mm", strict=False)
        _choice("grid", "solver", self.solver, GRID_SOLVERS, "grid solver")
        _flag("grid", "precondition", self.precondition)
        if self.kind == "regular" and self.spacing_mm is None:
            raise ValueError("a regular contact grid needs its spacing_mm (--grid-mm)")
        if self.kind == "nodes" and self.spacing_mm is not None:
            raise ValueError(
                "spacing_mm applies to a regular grid: use GridOptions.regular(spacing_mm)"
            )

    @classmethod
    def regular(cls, spacing_mm: float, **kw: Any) -> GridOptions:
        """A regular grid of ``spacing_mm`` (mm)."""
        return cls(kind="regular", spacing_mm=spacing_mm, **kw)

    @property
    def is_regular(self) -> bool:
        """True for a regular grid."""
        return self.kind == "regular"


@dataclass(frozen=True)
class OutputOptions:
    """What the result keeps of the contact field (the series keep every step).

    Parameters
    ----------
    node_frames : int, optional
        Most steps whose per-node force and displacement the result keeps (evenly spaced,
        the first and last among them). None: every step on the FE nodes, and
        :data:`REGULAR_FRAMES` on a regular grid (whose 16,000 cells at 1 mm over 10,000
        steps would need 1.3 GB each).
    frame_memory_bytes : int
        Most memory those frames may take on a regular grid, bytes (fewer frames then).
    """

    node_frames: int | None = None
    frame_memory_bytes: int = 256 * 1024**2

    def __post_init__(self) -> None:
        _number("output", "node_frames", self.node_frames, "of steps", whole=True, low=1.0,
                strict=False, optional=True)  # fmt: skip
        _number("output", "frame_memory_bytes", self.frame_memory_bytes, "bytes", whole=True)


#: node frames a regular grid's result keeps by default
REGULAR_FRAMES = 200

#: contact grid spacing of the converged configuration (:meth:`RunOptions.converged`), mm:
#: the spacing the convergence study justifies (docs/convergence/converged.md): 1 mm is
#: within 0.9 dB of 0.5 mm in every band to 6.3 kHz; 2 mm is not within 1 dB of 1 mm in
#: every trusted band of the main job (63 Hz: 1.6 dB)
CONVERGED_GRID_MM = 1.0


@dataclass(frozen=True)
class CheckOptions:
    """The plausibility checks of the physical inputs (:func:`check_plausible` and the
    rules below it).

    Parameters
    ----------
    allow_implausible : bool
        Run an input that the rules refuse as a likely unit slip (a load of 2.75 N on a
        basis linearised at 2750 N, a 300 m rolling radius, a 1 km step); the run still
        warns.
    """

    allow_implausible: bool = False

    def __post_init__(self) -> None:
        _flag("checks", "allow_implausible", self.allow_implausible)


#: simulate()'s flat keywords of earlier releases -> (group, field)
KEYWORDS: dict[str, tuple[str, str]] = {
    "duration": ("steps", "duration_s"),
    "dt": ("steps", "dt_s"),
    "allow_coarse_dt": ("steps", "allow_coarse_dt"),
    "allow_unstable_dt": ("steps", "allow_unstable_dt"),
    "tread": ("tread", "model"),
    "tread_modulus": ("tread", "modulus_Pa"),
    "tread_thickness": ("tread", "thickness_m"),
    "k_winkler": ("tread", "k_winkler_N_m3"),
    "nu": ("tread", "nu"),
    "layer_thickness": ("tread", "layer_thickness_m"),
    "tread_compound": ("tread", "compound"),
    "tread_spread": ("tread", "spread"),
    "alpha": ("tyre", "alpha_1_s"),
    "beta": ("tyre", "beta_s"),
    "damping_form": ("tyre", "damping_form"),
    "rolling_radius": ("tyre", "rolling_radius_m"),
    "residual": ("tyre", "residual"),
    "steady_convective": ("tyre", "steady_convective"),
    "cache": ("tyre", "cache"),
    "axle": ("axle", "model"),
    "unsprung_mass": ("axle", "unsprung_mass_kg"),
    "suspension_stiffness": ("axle", "stiffness_N_m"),
    "suspension_damping": ("axle", "damping_N_s_m"),
    "start": ("start", "kind"),
    "run_in": ("start", "run_in_s"),
    "xi0": ("start", "xi0_m"),
    "load": ("load", "load_N"),
    "deflection": ("load", "deflection_m"),
    "lcp": ("lcp", "method"),
    "lcp_tol": ("lcp", "tol"),
    "lcp_max_iter": ("lcp", "max_iter"),
    "engine": ("engine", "kind"),
    "precision": ("engine", "precision"),
    "history": ("engine", "history_steps"),
    "chunk": ("engine", "chunk_steps"),
    "grid_mm": ("grid", "spacing_mm"),
    "margin_mm": ("grid", "margin_mm"),
    "solver": ("grid", "solver"),
    "precondition": ("grid", "precondition"),
    "node_frames": ("output", "node_frames"),
    "allow_implausible": ("checks", "allow_implausible"),
}

#: (group, field) -> simulate's flat keyword, for the messages
_KEYWORD_OF = {gf: k for k, gf in KEYWORDS.items()}

_GROUPS = {
    "steps": StepOptions,
    "tread": TreadOptions,
    "tyre": TyreOptions,
    "axle": AxleOptions,
    "start": StartOptions,
    "load": LoadOptions,
    "lcp": LCPOptions,
    "engine": EngineOptions,
    "grid": GridOptions,
    "output": OutputOptions,
    "checks": CheckOptions,
}


@dataclass(frozen=True)
class RunOptions:
    """Everything a run is asked for, in typed groups (module docstring).

    Build it from the groups (``RunOptions(steps=StepOptions(duration_s=0.05))``), from
    simulate's flat keywords (:meth:`from_keywords`) or change one field of a group with
    :meth:`with_`. ``RunOptions()`` is the main job's request on the FE nodes.
    """

    steps: StepOptions = field(default_factory=StepOptions)
    tread: TreadOptions = field(default_factory=TreadOptions)
    tyre: TyreOptions = field(default_factory=TyreOptions)
    axle: AxleOptions = field(default_factory=AxleOptions)
    start: StartOptions = field(default_factory=StartOptions)
    load: LoadOptions = field(default_factory=LoadOptions)
    lcp: LCPOptions = field(default_factory=LCPOptions)
    engine: EngineOptions = field(default_factory=EngineOptions)
    grid: GridOptions = field(default_factory=GridOptions)
    output: OutputOptions = field(default_factory=OutputOptions)
    checks: CheckOptions = field(default_factory=CheckOptions)

    def __post_init__(self) -> None:
        for name, cls in _GROUPS.items():
            v = getattr(self, name)
            if not isinstance(v, cls):
                raise TypeError(
                    f"RunOptions.{name} must be a {cls.__name__}, got {type(v).__name__}"
                )
        if self.start.kind == "ramp" and self.axle.model == "suspension":
            raise ValueError(
                "start='ramp' runs a fixed axle only: use start='rolling' or 'static', or "
                "axle='fixed'"
            )

    @classmethod
    def from_keywords(cls, **keywords: Any) -> RunOptions:
        """Options from simulate's flat keywords (``duration``, ``dt``, ``tread_modulus``,
        ``grid_mm``, ``alpha``, ...; :data:`KEYWORDS` maps each to its group and field).
        ``grid_mm`` makes the grid regular. TypeError for an unknown keyword, naming the
        closest known one."""
        groups: dict[str, dict[str, Any]] = {g: {} for g in _GROUPS}
        for key, v in keywords.items():
            if key not in KEYWORDS:
                close = difflib.get_close_matches(key, KEYWORDS, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise TypeError(f"unknown run option {key!r}{hint}")
            g, f = KEYWORDS[key]
            groups[g][f] = v
        if groups["grid"].get("spacing_mm") is not None:
            groups["grid"]["kind"] = "regular"
        else:
            groups["grid"].pop("spacing_mm", None)
        return cls(**{g: _GROUPS[g](**kw) for g, kw in groups.items()})

    def with_(self, **changes: Any) -> RunOptions:
        """A copy with fields changed by their flat keyword (as :meth:`from_keywords`)."""
        groups: dict[str, dict[str, Any]] = {}
        for key, v in changes.items():
            if key not in KEYWORDS:
                close = difflib.get_close_matches(key, KEYWORDS, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise TypeError(f"unknown run option {key!r}{hint}")
            g, f = KEYWORDS[key]
            groups.setdefault(g, {})[f] = v
        if "grid" in groups and "spacing_mm" in groups["grid"]:
            sp = groups["grid"]["spacing_mm"]
            groups["grid"]["kind"] = "nodes" if sp is None else "regular"
        return replace(self, **{g: replace(getattr(self, g), **kw) for g, kw in groups.items()})

    def converged(self, spacing_mm: float | None = None) -> RunOptions:
        """These options on the converged configuration of the convergence study
        (docs/convergence/converged.md): a regular contact grid of ``spacing_mm`` (mm,
        default :data:`CONVERGED_GRID_MM`) and the viscoelastic tread (its compound spread
        kept), the rest unchanged. The road is the caller's: a regular grid should read a
        2D map (:func:`contactsim.roads.map_of` names the curated one of a 1D surface)."""
        sp = CONVERGED_GRID_MM if spacing_mm is None else spacing_mm
        return replace(
            self,
            grid=replace(self.grid, kind="regular", spacing_mm=sp),
            tread=replace(self.tread, model="viscoelastic"),
        )

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """``{group: {field: value}}``, JSON- and HDF5-safe (None stays None; an array
        residual is written as "array")."""
        out = {}
        for name in _GROUPS:
            d = asdict(getattr(self, name))
            if name == "tyre" and not isinstance(d["residual"], str):
                d["residual"] = "array"
            out[name] = d
        return out

    @classmethod
    def from_dict(cls, d: dict[str, dict[str, Any]]) -> RunOptions:
        """Inverse of :meth:`to_dict` (unknown groups or fields are ignored: a file written
        by a later release still loads)."""
        groups = {}
        for name, gcls in _GROUPS.items():
            known = {f.name for f in fields(gcls)}
            kw = {k: v for k, v in dict(d.get(name, {})).items() if k in known}
            if name == "tyre" and kw.get("residual") == "array":
                kw["residual"] = "auto"
            groups[name] = gcls(**kw)
        return cls(**groups)


# --------------------------------------------------------------------------- plausibility
class ImplausibleInputError(ValueError):
    """A physical input far outside what a tyre/road run can mean (most often a unit
    slip); the message names the input, the expected range and the option to use."""


#: why each rule's bounds are what they are: (warn range, refuse range, unit, source)
_RULES: dict[str, tuple[tuple[float, float], tuple[float, float], str, str]] = {
    # a loaded basis is linear about its own load: within a factor 1.5 the linearisation
    # holds about as well as the paper's own load steps (2750 -> 4350 N); beyond a factor 4
    # the input is more likely a kN/N slip than a request
    "load_ratio": ((1 / 1.5, 1.5), (0.25, 4.0), "x the basis' own load", "linearisation"),
    # passenger and light-truck tyre loads (ETRTO load indices 60-120: 2.5-14 kN) with
    # margin; below 100 N or above 100 kN no car or truck tyre is meant
    "load_N": ((1e3, 2e4), (100.0, 1e5), "N", "ETRTO load index range"),
    # static deflection of a car tyre is 10-30 mm, 3-10 % of its outer radius
    "deflection_ratio": ((0.0, 0.12), (0.0, 0.3), "x the outer radius", "tyre deflection"),
    # the effective rolling radius is 0.93-0.99 x the unloaded outer radius; the outer
    # radius here is seen by the contact nodes, of which a loaded basis' are flattened by
    # its deflection (the loaded ring: 0.294 m against its 0.300 m rolling radius)
    "rolling_radius_ratio": ((0.85, 1.1), (0.5, 1.5), "x the outer radius", "rolling radius"),
    # car to truck tyres: outer radius 0.25-0.55 m; 0.1-2 m covers scale models to
    # earth-movers; a radius in the hundreds is node coordinates in mm
    "outer_radius_m": ((0.15, 0.8), (0.05, 2.0), "m", "tyre sizes (ETRTO)"),
    # road heights under the patch over the run: texture MPD 0.1-3 mm, unevenness and
    # obstacles (a 150 mm curb) within +-0.25 m. A non-flat road of under 2 um rms is most
    # likely a profile in m read as mm: it warns, and is never refused (a tiny amplitude
    # is a legitimate linear-response probe)
    "road_rms_m": ((2e-6, 0.05), (0.0, 0.25), "m rms", "ISO 13473 texture, ISO 8608"),
}


def plausibility_rules() -> dict[str, dict[str, Any]]:
    """The rules of :func:`check_plausible`: ``{name: {"warn": (lo, hi), "refuse": (lo,
    hi), "unit": str, "basis": str}}`` (docs/bad-input.md lists them)."""
    return {
        k: {"warn": w, "refuse": r, "unit": u, "basis": b} for k, (w, r, u, b) in _RULES.items()
    }


def check_plausible(
    rule: str, value: float, what: str, *, allow: bool, hint: str = ""
) -> str | None:
    """Check ``value`` against ``rule`` (:func:`plausibility_rules`).

    Parameters
    ----------
    rule : str
        A key of the rules (``"load_ratio"``, ``"outer_radius_m"``, ...).
    value : float
        The value in the rule's unit.
    what : str
        The input in words, for the message ("load 2.75 N on a basis linearised at
        2750 N").
    allow : bool
        ``checks.allow_implausible``: a refused value only warns.
    hint : str
        What the user probably meant (", kN typed as N?"), appended to the message.

    Returns
    -------
    str or None
        A warning text when the value is outside the warn range (or refused but allowed),
        None when it is plausible.

    Raises
    ------
    ImplausibleInputError
        When the value is outside the refuse range and ``allow`` is False.
    """
    (wlo, whi), (rlo, rhi), unit, _ = _RULES[rule]
    v = float(value)
    if rlo <= v <= rhi and wlo <= v <= whi:
        return None
    refused = not (rlo <= v <= rhi)
    text = (
        f"{what} is {v:.3g} {unit}, outside the {'plausible' if refused else 'usual'} range "
        f"{rlo if refused else wlo:.3g}..{rhi if refused else whi:.3g}{hint}"
    )
    if refused and not allow:
        raise ImplausibleInputError(
            f"{text}: check its unit, or pass allow_implausible=True (--allow-implausible) "
            "to run it anyway"
        )
    return text
