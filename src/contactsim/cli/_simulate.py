"""``contactsim simulate``: roll a tyre over a road, write the result (HDF5, optional .rrd
and figure) and print a summary. Speeds in km/h, deflections in mm; SI inside."""

from __future__ import annotations

import copy
import math
import sys
import time
import warnings

import numpy as np

from .._config import DEFAULT_LOAD_N, DEFAULT_TREAD_MODULUS, DEFAULT_TREAD_THICKNESS, KMH
from ..roads import DEFAULT_ROAD
from ._errors import CLIError
from ._options import flag, given
from ._signals import (
    atomic_output,
    exit_code,
    held_signals,
    install_handlers,
    last_signal,
    outputs_complete,
    run_setup,
)

__all__ = ["register"]

# DEFAULT_ROAD (the curated road of the main job) comes from contactsim.roads, which the
# parser imports anyway for SPEC_HELP: no extra start-up cost.

#: exit status of a run saved after an interrupt (SIGINT/SIGTERM once steps were computed)
EXIT_PARTIAL = 3

EXIT_CODES = (
    "Exit status: 0 the run completed and was saved; 2 a usage or input error (one line on "
    "stderr, nothing computed), or a contact solve that failed (the steps before it are "
    f"saved); {EXIT_PARTIAL} interrupted (Ctrl-C or SIGTERM) after steps were computed: the "
    "steps so far are saved, marked interrupted; 130 (SIGINT) or 143 (SIGTERM) interrupted "
    "before any step was computed (during set-up or before the first step): nothing is "
    "written. A signal once the files are written and checked (the summary, the exit) "
    "changes nothing: one line says the files are complete and the status stays 0 (3 for "
    "a partial run)."
)


def register(subparsers) -> None:
    from ..roads import SPEC_HELP
    from ._common import TYRE_HELP, add_damping_args
    from ._options import number

    p = subparsers.add_parser(
        "simulate",
        help="time-domain contact simulation of a rolling tyre on a road",
        description="Roll a tyre over a road at constant speed and solve the contact each "
        "step (vehicle-fixed frame, M-ALE Green's functions). Writes an HDF5 result "
        "(datasets t, node_force, node_disp, total_force, contact_area, centroid, ...). "
        "Ctrl-C stops the run and saves the steps computed so far (marked interrupted).",
        epilog=EXIT_CODES,
    )
    p.add_argument("--tyre", default="builtin:fe3d", help=TYRE_HELP + " (default builtin:fe3d)")
    p.add_argument("--road", default=DEFAULT_ROAD, help=SPEC_HELP + f" (default {DEFAULT_ROAD})")
    p.add_argument(
        "--speed-kmh",
        type=number("km/h", low=0, strict=False, example="80"),
        default=80.0,
        help="travel speed, km/h (default 80)",
    )
    p.add_argument(
        "--duration",
        type=number("s", low=0, example="0.5"),
        default=0.5,
        help="simulated time, s (default 0.5)",
    )
    p.add_argument(
        "--dt",
        type=number("s", low=0, example="1e-4", auto=True),
        default="auto",
        help="time step, s (default auto: min(1e-4 s, 1.1 mm / speed), 5e-5 s at 80 km/h, "
        "the step that keeps 1/3-octave levels within 1 dB to 1 kHz on texture; on a "
        "regular grid min(1e-4 s, 2 mm / speed, 2 cells / speed), 9e-5 s at 1 mm and "
        "80 km/h, within 0.5 dB of half of it to 2.5 kHz; docs/convergence)",
    )
    p.add_argument(
        "--engine",
        choices=["recursive", "direct", "table"],
        default="recursive",
        help="contact engine (default recursive: exact FOH recursion)",
    )
    p.add_argument(
        "--precision",
        choices=["double", "single"],
        default="double",
        help="storage of the recursive engine's L and R (default double; single: float32, "
        "total force within 1e-6 of its peak-to-peak on the main job)",
    )
    p.add_argument(
        "--history",
        type=number("steps", low=0, integer=True, example="2000"),
        default=None,
        help="convolution length of direct/table, steps (default: whole run)",
    )
    p.add_argument(
        "--tread",
        choices=["auto", "winkler", "halfspace", "layer", "none", "viscoelastic"],
        default="auto",
        help="local tread compliance (default auto: a Winkler layer of the tread thickness "
        "the model does not mesh; none for the FE tyres with their residual flexibility; "
        "viscoelastic: the regular grid's layer as a Prony-series rubber, --grid-mm only, "
        "docs/tread.md)",
    )
    p.add_argument(
        "--tread-spread",
        choices=["low", "nominal", "high"],
        default="nominal",
        help="parameter set of the viscoelastic tread compound within its published ranges "
        "(default nominal; --tread viscoelastic only)",
    )
    p.add_argument(
        "--residual",
        choices=["auto", "off"],
        default="auto",
        help="residual flexibility of the truncated modes (default auto: the model's own, "
        "if it carries one; off: modes only)",
    )
    p.add_argument(
        "--tread-modulus-mpa",
        type=number("MPa", low=0, example="5"),
        default=DEFAULT_TREAD_MODULUS / 1e6,
        help=f"tread rubber Young's modulus, MPa (default {DEFAULT_TREAD_MODULUS / 1e6:g})",
    )
    p.add_argument(
        "--tread-thickness-mm",
        type=number("mm", low=0, example="8"),
        default=DEFAULT_TREAD_THICKNESS * 1e3,
        help=f"tread thickness, mm (default {DEFAULT_TREAD_THICKNESS * 1e3:g}; Winkler k = E/h "
        f"= {DEFAULT_TREAD_MODULUS / DEFAULT_TREAD_THICKNESS:.3g} N/m^3)",
    )
    p.add_argument(
        "--load-n",
        type=number("N", low=0, example="2750"),
        default=None,
        help="prescribed static load, N: the suspension carries it (a loaded basis is "
        "pressed to it by moving the road plane); default the model's static load, "
        f"{DEFAULT_LOAD_N:g} for an unloaded basis",
    )
    # -- moving axle (docs/axle.md) --
    p.add_argument(
        "--axle",
        choices=["suspension", "fixed"],
        default=None,
        help="suspension: the rim moves on a suspension carrying the load (default when the "
        "model carries its rim participation); fixed: the rim held at its static height",
    )
    p.add_argument(
        "--unsprung-mass-kg",
        type=float,
        default=35.0,
        help="rigid mass moving with the rim besides the tyre, kg (default 35)",
    )
    p.add_argument(
        "--suspension-stiffness-n-m",
        type=float,
        default=25e3,
        help="suspension spring rate at the wheel, N/m (default 25000)",
    )
    p.add_argument(
        "--suspension-damping-n-s-m",
        type=float,
        default=1.5e3,
        help="suspension damper rate at the wheel, N s/m (default 1500)",
    )
    p.add_argument(
        "--deflection-mm",
        type=number("mm", low=0, example="10"),
        default=None,
        help="press an unloaded basis onto the road by this deflection, mm",
    )
    p.add_argument(
        "--lcp",
        choices=["auto", "bpp", "pgs"],
        default="auto",
        help="contact solver: principal pivoting (bpp), projected Gauss-Seidel "
        "(pgs) or auto (pgs when diagonally dominant)",
    )
    p.add_argument(
        "--grid",
        choices=GRID_CHOICES,
        default="converged",
        help="contact grid (default converged: the converged configuration of the "
        "convergence study, docs/convergence/converged.md: a regular 1 mm grid over the "
        "patch, the viscoelastic tread and the road's curated 2D map, sma-0-11 -> "
        "sma-0-11-map; --grid-mm, --tread and --road given with it are taken as given; a "
        "tyre whose contact nodes lie on one line, a ring, runs on them. nodes: the FE "
        "contact nodes, a fast preview, the main job in 16 s against 148 s here: its "
        "bands above the node-passing limit, its peak and its contact area are grid "
        "artefacts)",
    )
    p.add_argument(
        "--grid-mm",
        type=number("mm", low=0, example="2"),
        default=None,
        help="the regular grid's spacing, mm (default 1: the converged configuration; "
        "docs/fine-grid.md): matrix-free, the same options, result file and viewer as the "
        "FE nodes, the grid's forces kept at 200 frames",
    )
    p.add_argument(
        "--converged",
        action="store_true",
        help="the converged configuration (the default, --grid converged; kept for "
        "scripts of 0.5, refused with --grid nodes)",
    )
    p.add_argument(
        "--allow-implausible",
        action="store_true",
        help="run inputs that the plausibility checks refuse as likely unit slips (a load "
        "far from the basis' own, a rolling radius far from the tyre's, a road in the wrong "
        "unit; docs/bad-input.md); they still warn",
    )
    p.add_argument(
        "--allow-coarse-dt",
        action="store_true",
        help="accept a step in which the road moves more than the FE contact nodes' "
        "spacing (on a regular grid: more than two cells or 2 mm)",
    )
    # -- issue 10: start and time-step stability --
    p.add_argument(
        "--start",
        choices=["rolling", "static", "ramp"],
        default=None,
        help="initial state: rolling (default; the end of a run-in over the road upstream "
        "from a static start, docs/start.md), static (static equilibrium on the road at "
        "t = 0, the former default) or ramp (the road's height and rate under every node; "
        "fixed axle only)",
    )
    p.add_argument(
        "--run-in",
        type=number("s", low=0, strict=False, example="0.02"),
        default=None,
        metavar="S",
        help="run-in of --start rolling, s (default: the decay of the patch's impulse "
        "response to 1 %%; 0 gives the static start)",
    )
    p.add_argument(
        "--allow-unstable-dt",
        action="store_true",
        help="run a --dt above the stability limit of the discretised contact system "
        "(experts; refused by default, naming the largest safe dt)",
    )
    p.add_argument(
        "--steady-convective",
        action="store_true",
        help="add the steady convective load of the static deformation (beyond the paper; "
        "moves the pressure centroid forward with damping); needs a basis",
    )
    p.add_argument("--out", default="run.h5", help="result file (HDF5), default run.h5")
    p.add_argument(
        "--rrd",
        default=None,
        help="Rerun recording (.rrd) to write (default: the --out name with .rrd)",
    )
    p.add_argument("--no-rrd", action="store_true", help="do not write a Rerun recording")
    p.add_argument(
        "--spawn",
        action="store_true",
        help="also open a Rerun viewer and stream the recording to it when the run ends "
        "(needs a display)",
    )
    p.add_argument("--plot", default=None, help="also write a quick figure (png/pdf)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    # eigen cache (issue 12): poles and contact factors stored per tyre, speed and damping
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="solve the eigenproblem even when the eigen cache holds it, and store nothing "
        "(cache: $CONTACTSIM_CACHE_DIR/eigen or ~/.cache/contactsim/eigen)",
    )
    add_damping_args(p)
    p.set_defaults(func=handler)


def _check_outputs(args) -> str | None:
    """Check every output location before any work; return the .rrd path (or None)."""
    from pathlib import Path

    from ._common import check_output_path

    inputs = {"--tyre": args.tyre, "--road": args.road}
    check_output_path(args.out, "--out", inputs=inputs)
    rrd = None
    if not args.no_rrd:
        rrd = args.rrd or str(Path(args.out).with_suffix(".rrd"))
        check_output_path(rrd, "--rrd", inputs=inputs)
        if Path(rrd).resolve() == Path(args.out).resolve():
            raise CLIError(f"--rrd and --out name the same file {args.out}: give --rrd X.rrd")
    if args.plot:
        check_output_path(args.plot, "--plot", inputs=inputs)
    return rrd


#: a lower bound of a --plot figure's size, bytes
_PLOT_NBYTES = 20_000


def _rrd_nbytes(run) -> int:
    """A lower bound of the .rrd's size: its four series (total force, centroid x and y,
    contact area) of float64 values at every step."""
    return 4 * 8 * (run.n_steps + 1)


def _check_space(args, rrd, run) -> None:
    """Refuse a run whose files cannot fit on their devices, once set-up has sized them
    (before the loop)."""
    from ._common import check_free_space

    check_free_space(
        [
            (args.out, run.result_nbytes, "--out"),
            (rrd, _rrd_nbytes(run), "--rrd"),
            (args.plot, _PLOT_NBYTES, "--plot"),
        ]
    )


#: the suspension's options (--axle suspension)
_SUSPENSION = ("unsprung_mass_kg", "suspension_stiffness_n_m", "suspension_damping_n_s_m")


def _names(dests) -> str:
    return "/".join(flag(d) for d in dests)


def _refuse_unused(args) -> None:
    """Refuse an option that the run its other options ask for would not use (an option
    given on the command line is applied or refused, never dropped)."""
    if given(args, "rrd") and args.no_rrd:
        raise CLIError("--rrd FILE names the recording that --no-rrd leaves out: drop one")
    if given(args, "history") and args.engine == "recursive":
        raise CLIError(
            "--history is the convolution length of --engine direct or table; the recursive "
            "engine (this run's) keeps no history: add --engine direct or drop it"
        )
    if given(args, "precision") and args.engine != "recursive":
        raise CLIError(
            f"--precision is the storage of the recursive engine's factors; --engine "
            f"{args.engine} stores none: drop it or use --engine recursive"
        )
    susp = given(args, *_SUSPENSION)
    if susp and (args.axle == "fixed" or args.start == "ramp"):
        why = "--axle fixed" if args.axle == "fixed" else "--start ramp (a fixed axle)"
        raise CLIError(
            f"{_names(susp)} {'sets' if len(susp) == 1 else 'set'} the suspension of "
            f"--axle suspension; this run holds the rim with {why}: drop it"
        )
    regular = args.grid_mm is not None
    if given(args, "lcp") and regular:
        raise CLIError(
            "--lcp chooses the solver on the FE contact nodes; the regular grid of --grid-mm "
            "solves its LCP with its own projected CG: drop it"
        )
    tread = "grid layer" if regular and args.tread == "auto" else args.tread
    if given(args, "tread_modulus_mpa") and tread in ("none", "viscoelastic"):
        why = "has no layer" if tread == "none" else "is the compound's Prony series"
        raise CLIError(
            f"--tread-modulus-mpa is the modulus of an elastic tread; --tread {tread} {why}: "
            "drop it" + ("" if tread == "none" else " (the compound's spread: --tread-spread)")
        )
    if given(args, "tread_thickness_mm") and (regular or tread in ("none", "halfspace")):
        why = (
            "the regular grid's layer is as thick as the FE contact nodes' spacing"
            if regular
            else f"--tread {tread} has no thickness"
        )
        raise CLIError(
            f"--tread-thickness-mm is the layer of --tread auto/winkler/layer on the FE nodes; "
            f"{why}: drop it"
        )


def _refuse_unused_resolved(args, run) -> None:
    """The same, for what the set-up resolved from the tyre (the axle and tread of
    ``auto``, the model's residual flexibility)."""
    options = getattr(run.params, "options", None)
    if options is None:
        return
    susp = given(args, *_SUSPENSION)
    if susp and options.axle.model == "fixed":
        raise CLIError(
            f"{_names(susp)} {'sets' if len(susp) == 1 else 'set'} the suspension; the tyre "
            f"{args.tyre} carries no rim participation, so this run holds the rim fixed "
            "(--axle fixed): drop it"
        )
    if given(args, "tread_modulus_mpa") and options.tread.model == "none":
        raise CLIError(
            f"--tread-modulus-mpa is the modulus of a tread layer; the tyre {args.tyre} meshes "
            "all of its tread, so --tread auto adds none (docs/residual.md): drop it, or add "
            "a layer with --tread winkler"
        )
    system = getattr(run, "system", None)
    if given(args, "residual") and args.residual == "off" and system is not None:
        if getattr(system, "residual", False) is None:
            raise CLIError(
                f"--residual off: the tyre {args.tyre} carries no residual flexibility, so "
                "there is none to turn off: drop it"
            )


#: ``--grid`` choices: the converged configuration (the default) or the FE contact nodes
GRID_CHOICES = ("converged", "nodes")

#: what the FE contact nodes alone run: (dest, the values that need them or None for any
#: given value, what it is)
_NODE_ONLY = (
    ("engine", ("direct", "table"), "the regular grid steps the recursive engine"),
    ("precision", ("single",), "the regular grid keeps its modal factors in float64"),
    ("start", ("ramp",), "the ramp is derived for the FE nodes' road rates"),
    ("steady_convective", None, "its offset lives on the FE nodes' basis"),
    ("deflection_mm", None, "the regular grid is pressed by a load, --load-n"),
    ("tread", ("winkler", "layer", "halfspace", "none"),
     "the regular grid's tread is its own layer, --tread viscoelastic or auto"),
    ("lcp", None, "the regular grid solves its LCP by projected CG"),
    ("history", None, "the convolution engines' length; the regular grid steps the recursive "
     "engine"),
)  # fmt: skip


def _grid_kind(args) -> str:
    """``"converged"`` or ``"nodes"``: the grid this command runs, checked against the
    options that choose it (``--grid``, ``--grid-mm``, ``--converged``)."""
    grid = getattr(args, "grid", "converged")
    if grid == "nodes":
        clash = [o for o in ("grid_mm", "converged") if given(args, o)]
        if clash:
            raise CLIError(
                f"{_names(clash)} {'sets' if len(clash) == 1 else 'set'} a regular grid; "
                "--grid nodes runs the FE contact nodes: drop one"
            )
    return grid


#: the built-in tyres whose contact nodes lie on one line (a ring): the default grid runs
#: them on their nodes (tests check this against ``contact_nodes_span_area``)
LINE_BUILTINS = ("builtin:ring", "builtin:ring-loaded")


def _default_grid(args) -> bool:
    """True when the grid is the default's (no ``--grid``, ``--grid-mm``, ``--converged``)."""
    return _grid_kind(args) == "converged" and not given(args, "grid", "grid_mm", "converged")


def _fallback_to_nodes(args, tyre=None) -> str | None:
    """On the default grid, a tyre whose contact nodes lie on one line (a ring) runs on
    them: sets ``args.grid`` to "nodes" and returns the line that says so (None when the
    grid stays). ``tyre``: the loaded model; None decides from a built-in name alone."""
    if not _default_grid(args):
        return None
    if tyre is None:
        if str(args.tyre) not in LINE_BUILTINS:
            return None
    else:
        from ..contact import contact_nodes_span_area

        if contact_nodes_span_area(tyre):
            return None
    args.grid = "nodes"
    return (
        f"the tyre {args.tyre}'s contact nodes lie on one line (a ring model): a regular "
        "grid interpolates between nodes spread in x and y, so this run is on the FE "
        "contact nodes (--grid nodes); its bands are flagged by their limits as usual"
    )


def _apply_converged(args, defer_node_only: bool = False) -> None:
    """``--grid converged`` (the default) and ``--converged``: the grid, the tread and the
    road of :meth:`RunOptions.converged` and :func:`contactsim.roads.map_of`, each only
    where its own option was not given; the options that run on the FE nodes only are
    refused (not with ``defer_node_only``: a tyre file, whose contact nodes may lie on one
    line, is not loaded yet)."""
    if _grid_kind(args) != "converged":
        return
    from ..options import CONVERGED_GRID_MM
    from ..roads import map_of

    for dest, values, what in () if defer_node_only else _NODE_ONLY:
        v = getattr(args, dest)
        if given(args, dest) and (values is None or v in values):
            shown = flag(dest) if isinstance(v, bool) else f"{flag(dest)} {v}"
            raise CLIError(
                f"{shown} runs on the FE contact nodes only ({what}), and this run is on the "
                "converged regular grid (the default): add --grid nodes (a fast preview) "
                "or drop it"
            )
    if args.grid_mm is None:
        args.grid_mm = CONVERGED_GRID_MM
    if not given(args, "tread"):
        args.tread = "viscoelastic"
    if not given(args, "road") and map_of(args.road):
        args.road = map_of(args.road)


def run_options(args, defer_node_only: bool = False) -> RunOptions:  # noqa: F821
    """The run's options from the command line: the one place where the CLI's units (mm,
    MPa) become the options' SI fields (``defer_node_only``: :func:`_apply_converged`)."""
    from ..options import (
        AxleOptions,
        CheckOptions,
        EngineOptions,
        GridOptions,
        LCPOptions,
        LoadOptions,
        RunOptions,
        StartOptions,
        StepOptions,
        TreadOptions,
        TyreOptions,
    )

    _apply_converged(args, defer_node_only)
    if given(args, "tread_spread") and args.tread != "viscoelastic":
        raise CLIError(
            f"--tread-spread {args.tread_spread} applies to --tread viscoelastic only "
            f"(this run's tread is {args.tread}): add --tread viscoelastic or drop it"
        )
    _refuse_unused(args)
    try:
        return RunOptions(
            steps=StepOptions(
                duration_s=args.duration,
                dt_s=args.dt,
                allow_coarse_dt=bool(args.allow_coarse_dt),
                allow_unstable_dt=bool(args.allow_unstable_dt),
            ),
            tread=TreadOptions(
                model=args.tread,
                modulus_Pa=args.tread_modulus_mpa * 1e6,
                thickness_m=args.tread_thickness_mm * 1e-3,
                spread=args.tread_spread,
            ),
            tyre=TyreOptions(
                alpha_1_s=args.alpha,
                beta_s=args.beta,
                damping_form=args.damping_form,
                rolling_radius_m=args.rolling_radius,
                residual=args.residual,
                steady_convective=bool(args.steady_convective),
                cache=not args.no_cache,
            ),
            axle=AxleOptions(
                model=args.axle,
                unsprung_mass_kg=args.unsprung_mass_kg,
                stiffness_N_m=args.suspension_stiffness_n_m,
                damping_N_s_m=args.suspension_damping_n_s_m,
            ),
            start=StartOptions(kind=args.start or "rolling", run_in_s=args.run_in),
            load=LoadOptions(
                load_N=args.load_n,
                deflection_m=None if args.deflection_mm is None else args.deflection_mm * 1e-3,
            ),
            lcp=LCPOptions(method=args.lcp),
            engine=EngineOptions(
                kind=args.engine, precision=args.precision, history_steps=args.history
            ),
            grid=GridOptions() if args.grid_mm is None else GridOptions.regular(args.grid_mm),
            checks=CheckOptions(allow_implausible=bool(args.allow_implausible)),
        )
    except (TypeError, ValueError) as exc:
        raise CLIError(str(exc)) from None


def _setup(args, phase: list[str]):
    """Everything before the loop (runs in a worker thread; writes no file)."""
    import dataclasses

    from .._models import resolve_model
    from ..contact import load_lcp_kernel, prepare_run

    shown = {"kind": None, "at": 0.0}

    def step(text: str) -> None:
        # each new phase once; a repeated one (the regular grid's static contact, its LCP
        # count) every 5 s
        phase[0] = text
        kind = text.split(":")[0]
        now = time.monotonic()
        if args.no_progress or (kind == shown["kind"] and now - shown["at"] < 5.0):
            return
        shown.update(kind=kind, at=now)
        print(f"contactsim simulate: {text} ...", file=sys.stderr, flush=True)

    # the options are checked before the tyre is loaded (a refusal is one line, before
    # any work); a tyre file on the default grid may still turn out to be a ring, whose
    # contact nodes the regular grid cannot interpolate: it runs on them (and the options
    # that need the FE nodes are refused only once that is known)
    fallback = _fallback_to_nodes(args)
    pending = _default_grid(args) and not str(args.tyre).startswith("builtin:")
    run_options(copy.copy(args), defer_node_only=pending)  # the check alone
    step(f"loading tyre {args.tyre}")
    tyre = resolve_model(args.tyre)
    if pending:
        fallback = _fallback_to_nodes(args, tyre)
    options = run_options(args)
    if fallback is not None and not args.no_progress:
        print(f"contactsim simulate: note: {fallback}", file=sys.stderr, flush=True)
    if not options.grid.is_regular:  # the FE nodes' pivoting LCP (the grid has its own CG)
        step("loading the contact LCP kernel (compiled once, then cached)")
        lcp_s = load_lcp_kernel()
        if lcp_s > 1.0 and not args.no_progress:
            print(
                f"contactsim simulate: LCP kernel compiled in {lcp_s:.1f} s (cached for next runs)",
                file=sys.stderr,
                flush=True,
            )
    bars: list = []

    def run_in_progress(done: int, total: int) -> None:
        if not bars:
            step(f"rolling start: run-in of {total} steps upstream (skip: --start static)")
            bar = None
            if not args.no_progress:
                from tqdm import tqdm

                bar = tqdm(total=total, unit="step", file=sys.stderr, desc="run-in", leave=False)
            bars.append(bar)
        if bars[0] is not None:
            bars[0].update(done - bars[0].n)
            if done >= total:
                bars[0].close()

    try:
        # the set-up's warnings are its notes too: each printed once, below
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            run = prepare_run(
                tyre,
                args.road,
                args.speed_kmh,
                options,
                run_in_progress=run_in_progress,
                on_phase=step,
            )
    except RuntimeError as exc:  # e.g. rolling.UnstablePoleError at a high speed
        raise CLIError(str(exc)) from exc
    _refuse_unused_resolved(args, run)
    run.params = dataclasses.replace(run.params, tyre_spec=str(args.tyre), road_spec=str(args.road))
    args.dt = run.params.dt_s
    said: list[str] = []
    for w in caught:  # through the command's own warning format (and its hints)
        if str(w.message) not in said:
            said.append(str(w.message))
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    for text in run.notes:
        if text not in said:
            said.append(text)
            print(f"contactsim simulate: warning: {text}", file=sys.stderr)
    stab = run.stability
    if stab is not None and not stab.stable:
        print(
            f"contactsim simulate: warning: --dt {args.dt:g} is unstable (step-map spectral "
            f"radius {stab.radius:.4g}); the largest safe dt is {stab.dt_max:.4g} s",
            file=sys.stderr,
        )
    _check_memory(run)
    step(f"loading the {args.engine} kernel (compiled once, then cached)")
    run.load_kernel()
    run.tyre_model = tyre  # for the recording's /tyre/surface
    return run


def _process_age(t_handler: float) -> float:
    """Seconds since this process started (Linux ``/proc``), else since ``t_handler``."""
    import os

    try:
        with open("/proc/self/stat") as f:
            start = int(f.read().rsplit(")", 1)[1].split()[19]) / os.sysconf("SC_CLK_TCK")
        with open("/proc/uptime") as f:
            return float(f.read().split()[0]) - start
    except (OSError, ValueError, IndexError):
        return time.perf_counter() - t_handler


def _too_long(args, exc: BaseException) -> str:
    from ..contact import resolve_dt

    args.dt = resolve_dt(args.dt, args.speed_kmh * KMH)
    n = args.duration / args.dt
    what = str(exc).split(" for an array")[0].replace("Unable to allocate", "needs")
    return (
        f"this run cannot be held in memory ({n:.3g} steps of {args.dt:g} s; {what}): use a "
        "much shorter --duration or a coarser --dt"
    )


def _check_memory(run) -> None:
    """Refuse a run whose result cannot fit in the memory this machine has free."""
    from ._common import available_memory

    need = run.result_nbytes + run.state_nbytes
    free = available_memory()
    if free is not None and need > 0.8 * free:
        p = run.params
        fits = p.duration_s * 0.8 * free / need
        raise CLIError(
            f"this run needs {need / 1024**3:.1f} GiB ({p.n_steps} steps x {p.n_contact} "
            f"contact nodes) but {free / 1024**3:.1f} GiB is free: use --duration "
            f"{fits:.3g} or less, or a coarser --dt"
        )


#: nominal mantissas of the base-10 1/3-octave band centres 10^(k/10)
_NOMINAL = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


def _hz(f: float) -> str:
    """The nominal band label (IEC 61260 / ISO 266) of a band centre: 125, 1.6k."""
    k = round(10 * math.log10(f))
    nominal = _NOMINAL[k % 10] * 10.0 ** (k // 10)
    return f"{nominal / 1e3:g}k" if nominal >= 1e3 else f"{nominal:g}"


def _third_octave_table(bands: dict, per_row: int = 10) -> list[str]:
    """Text lines of the 1/3-octave total-force levels (dB re 1 N), ``per_row`` bands a row,
    each band's convergence marks (``conv``: ok, or the letters of its failing criteria,
    ``contactsim._bands.LETTERS``) under its level and the legend of the marks."""
    from .._bands import CRITERIA, LEGEND, LETTERS

    centres, levels = bands["centre_hz"], bands["level_db"]
    if not centres:
        return ["  1/3-octave force levels: none (the run is too short to resolve a band)"]
    conv = bands.get("converged") or [None] * len(centres)
    marks = [
        "?" if f is None else "".join(LETTERS[c] for c in CRITERIA if not f[c]) or "ok"
        for f in conv
    ]

    lines = [
        f"  1/3-octave total-force levels, dB re 1 N (mean removed; {len(centres)} bands "
        f"resolved, {_hz(centres[0])}..{_hz(centres[-1])} Hz):"
    ]
    for i in range(0, len(centres), per_row):
        row_f = centres[i : i + per_row]
        row_l = levels[i : i + per_row]
        lines.append("    Hz " + "".join(f"{_hz(f):>7}" for f in row_f))
        lines.append("    dB " + "".join("   -inf" if v is None else f"{v:7.1f}" for v in row_l))
        lines.append("  conv " + "".join(f"{m:>7}" for m in marks[i : i + per_row]))
    lines.append(f"  conv: {LEGEND}")
    return lines


def _band_caveat(bands: dict) -> str:
    """The bands converged in all four criteria and each criterion's limit (the highest
    upper band edge its rule admits; the summary's ``third_octave``)."""
    tr = bands.get("trusted_band_hz")
    trusted = "none" if not tr else f"{_hz(tr[0])}..{_hz(tr[1])} Hz"
    names = {"grid": "grid", "dt": "time step", "modes": "modes", "tread": "tread"}

    def limit(v) -> str:
        return "all" if v is None else ("none" if v <= 0 else f"{v:.0f} Hz")

    lims = ", ".join(f"{names[k]} {limit(v)}" for k, v in bands.get("limit_hz", {}).items())
    return (
        f"  trusted (converged in all four): {trusted}; limits (upper band edge): {lims} "
        "(rules and evidence: docs/convergence/index.md; why, per criterion: --json reasons)"
    )


def handler(args) -> int:
    from ..contact import ContactSolveError
    from ._common import emit_json

    t_handler = time.perf_counter()
    if args.deflection_mm is not None and args.load_n is not None:
        raise CLIError("give --load-n or --deflection-mm, not both")
    rrd = _check_outputs(args)
    install_handlers()
    phase = ["starting"]
    try:
        run = run_setup(lambda: _setup(args, phase), command="simulate", phase=lambda: phase[0])
    except (MemoryError, ValueError) as exc:
        # numpy refuses the output arrays of a run far beyond this machine before the
        # memory check can size it: the same advice, one line
        if isinstance(exc, MemoryError) or "Maximum allowed dimension" in str(exc):
            raise CLIError(_too_long(args, exc)) from None
        raise
    _check_space(args, rrd, run)

    bar = None
    if not args.no_progress:
        from tqdm import tqdm

        bar = tqdm(
            total=max(run.n_steps, 1),
            unit="step",
            file=sys.stderr,
            desc="simulate",
            leave=False,
        )

    def progress(done, total):
        bar.update(done - bar.n)

    t_loop = time.perf_counter()
    try:
        result = run.execute(progress=progress if bar else None)
        failure = None
    except ContactSolveError as exc:
        result, failure = exc.result, exc
    finally:
        if bar is not None:
            bar.close()
    if result.interrupted and result.n_steps == 0 and failure is None:
        # stopped before the first step: there is nothing worth a file
        import signal

        name = signal.Signals(last_signal() or signal.SIGINT).name
        print(
            f"contactsim simulate: interrupted ({name}) before the first step; nothing was written",
            file=sys.stderr,
        )
        return exit_code()
    result.params["loop_s"] = time.perf_counter() - t_loop  # realtime_factor_loop
    with held_signals() as held:
        with atomic_output(args.out, need_bytes=run.result_nbytes) as tmp:
            result.save(tmp)
        if args.plot:
            with atomic_output(args.plot, need_bytes=_PLOT_NBYTES, option="--plot") as tmp:
                result.plot(tmp)
        viewer = {}
        if rrd is not None or args.spawn:
            from ..study import viewer_inputs

            # the viewer computes nothing: the road heights under the patch come from here
            viewer = viewer_inputs(result, road=run.road)
            if run.params.grid != "regular":  # the tyre's tread nodes are the FE contact nodes
                viewer["tyre"] = run.tyre_model
        if rrd is not None:
            try:
                with atomic_output(rrd, need_bytes=_rrd_nbytes(run), option="--rrd") as tmp:
                    result.log_rerun(tmp, **viewer)
            except ImportError as exc:
                if args.rrd:
                    raise CLIError(f"cannot write {args.rrd}: {exc}") from exc
                # the viewer module is optional for the default output
                print(f"contactsim simulate: no .rrd written ({exc})", file=sys.stderr)
                rrd = None
        # every file is whole and read back: a signal from here on is not "nothing written"
        done = 2 if failure is not None else EXIT_PARTIAL if result.interrupted else 0
        outputs_complete([args.out, rrd, args.plot], exit_status=done)
    if args.spawn and not held:
        try:
            result.log_rerun(None, spawn=True, **viewer)
        except (ImportError, RuntimeError) as exc:
            raise CLIError(f"--spawn: {exc} (the result was saved to {args.out})") from exc
    interrupted = result.interrupted or bool(held)
    result.params["total_s"] = _process_age(t_handler)  # realtime_factor_total
    summary = result.summary()
    summary["out"] = str(args.out)
    summary["rrd"] = rrd
    summary["caveats"] = _caveats(args, run, result, summary)
    if args.json:
        emit_json(summary)
    else:
        _print_summary(args, run, result, summary, rrd)
    if failure is not None:
        raise CLIError(f"{failure} (partial result saved to {args.out})")
    if interrupted:
        return _partial_exit(result.interrupted, summary["steps"], run.n_steps, args.out)
    return 0


def _variance_above(result, f_hz: float) -> float:
    """Share of the total force's variance (mean removed) above ``f_hz``."""
    F = np.asarray(result.total_force, dtype=float)
    if F.size < 4 or result.t.size < 2:
        return float("nan")
    power = np.abs(np.fft.rfft(F - F.mean())) ** 2
    f = np.fft.rfftfreq(F.size, float(result.t[1] - result.t[0]))
    total = power[1:].sum()
    return float(power[f > f_hz].sum() / total) if total > 0 else 0.0


def _caveats(args, run, result, summary: dict) -> list[str]:
    """What the configuration leaves unconverged beyond the bands' marks, one line each:
    the force variance above the grid limit (the std and the peak carry it), the contact
    area, the FE-node grid as a preview, and a 1D road under a regular grid."""
    from ..roads import map_of

    rp = run.params
    out: list[str] = []
    regular = rp.grid == "regular"
    glim = summary["third_octave"].get("limit_hz", {}).get("grid")
    spacing = rp.grid_mm * 1e-3 if regular and rp.grid_mm else rp.fe_spacing_m
    if glim:
        share = _variance_above(result, glim)
        tone = ""
        if spacing and args.speed_kmh > 0:
            what = "cell" if regular else "node"
            tone = f" (its {what}-passing tone V/s: {args.speed_kmh * KMH / spacing:.0f} Hz)"
        grid = f"the {rp.grid_mm:g} mm grid" if regular else "the FE-node grid"
        nyquist = 0.5 / float(rp.dt_s)
        area = (
            "the contact area falls with the spacing at every grid run so far "
            "(docs/convergence/converged.md)"
        )
        if glim >= nyquist * (1 - 1e-9):
            cells = args.speed_kmh * KMH * float(rp.dt_s) / spacing if spacing else 0.0
            alias = (
                "aliases to 0 Hz (a whole number of cells a step) and stays out of the std"
                if cells >= 1 and abs(cells - round(cells)) < 1e-6
                else "aliases into the resolved range: the std and the peak carry it"
            )
            passing = f", V/s = {args.speed_kmh * KMH / spacing:.0f} Hz," if spacing else ""
            out.append(
                f"{grid}'s limit {glim:.0f} Hz is at or above this run's Nyquist frequency "
                f"{nyquist:.0f} Hz, so every resolved band is inside it; its passing "
                f"tone{passing} {alias}; {area}"
            )
        else:
            out.append(
                f"{share:.1%} of the force variance lies above the grid limit {glim:.0f} Hz, "
                f"where {grid} is not converged{tone}: the std and the peak carry it, the "
                f"band-limited peak does not; {area}"
            )
    if not regular:
        from ..contact import contact_nodes_span_area

        if contact_nodes_span_area(run.system):
            lim = f" above {glim:.0f} Hz (the node-passing limit)" if glim else ""
            out.append(
                f"FE contact nodes (--grid nodes): a fast preview; its peak, its contact area "
                f"and its bands{lim} are grid artefacts; the default (--grid converged) runs "
                "the texture-resolving grid over the road's 2D map with the viscoelastic tread"
            )
        else:
            out.append(
                "FE contact nodes on one line (a ring model): no regular grid fits them; the "
                "bands' flags say how far this run is converged"
            )
    if regular and getattr(run.road, "is_2d", True) is False:
        m = map_of(args.road)
        out.append(
            f"road {rp.road} is a 1D profile: laterally uniform, it drives the whole patch "
            "width coherently and over-drives the bands (docs/convergence/converged.md)"
            + (f"; its 2D map: --road {m}" if m else "; a 2D map: contactsim road make --width-mm")
        )
    return out


def _print_summary(args, run, result, summary: dict, rrd) -> None:
    """The run's summary on stdout: what ran, the force statistics, the 1/3-octave levels
    with each band's convergence marks, and the timing."""
    state = " (INTERRUPTED: partial result)" if result.interrupted else ""
    rp = run.params
    where = (
        f"regular {rp.grid_mm:g} mm grid ({rp.n_contact} cells)"
        if rp.grid == "regular"
        else f"{rp.n_contact} FE contact nodes"
    )
    print(
        f"{rp.tyre} on {rp.road} at {args.speed_kmh:g} km/h, {summary['steps']} steps of "
        f"{rp.dt_s:.4g} s, engine {rp.engine}, {where}, axle {rp.axle}, start "
        f"{rp.start}{state}"
    )
    print(
        f"  total force: mean {summary['mean_force_N']:.2f} N, std "
        f"{summary['std_force_N']:.2f} N, peak {summary['peak_force_N']:.2f} N, RMS "
        f"{summary['rms_force_N']:.2f} N (RMS includes the mean)"
    )
    f_cut = summary["band_limit_hz"]
    print(
        "  band-limited peak: "
        + (
            f"{summary['peak_force_band_limited_N']:.2f} N (the total force below "
            f"{f_cut:.0f} Hz, the trusted bands' upper edge)"
            if f_cut is not None
            else "none (no band is converged in all four criteria)"
        )
    )
    print(
        f"  mean contact area {summary['mean_contact_area_mm2']:.1f} mm^2, centroid x "
        f"{np.nanmean(result.centroid[:, 0]) * 1e3:+.2f} mm (mean)"
    )
    for line in _third_octave_table(summary["third_octave"]):
        print(line)
    print(_band_caveat(summary["third_octave"]))
    for line in summary.get("caveats", []):
        print(f"  {line}")
    print(
        f"  runtime {summary['runtime_s']:.3f} s, real-time factor "
        f"{summary['realtime_factor']:.3g} (simulated / wall time; loop alone "
        f"{summary['realtime_factor_loop']:.3g}, end to end "
        f"{summary['realtime_factor_total']:.3g}); wrote {args.out}"
        + (f" and {rrd} (open: contactsim view {rrd})" if rrd else "")
    )


def _partial_exit(partial: bool, done: int, total: int, out) -> int:
    """Say what an interrupt left (the steps done, or the whole run when the signal came
    while writing) and return :data:`EXIT_PARTIAL`."""
    what = "the partial result is in" if partial else "the whole result was saved to"
    print(
        f"contactsim simulate: interrupted after {done} of {total} steps; {what} {out} "
        f"(exit {EXIT_PARTIAL})",
        file=sys.stderr,
    )
    return EXIT_PARTIAL
