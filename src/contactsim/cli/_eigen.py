"""``contactsim eigen``: Eulerian eigenfrequencies of the rolling tyre at given speeds."""

from __future__ import annotations

from ._common import TYRE_HELP, add_damping_args, emit_json, load_model, tyre_kwargs
from ._options import number

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser(
        "eigen",
        help="eigenfrequencies (Hz) of the rolling tyre at given speeds",
        description="Poles of the state-space problem (Eq. 18) at each speed; "
        "prints the lowest damped eigenfrequencies in the vehicle-fixed frame.",
    )
    p.add_argument("basis", metavar="BASIS", help=TYRE_HELP)
    p.add_argument(
        "--speed-kmh",
        type=number("km/h", example="60"),
        nargs="+",
        default=[0.0, 60.0, 100.0],
        help="speeds, km/h (default 0 60 100)",
    )
    p.add_argument(
        "--n",
        type=number("", low=0, integer=True, example="20"),
        default=20,
        help="how many frequencies to print (default 20)",
    )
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

    from ..rolling import RollingTyre

    def phase(text: str) -> None:
        if not args.json:
            print(f"contactsim eigen: {text}", file=sys.stderr, flush=True)

    phase(f"loading tyre {args.basis} ...")
    model = load_model(args.basis)
    rows = []
    for v in args.speed_kmh:
        phase(f"eigen-solve at {v:g} km/h ({model.n_modes} modes) ...")
        t0 = time.perf_counter()
        t = RollingTyre.from_speed(
            model,
            v,
            args.rolling_radius,
            eigenvectors=False,
            cache=not args.no_cache,
            **tyre_kwargs(args),
        )
        how = "read from the eigen cache" if t.eigen_source == "cache" else "computed"
        phase(f"  poles {how} in {time.perf_counter() - t0:.2f} s")
        s = t.poles
        osc = s[s.imag > 0]
        order = osc.imag.argsort()[: args.n]
        rows.append(
            {
                "speed_kmh": v,
                "spin_rad_s": t.spin,
                "frequencies_hz": (osc.imag[order] / (2 * np.pi)).tolist(),
                "damping_ratio": (-osc.real[order] / abs(osc[order])).tolist(),
                "max_re_pole": float(s.real.max()),
                # poles only (no eigenvectors): W^T A V is not formed
                "offdiag_WAV": t.diagnostics.get("offdiag_WAV"),
                "eigen_source": t.eigen_source,
            }
        )
    out = {
        "model": model.name,
        "n_modes": model.n_modes,
        "rolling_radius_m": rows
        and (model.rolling_radius if args.rolling_radius is None else args.rolling_radius),
        "operator_diagnostics": {
            k: v for k, v in model.diagnostics.items() if k != "wavenumber_estimate"
        },
        "speeds": rows,
    }
    if args.json:
        emit_json(out)
        return 0
    print(
        f"{model.name or args.basis}: {model.n_modes} modes, R_roll = "
        f"{out['rolling_radius_m']:.4f} m"
    )
    header = "  mode " + "".join(f"{r['speed_kmh']:>9.1f} km/h" for r in rows)
    print(header)
    for k in range(args.n):
        vals = [
            r["frequencies_hz"][k] if k < len(r["frequencies_hz"]) else float("nan") for r in rows
        ]
        print(f"  {k + 1:4d} " + "".join(f"{v:11.2f} Hz" for v in vals))
    return 0
