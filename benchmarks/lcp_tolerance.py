"""The regular grid's LCP tolerance: what a looser natural residual costs in forces and
bands, and what it saves in time (issue 25; docs/convergence/lcp-tolerance.md).

The converged configuration (``RunOptions.converged()``: the 1 mm grid, the viscoelastic
tread, the suspension axle) over ``sma-0-11-map`` at 80 km/h, static start (the step's
cost, not the run-in's), one prepared run per tolerance, the tightest (1e-10, the FFT
products' round-off floor) the reference. For each: CPU ms per step, CG iterations per
step, the largest difference of the total force from the reference (N, and relative to
its std), and the 1/3-octave levels' largest difference (dB) over the bands the run
resolves (the whole run, mean removed; the static start's transient is the same in
every run, so it cancels in the differences).

    python benchmarks/lcp_tolerance.py --json docs/convergence/lcp-tolerance.json
    python benchmarks/lcp_tolerance.py --duration 0.02 --tols 1e-10 1e-6
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the benchmarks' helpers
from _machine import cpu_model  # noqa: E402

TOLS = (1e-10, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4)


def run(duration: float, tols, grid_mm: float) -> dict:
    """One row per tolerance (module docstring)."""
    from contactsim.contact import prepare_run
    from contactsim.options import RunOptions
    from contactsim.roads import map_of, road_from_spec

    road = road_from_spec(map_of("sma-0-11"))
    rows, forces, spectra = [], {}, {}
    for tol in tols:
        o = RunOptions.from_keywords(duration=duration, start="static", lcp_tol=tol)
        o = o.converged(grid_mm)
        r = prepare_run("builtin:fe3d", road, 80.0, o)
        r.load_kernel()
        c0 = time.process_time()
        res = r.execute()
        cpu = time.process_time() - c0
        n = res.params["steps"]
        forces[tol] = res.total_force
        spectra[tol] = res.third_octave_spectrum()
        rows.append({"tol": tol, "steps": n, "cpu_ms_per_step": 1e3 * cpu / n,
                     "wall_ms_per_step": res.params["ms_per_step"],
                     "cg_iterations_per_step": float(np.mean(res.iterations[1:]))})  # fmt: skip
        last = rows[-1]
        print(f"lcp_tol {tol:g}: {last['cpu_ms_per_step']:.2f} ms/step CPU, "
              f"{last['cg_iterations_per_step']:.1f} CG iterations/step", flush=True)  # fmt: skip
    ref_tol = min(tols)
    dt = float(res.t[1] - res.t[0])
    cref, _, lref = spectra[ref_tol]
    Fref = forces[ref_tol]
    for row in rows:
        F = forces[row["tol"]]
        d = np.abs(F - Fref)
        lv = spectra[row["tol"]][2]
        ok = np.isfinite(lref) & np.isfinite(lv)
        row["max_abs_force_diff_N"] = float(d.max())
        row["max_force_diff_rel_std"] = float(d.max() / Fref.std())
        row["max_band_diff_db"] = float(np.max(np.abs(lv[ok] - lref[ok]))) if ok.any() else None
    return {
        "case": f"builtin:fe3d, sma-0-11-map, 80 km/h, converged configuration at {grid_mm:g} mm, "
        f"static start, {duration:g} s, dt {dt:.3g} s",
        "reference_tol": ref_tol,
        "bands_hz": [float(x) for x in cref],
        "cpu": cpu_model(),
        "load_average": os.getloadavg()[0],
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=0.1, help="simulated time, s")
    p.add_argument("--tols", type=float, nargs="+", default=list(TOLS))
    p.add_argument("--grid-mm", type=float, default=1.0)
    p.add_argument("--json", type=Path, help="write the table here")
    a = p.parse_args(argv)
    out = run(a.duration, sorted(a.tols), a.grid_mm)
    text = json.dumps(out, indent=2)
    if a.json:
        a.json.write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
