"""Cost of sampling a road under a moving contact grid: ``Road.height(xi, y)``.

The contact engine asks for heights of (steps x nodes) points per chunk. This measures the
time per point for a 1D profile, a periodic profile (wraps) and a 2D map (bilinear), with
``numpy.interp`` on the same 1D points as the reference, and prints the ratios measured in
this one run together with the problem sizes.

    python benchmarks/road_height.py [--json] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from contactsim.roads import Road  # noqa: E402


def best_of(fn, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print the table as JSON")
    ap.add_argument("--repeat", type=int, default=5, help="best of N timings (5)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    dx = 0.5e-3
    prof = Road(rng.normal(size=24000) * 1e-3, dx)  # 12 m at 0.5 mm
    per = Road(prof.z, dx, periodic=True)
    ymap = (np.arange(161) - 80) * 1e-3
    mp = Road(rng.normal(size=(161, 3000)) * 1e-3, 1e-3, y=ymap)  # 3 m x 160 mm at 1 mm
    rows = []
    for nc in (200, 2000):
        steps = 500  # the engine's default chunk
        x = rng.uniform(-0.05, 0.05, nc)
        y = rng.uniform(-0.07, 0.07, nc)
        t = np.arange(steps) * 1e-4
        xi = 0.06 + x[None, :] + 22.2 * t[:, None]  # 80 km/h
        yy = np.broadcast_to(y, xi.shape)
        xi_map = np.mod(xi, 2.9)
        ref = best_of(lambda xi=xi: np.interp(xi, prof.x, prof.z), args.repeat)
        cases = {
            "profile": best_of(lambda xi=xi, yy=yy: prof.height(xi, yy), args.repeat),
            "periodic": best_of(lambda xi=xi, yy=yy: per.height(xi, yy), args.repeat),
            "map": best_of(lambda xm=xi_map, yy=yy: mp.height(xm, yy), args.repeat),
        }
        for name, sec in cases.items():
            rows.append({
                "case": name, "nodes": nc, "steps": steps, "points": xi.size,
                "time_s": sec, "ns_per_point": 1e9 * sec / xi.size,
                "ratio_to_np_interp": sec / ref,
            })  # fmt: skip
    if args.json:
        print(json.dumps(rows))
        return 0
    print(f"{'case':10s} {'nodes':>6s} {'points':>9s} {'time (ms)':>10s} {'ns/point':>9s} "
          f"{'x np.interp':>11s}")  # fmt: skip
    for r in rows:
        print(f"{r['case']:10s} {r['nodes']:6d} {r['points']:9d} {1e3 * r['time_s']:10.2f} "
              f"{r['ns_per_point']:9.1f} {r['ratio_to_np_interp']:11.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
