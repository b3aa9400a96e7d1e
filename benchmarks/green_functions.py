"""Benchmark: closed-form Green's functions vs the inverse-FFT route, and eigen-solve time vs
the number of modes (issue 2 item 9).

Run ``python benchmarks/green_functions.py [--json] [--tyre SPEC] [--modes 100 200 ...]``.
Every ratio is measured in this one run on this machine. The contact-zone submatrix uses
the 64 contact nodes nearest the contact centre (vertical DOFs), 600 modes and 200 time
steps of 1e-4 s, on the built-in FE tyre (``builtin:fe3d``, 600 modes to ~800 Hz). The
inverse-FFT route needs the whole window in which g decays (0.41 s, 4096 samples here) and
the receptance at every FFT frequency; the closed form evaluates the 200 steps it needs.
The eigen-solve timing uses the built-in ring refined to the requested number of modes
(the cost depends on the state dimension 2N only).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from contactsim.rolling import RollingModel, RollingTyre, green_via_ifft  # noqa: E402
from contactsim.tyres.ring import build_ring  # noqa: E402


def _timed(fn, repeat=1):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _submatrix_model(spec, n_modes):
    from contactsim import resolve_model as resolve
    from contactsim.basis import ModalBasis

    obj = resolve(spec)
    if isinstance(obj, ModalBasis):
        obj = RollingModel.from_basis(obj, nodes="contact")
    if obj.n_modes < n_modes:
        raise SystemExit(f"{spec} has {obj.n_modes} modes, fewer than --sub-modes {n_modes}")
    return obj


def bench_submatrix(
    spec="builtin:fe3d", n_nodes=64, n_modes=600, n_steps=200, dt=1e-4, fft_window=0.4096
):
    model = _submatrix_model(spec, n_modes)
    tyre = RollingTyre.from_speed(model, 100.0)
    cn = model.contact_nodes
    pos = model.positions[model.contact_index]
    order = np.argsort(np.hypot(pos[:, 0], pos[:, 1]))
    nodes = cn[order[:n_nodes]]
    dofs = [(int(i), "z") for i in nodes]
    t = np.arange(n_steps) * dt
    t_closed, g = _timed(lambda: tyre.green(dofs, dofs)(t), repeat=3)
    n_fft = int(round(fft_window / dt))
    t_fft, (tt, gf) = _timed(lambda: green_via_ifft(tyre, dofs, dofs, dt, n_fft))
    err = float(np.abs(gf[:n_steps] - g).max() / np.abs(g).max())
    return {
        "tyre": spec,
        "n_nodes": len(dofs),
        "n_modes": model.n_modes,
        "n_steps": n_steps,
        "dt_s": dt,
        "fft_samples": n_fft,
        "closed_form_s": t_closed,
        "ifft_s": t_fft,
        "ratio_ifft_over_closed": t_fft / t_closed,
        "max_rel_diff": err,
    }


def bench_eigen(mode_counts):
    rows = []
    for n in mode_counts:
        basis = build_ring(n_elements=n // 2 + 4, n_modes=n)
        model = RollingModel.from_basis(basis)
        t, tyre = _timed(lambda m=model: RollingTyre(m, spin=87.8))
        rows.append(
            {
                "n_modes": n,
                "state_dim": 2 * n,
                "eigen_s": t,
                "offdiag_WAV": tyre.diagnostics["offdiag_WAV"],
            }
        )
    if len(rows) > 1:
        x = np.log([r["n_modes"] for r in rows])
        y = np.log([r["eigen_s"] for r in rows])
        slope = float(np.polyfit(x, y, 1)[0])
    else:
        slope = float("nan")
    return rows, slope


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", action="store_true", help="print the table as JSON")
    ap.add_argument(
        "--modes",
        type=int,
        nargs="+",
        default=[100, 200, 400, 600, 800, 1200],
        help="mode counts for the eigen-solve timing",
    )
    ap.add_argument("--sub-modes", type=int, default=600, help="modes of the submatrix bench")
    ap.add_argument("--tyre", default="builtin:fe3d", help="tyre of the submatrix bench")
    args = ap.parse_args(argv)
    sub = bench_submatrix(args.tyre, n_modes=args.sub_modes)
    rows, slope = bench_eigen(args.modes)
    out = {
        "benchmark": "green_functions",
        "submatrix": sub,
        "eigen": rows,
        "eigen_time_exponent": slope,
    }
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(
        f"{sub['tyre']}: contact-zone submatrix {sub['n_nodes']}x{sub['n_nodes']}, "
        f"{sub['n_modes']} modes, "
        f"{sub['n_steps']} steps of {sub['dt_s']:g} s"
    )
    print(f"  closed form       {sub['closed_form_s']:8.3f} s")
    print(f"  inverse FFT       {sub['ifft_s']:8.3f} s  ({sub['fft_samples']} samples)")
    print(
        f"  ratio IFFT/closed {sub['ratio_ifft_over_closed']:8.1f}   "
        f"max rel diff {sub['max_rel_diff']:.2e}"
    )
    print("eigen-solve (state-space, left + right vectors):")
    for r in rows:
        print(
            f"  N = {r['n_modes']:5d}  (2N = {r['state_dim']:5d})  {r['eigen_s']:8.2f} s  "
            f"offdiag(W^T A V) = {r['offdiag_WAV']:.1e}"
        )
    print(f"  time ~ N^{slope:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
