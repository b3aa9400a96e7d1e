"""``contactsim build-tyre fe3d|ring``: build a loaded (or unloaded) tyre basis.

Loads in N, pressure in Pa, mesh spacings in degrees. The FE tyre is cached (keyed by all
parameters and the package version) in ``$CONTACTSIM_CACHE_DIR`` or ``~/.cache/contactsim``.
"""

from __future__ import annotations

import json
import sys
import time

from ._main import CLIError

__all__ = ["register", "summary_from_basis"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "build-tyre",
        help="build a loaded tyre (3D FE on FElupe, or the loaded ring) and write its basis",
        description="Build a tyre statically loaded on a flat rigid road and linearised about "
        "that state (paper Sec. 4.2). Units: load in N, pressure in Pa, spacings in deg.",
    )
    p.add_argument("kind", choices=["fe3d", "ring"], help="which built-in tyre to build")
    p.add_argument(
        "--load", type=float, default=2750.0, help="vertical load, N (default 2750; 0 = unloaded)"
    )
    p.add_argument(
        "--pressure", type=float, default=2e5, help="inflation pressure, Pa (default 2e5)"
    )
    p.add_argument(
        "--modes",
        type=int,
        default=None,
        help="number of modes (default: fe3d all up to --max-freq Hz; ring its own default)",
    )
    p.add_argument(
        "--max-freq",
        type=float,
        default=800.0,
        help="fe3d cut-off when --modes is not given, Hz (default 800)",
    )
    p.add_argument(
        "--contact-spacing",
        type=float,
        default=0.8,
        help="fe3d element angle in the contact zone, deg (default 0.8)",
    )
    p.add_argument(
        "--spacing", type=float, default=4.0, help="fe3d element angle elsewhere, deg (default 4)"
    )
    p.add_argument(
        "--contact-half-angle",
        type=float,
        default=14.4,
        help="fe3d half-angle of the refined contact zone, deg (default 14.4)",
    )
    p.add_argument(
        "--meridian",
        type=int,
        nargs=2,
        default=(10, 5),
        metavar=("CROWN", "SIDE"),
        help="fe3d elements across the crown and along each sidewall (default 10 5)",
    )
    p.add_argument("--load-steps", type=int, default=4, help="fe3d load increments (default 4)")
    p.add_argument("--out", default=None, help="write the ModalBasis here (.h5 or .npz)")
    p.add_argument(
        "--model-out",
        default=None,
        help="write the reduced RollingModel here (.h5): contact nodes plus the paper's nodes 1-4",
    )
    p.add_argument(
        "--json", action="store_true", help="print one JSON object with the measurements"
    )
    p.add_argument(
        "--no-cache", action="store_true", help="build without reading or writing the cache"
    )
    p.add_argument(
        "--rebuild", action="store_true", help="build again and overwrite the cache entry"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=handler)


def summary_from_basis(basis, seconds: float, n_dof: int | None = None) -> dict:
    """The ``--json`` keys computed from a basis (used when the builder reports none)."""
    import numpy as np

    from ..tyres.fe3d._analysis import patch_size

    sf = basis.static_force
    length, width = patch_size(basis)
    return {
        "load_N": float(basis.load_N or 0.0),
        "static_contact_force_N": float(sf[:, 2].sum()) if sf is not None else 0.0,
        "vertical_stiffness_N_per_mm": None,
        "patch_length_mm": length * 1e3,
        "patch_width_mm": width * 1e3,
        "n_dof": int(n_dof if n_dof is not None else 3 * basis.n_nodes),
        "n_modes": int(basis.n_modes),
        "frequencies_hz": [float(v) for v in np.asarray(basis.frequencies_hz)],
        "build_seconds": float(seconds),
    }


def _build_fe3d(args):
    from ..tyres.fe3d import build_fe3d
    from ..tyres.fe3d._cache import cached_build_fe3d

    params = dict(
        load_N=args.load,
        pressure_Pa=args.pressure,
        n_modes=args.modes,
        contact_spacing_deg=args.contact_spacing,
        spacing_deg=args.spacing,
        contact_half_angle_deg=args.contact_half_angle,
        meridian_refinement=tuple(args.meridian),
        max_frequency_hz=args.max_freq,
        load_steps=args.load_steps,
    )
    if args.no_cache:
        basis, info = build_fe3d(**params, progress=not args.quiet, return_info=True)
        info["cache"] = {"hit": False, "key": None, "path": None}
    else:
        basis, info = cached_build_fe3d(rebuild=args.rebuild, progress=not args.quiet, **params)
    return basis, info


def _build_ring(args):
    try:
        from ..tyres.ring import RingParams, build_loaded_ring
    except ImportError as exc:
        raise CLIError(
            f"the loaded ring is not available in this installation ({exc}); use 'fe3d'"
        ) from None
    t0 = time.perf_counter()
    basis, info = build_loaded_ring(
        RingParams(pressure=args.pressure), load=args.load, n_modes=args.modes, return_info=True
    )
    summary = summary_from_basis(basis, time.perf_counter() - t0)
    summary.update({k: v for k, v in dict(info).items() if v is not None})
    return basis, summary


def handler(args) -> int:
    if args.load < 0:
        raise CLIError(f"--load must be >= 0 N, got {args.load}")
    if args.pressure <= 0:
        raise CLIError(f"--pressure must be > 0 Pa, got {args.pressure}")
    if args.modes is not None and args.modes < 1:
        raise CLIError(f"--modes must be a positive integer, got {args.modes}")
    for opt in ("out", "model_out"):
        path = getattr(args, opt)
        if path and not str(path).endswith((".h5", ".hdf5", ".npz")):
            raise CLIError(
                f"--{opt.replace('_', '-')} {path!r} must end in .h5 (or .npz for --out)"
            )
    basis, info = _build_fe3d(args) if args.kind == "fe3d" else _build_ring(args)
    if args.out:
        basis.save(args.out)
        info["out"] = str(args.out)
    if args.model_out:
        from ..tyres.fe3d import model_from_basis

        model = model_from_basis(basis)
        model.extra["build_info"] = {
            k: v for k, v in info.items() if k not in ("frequencies_hz", "cache", "out")
        }
        model.save(args.model_out)
        info["model_out"] = str(args.model_out)
    keys = (
        "load_N",
        "static_contact_force_N",
        "vertical_stiffness_N_per_mm",
        "patch_length_mm",
        "patch_width_mm",
        "n_dof",
        "n_modes",
        "frequencies_hz",
        "build_seconds",
    )
    if args.json:
        out = {k: info.get(k) for k in keys}
        out.update({k: v for k, v in info.items() if k not in out})
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
    else:
        f = info["frequencies_hz"]
        print(
            f"{args.kind}: load {info['load_N']:.1f} N, contact force "
            f"{info['static_contact_force_N']:.1f} N, {info['n_modes']} modes "
            f"{f[0]:.1f}-{f[-1]:.1f} Hz, {info['n_dof']} DOF, {info['build_seconds']:.1f} s"
            + (" (cached)" if info.get("cache", {}).get("hit") else "")
        )
        if info.get("vertical_stiffness_N_per_mm"):
            print(
                f"vertical stiffness {info['vertical_stiffness_N_per_mm']:.1f} N/mm, patch "
                f"{info['patch_length_mm']:.1f} x {info['patch_width_mm']:.1f} mm"
            )
    return 0
