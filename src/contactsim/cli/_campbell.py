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
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..rolling import campbell
    from ._common import check_output_path

    if args.plot:
        check_output_path(args.plot, "--plot")
    model = load_model(args.basis)
    data = campbell(
        model,
        args.speeds,
        n_freq=args.n,
        rolling_radius=args.rolling_radius,
        progress=not args.json,
        **tyre_kwargs(args),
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
