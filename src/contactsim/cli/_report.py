"""``contactsim report``: reproduce the paper's study (figures + summary.md)."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers) -> None:
    from ._options import number

    p = subparsers.add_parser(
        "report",
        help="reproduce the paper's study: Figs. 3, 4, 6, 7, contact forces, summary.md",
        description="Computes the paper's study with the built-in tyres and writes small PNGs, "
        "summary.md (each paper conclusion, with numbers, and whether it is reproduced) and "
        "metrics.json to --out. Speeds 0/60/100 km/h use the paper's spin 0/55.7/87.8 rad/s. "
        "Green's functions at dt = 1e-4 s over 0-0.02 s. Contact runs: both tyres on the same "
        "road at --contact-speeds-kmh, pressed with the loaded tyre's load (N).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--out", default="docs/paper-study", help="output directory")
    p.add_argument("--unloaded", default="builtin:fe3d-unloaded", help="unloaded tyre spec")
    p.add_argument("--loaded", default="builtin:fe3d", help="loaded (2750 N) tyre spec")
    p.add_argument(
        "--heavy",
        default=None,
        help="tyre spec at the second load for Fig. 3; default: built with the loaded "
        "tyre's builder at --heavy-load",
    )
    p.add_argument(
        "--heavy-load",
        type=number("N", low=0, strict=False, example="4350"),
        default=4350.0,
        help="second load of Fig. 3, N (0: none)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="use the fast ring tyres (builtin:ring, builtin:ring-loaded) instead",
    )
    p.add_argument(
        "--road",
        default="texture:preset=sma-0-11,length=4m,seed=1",
        help="road spec of the contact runs (heights in mm in specs)",
    )
    p.add_argument(
        "--contact-speeds-kmh",
        type=number("km/h", low=0, strict=False, example="60"),
        nargs="*",
        default=[60.0, 100.0],
        help="speeds of the contact runs, km/h (none: skip them)",
    )
    p.add_argument(
        "--contact-duration",
        type=number("s", low=0, example="0.1"),
        default=0.1,
        help="contact run length, s",
    )
    p.add_argument(
        "--contact-dt",
        type=number("s", low=0, example="1e-4"),
        default=1e-4,
        help="contact time step, s",
    )
    p.add_argument("--json", action="store_true", help="print the verdicts as one JSON object")
    p.set_defaults(func=_handler)


def _handler(args) -> int:
    import json
    import sys

    from ..study import StudyConfig, run_paper_study

    unloaded, loaded, heavy = args.unloaded, args.loaded, args.heavy
    if args.quick:
        unloaded, loaded = "builtin:ring", "builtin:ring-loaded"
    if args.contact_duration <= 0 or args.contact_dt <= 0:
        raise ValueError("--contact-duration and --contact-dt must be > 0 s")
    cfg = StudyConfig(
        unloaded=unloaded,
        loaded=loaded,
        heavy=heavy,
        heavy_load_N=args.heavy_load or None,
        road=args.road,
        contact_speeds_kmh=tuple(args.contact_speeds_kmh or ()),
        contact_duration=args.contact_duration,
        contact_dt=args.contact_dt,
    )
    res = run_paper_study(args.out, cfg, progress=not args.json)
    if args.json:
        print(
            json.dumps(
                {
                    "seconds": res["seconds"],
                    "files": res["files"],
                    "verdicts": res["verdicts"],
                    "notes": res["notes"],
                }
            )
        )
    else:
        for v in res["verdicts"]:
            mark = {True: "yes", False: "NO ", None: "n/a"}[v["holds"]]
            print(f"[{mark}] {v['claim']}\n       {v['evidence']}")
        print(
            f"wrote {len(res['files'])} files to {args.out} in {res['seconds']:.0f} s",
            file=sys.stderr,
        )
    return 0
