"""``contactsim simulate``: roll a tyre over a road, write the result (HDF5, optional .rrd
and figure) and print a summary. Speeds in km/h, deflections in mm; SI inside."""

from __future__ import annotations

import sys

import numpy as np

from .._config import DEFAULT_TREAD_MODULUS, DEFAULT_TREAD_THICKNESS
from ..roads import DEFAULT_ROAD
from ._main import CLIError

__all__ = ["register"]

# DEFAULT_ROAD (the curated road of the main job) comes from contactsim.roads, which the
# parser imports anyway for SPEC_HELP: no extra start-up cost.

#: static load applied to an unloaded basis when neither --load-n nor --deflection-mm is
#: given: the paper's 2750 N
DEFAULT_LOAD_N = 2750.0


def register(subparsers) -> None:
    from ..roads import SPEC_HELP
    from ._common import TYRE_HELP, add_damping_args

    p = subparsers.add_parser(
        "simulate",
        help="time-domain contact simulation of a rolling tyre on a road",
        description="Roll a tyre over a road at constant speed and solve the contact each "
        "step (vehicle-fixed frame, M-ALE Green's functions). Writes an HDF5 result "
        "(datasets t, node_force, node_disp, total_force, contact_area, centroid, ...). "
        "Ctrl-C stops the run and saves the steps computed so far (marked interrupted).",
    )
    p.add_argument("--tyre", default="builtin:fe3d", help=TYRE_HELP + " (default builtin:fe3d)")
    p.add_argument("--road", default=DEFAULT_ROAD, help=SPEC_HELP + f" (default {DEFAULT_ROAD})")
    p.add_argument("--speed-kmh", type=float, default=80.0, help="travel speed, km/h (default 80)")
    p.add_argument("--duration", type=float, default=0.5, help="simulated time, s (default 0.5)")
    p.add_argument("--dt", type=float, default=1e-4, help="time step, s (default 1e-4)")
    p.add_argument(
        "--engine",
        choices=["recursive", "direct", "table"],
        default="recursive",
        help="contact engine (default recursive: exact FOH recursion)",
    )
    p.add_argument(
        "--history",
        type=int,
        default=None,
        help="convolution length of direct/table, steps (default: whole run)",
    )
    p.add_argument(
        "--tread",
        choices=["auto", "winkler", "halfspace", "layer", "none"],
        default="auto",
        help="local tread compliance (default auto: a Winkler layer of the tread thickness "
        "the model does not mesh; none for the FE tyres with their residual flexibility)",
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
        type=float,
        default=DEFAULT_TREAD_MODULUS / 1e6,
        help=f"tread rubber Young's modulus, MPa (default {DEFAULT_TREAD_MODULUS / 1e6:g})",
    )
    p.add_argument(
        "--tread-thickness-mm",
        type=float,
        default=DEFAULT_TREAD_THICKNESS * 1e3,
        help=f"tread thickness, mm (default {DEFAULT_TREAD_THICKNESS * 1e3:g}; Winkler k = E/h "
        f"= {DEFAULT_TREAD_MODULUS / DEFAULT_TREAD_THICKNESS:.3g} N/m^3)",
    )
    p.add_argument(
        "--load-n",
        type=float,
        default=None,
        help=f"static load for an unloaded basis, N (default {DEFAULT_LOAD_N:g})",
    )
    p.add_argument(
        "--deflection-mm",
        type=float,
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
        "--allow-coarse-dt",
        action="store_true",
        help="accept a step in which the road moves more than the contact grid spacing",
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
    add_damping_args(p)
    p.set_defaults(func=handler)


def _check_outputs(args) -> str | None:
    """Check every output location before any work; return the .rrd path (or None)."""
    from pathlib import Path

    from ._common import check_output_path

    check_output_path(args.out, "--out")
    rrd = None
    if not args.no_rrd:
        rrd = args.rrd or str(Path(args.out).with_suffix(".rrd"))
        check_output_path(rrd, "--rrd")
        if Path(rrd).resolve() == Path(args.out).resolve():
            raise CLIError(f"--rrd and --out name the same file {args.out}: give --rrd X.rrd")
    if args.plot:
        check_output_path(args.plot, "--plot")
    return rrd


def _setup(args, phase: list[str]):
    """Everything before the loop (runs in a worker thread; writes no file)."""
    import dataclasses

    from .._models import resolve_model
    from ..contact import contact_system, prepare_run
    from ._common import tyre_kwargs

    def step(text: str) -> None:
        phase[0] = text
        if not args.no_progress:
            print(f"contactsim simulate: {text} ...", file=sys.stderr, flush=True)

    step(f"loading tyre {args.tyre}")
    tyre = resolve_model(args.tyre)
    kw = tyre_kwargs(args)
    if args.rolling_radius is not None:
        kw["rolling_radius"] = args.rolling_radius
    n_modes = getattr(tyre, "n_modes", None) or np.size(getattr(tyre, "omega", []))
    step(f"eigen-solve of the rolling tyre at {args.speed_kmh:g} km/h ({n_modes} modes)")
    try:
        system = contact_system(
            tyre, args.speed_kmh, steady_convective=args.steady_convective, **kw
        )
    except RuntimeError as exc:  # e.g. rolling.UnstablePoleError at a high speed
        raise CLIError(str(exc)) from exc
    system.name = system.name or str(args.tyre)
    press = {}
    if system.grid.is_loaded:
        if args.deflection_mm is not None or args.load_n is not None:
            raise CLIError(
                f"{args.tyre} is a loaded basis ({system.grid.f0.sum():.0f} N): --load-n and "
                "--deflection-mm apply to unloaded bases only"
            )
    elif args.deflection_mm is not None:
        press["deflection"] = args.deflection_mm * 1e-3
    else:
        press["load"] = DEFAULT_LOAD_N if args.load_n is None else args.load_n
    step(f"road {args.road}, static contact and compliances ({system.grid.nc} contact nodes)")
    run = prepare_run(
        system,
        args.road,
        duration=args.duration,
        dt=args.dt,
        engine=args.engine,
        history=args.history,
        tread=args.tread,
        residual=args.residual,
        tread_modulus=args.tread_modulus_mpa * 1e6,
        tread_thickness=args.tread_thickness_mm * 1e-3,
        lcp=args.lcp,
        allow_coarse_dt=args.allow_coarse_dt,
        **press,
    )
    run.params = dataclasses.replace(run.params, tyre_spec=str(args.tyre), road_spec=str(args.road))
    _check_memory(run)
    step(f"loading the {args.engine} kernel (compiled once, then cached)")
    run.load_kernel()
    return run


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


def handler(args) -> int:
    from ..contact import ContactSolveError
    from ._common import emit_json
    from ._signals import atomic_output, exit_code, held_signals, install_handlers, run_setup

    if args.deflection_mm is not None and args.load_n is not None:
        raise CLIError("give --load-n or --deflection-mm, not both")
    rrd = _check_outputs(args)
    install_handlers()
    phase = ["starting"]
    run = run_setup(lambda: _setup(args, phase), command="simulate", phase=lambda: phase[0])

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

    try:
        result = run.execute(progress=progress if bar else None)
        failure = None
    except ContactSolveError as exc:
        result, failure = exc.result, exc
    finally:
        if bar is not None:
            bar.close()
    with held_signals() as held:
        result.params["tyre_spec"] = str(args.tyre)
        result.params["road_spec"] = str(args.road)
        with atomic_output(args.out) as tmp:
            result.save(tmp)
        if args.plot:
            with atomic_output(args.plot) as tmp:
                result.plot(tmp)
        viewer = {}
        if rrd is not None or args.spawn:
            from ..study import viewer_inputs

            # the viewer computes nothing: the road heights under the patch come from here
            viewer = viewer_inputs(result, road=run.road)
        if rrd is not None:
            try:
                with atomic_output(rrd) as tmp:
                    result.log_rerun(tmp, **viewer)
            except ImportError as exc:
                if args.rrd:
                    raise CLIError(f"cannot write {args.rrd}: {exc}") from exc
                # the viewer module is optional for the default output
                print(f"contactsim simulate: no .rrd written ({exc})", file=sys.stderr)
                rrd = None
    if args.spawn and not held:
        try:
            result.log_rerun(None, spawn=True, **viewer)
        except (ImportError, RuntimeError) as exc:
            raise CLIError(f"--spawn: {exc} (the result was saved to {args.out})") from exc
    interrupted = result.interrupted or bool(held)
    summary = result.summary()
    summary["out"] = str(args.out)
    summary["rrd"] = rrd
    if args.json:
        emit_json(summary)
    else:
        state = " (INTERRUPTED: partial result)" if result.interrupted else ""
        print(
            f"{result.params['tyre']} on {result.params['road']} at {args.speed_kmh:g} km/h, "
            f"{summary['steps']} steps of {args.dt:g} s, engine {args.engine}{state}"
        )
        print(
            f"  total force: mean {summary['mean_force_N']:.2f} N, peak "
            f"{summary['peak_force_N']:.2f} N, RMS {summary['rms_force_N']:.2f} N"
        )
        print(
            f"  mean contact area {summary['mean_contact_area_mm2']:.1f} mm^2, centroid x "
            f"{np.nanmean(result.centroid[:, 0]) * 1e3:+.2f} mm (mean)"
        )
        print(
            f"  runtime {summary['runtime_s']:.3f} s, real-time factor "
            f"{summary['realtime_factor']:.3g} (simulated / wall time); wrote {args.out}"
            + (f" and {rrd} (open: contactsim view {rrd})" if rrd else "")
        )
    if failure is not None:
        raise CLIError(f"{failure} (partial result saved to {args.out})")
    if interrupted:
        print(
            f"contactsim simulate: interrupted after {summary['steps']} of {run.n_steps} "
            f"steps; the partial result is in {args.out}",
            file=sys.stderr,
        )
        return exit_code()
    return 0
