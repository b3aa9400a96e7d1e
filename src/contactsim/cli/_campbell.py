"""``contactsim campbell``: eigenfrequencies versus speed."""

from __future__ import annotations

from ._common import TYRE_HELP, add_damping_args, emit_json, load_model, tyre_kwargs
from ._options import number, speed_list

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("campbell", help="eigenfrequencies (Hz) versus speed (km/h)")
    p.add_argument("basis", metavar="BASIS", help=TYRE_HELP)
    p.add_argument(
        "--speeds",
        "--speeds-kmh",
        dest="speeds",
        type=speed_list,
        default="0:120:10",
        help="speeds in km/h, START:STOP:STEP or a comma list (default 0:120:10)",
    )
    p.add_argument(
        "--n",
        type=number("", low=0, integer=True, example="30"),
        default=30,
        help="frequencies per speed (default 30)",
    )
    p.add_argument("--plot", default=None, help="write a PNG Campbell diagram here")
    add_damping_args(p)
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="solve even when the eigen cache holds the poles, and store nothing",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    import sys
    import time

    import numpy as np

    from ..rolling import campbell
    from ._common import check_output_path

    def phase(text: str) -> None:
        if not args.json:
            print(f"contactsim campbell: {text}", file=sys.stderr, flush=True)

    if args.plot:
        check_output_path(args.plot, "--plot")
    speeds = np.asarray(args.speeds, dtype=float)
    phase(f"loading tyre {args.basis} ...")
    model = load_model(args.basis)
    state = "off" if args.no_cache else "on"
    phase(f"poles at {speeds.size} speeds ({model.n_modes} modes, eigen cache {state}) ...")
    t0 = time.perf_counter()
    data = campbell(
        model,
        speeds,
        n_freq=args.n,
        rolling_radius=args.rolling_radius,
        progress=not args.json,
        cache=not args.no_cache,
        **tyre_kwargs(args),
    )
    phase(
        f"  {speeds.size} speeds in {time.perf_counter() - t0:.2f} s "
        f"({data['cache_hits']} read from the eigen cache)"
    )
    if args.plot:
        from ..viz import plot_campbell

        plot_campbell(data, args.plot, title=model.name)
    if args.json:
        emit_json(data)
    else:
        for v, row in zip(data["speeds_kmh"], data["frequencies_hz"], strict=True):
            print(f"{v:7.1f} km/h: " + " ".join(f"{f:7.1f}" for f in row[:10]) + " ... Hz")
    return 0
