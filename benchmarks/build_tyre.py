"""Build time and peak memory of the FE tyre vs mesh density and mode count.

Each configuration runs in a fresh subprocess (so ``ru_maxrss`` is its own peak), without
the cache. Default grid: small (minutes); ``--full`` adds the default 0.8/4 deg mesh with
100 and 600 modes and a finer meridian. ``--json`` prints the table as JSON.

    python benchmarks/build_tyre.py [--full] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1] / "src")

WORKER = r"""
import json, resource, sys, time
from contactsim.tyres.fe3d import build_fe3d
cfg = json.loads(sys.argv[1])
t0 = time.perf_counter()
basis, info = build_fe3d(progress=False, return_info=True, **cfg)
print(json.dumps({
    "seconds": time.perf_counter() - t0,
    "stage_seconds": info["stage_seconds"],
    "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    "n_dof": info["n_dof"], "n_modes": info["n_modes"],
    "max_frequency_hz": info["max_frequency_hz"],
}))
"""

SMALL = [
    dict(contact_spacing_deg=4.0, spacing_deg=12.0, meridian_refinement=[6, 3], n_modes=20),
    dict(contact_spacing_deg=4.0, spacing_deg=12.0, meridian_refinement=[6, 3], n_modes=100),
    dict(contact_spacing_deg=2.0, spacing_deg=8.0, meridian_refinement=[8, 4], n_modes=20),
    dict(contact_spacing_deg=2.0, spacing_deg=8.0, meridian_refinement=[8, 4], n_modes=100),
]
FULL = [
    dict(contact_spacing_deg=0.8, spacing_deg=4.0, meridian_refinement=[10, 5], n_modes=100),
    dict(contact_spacing_deg=0.8, spacing_deg=4.0, meridian_refinement=[10, 5], n_modes=600),
    dict(contact_spacing_deg=0.8, spacing_deg=4.0, meridian_refinement=[14, 7], n_modes=100),
]


def run(cfg: dict, load_N: float) -> dict:
    env = dict(os.environ, PYTHONPATH=SRC)
    cfg = dict(cfg, load_N=load_N)
    p = subprocess.run(
        [sys.executable, "-c", WORKER, json.dumps(cfg)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if p.returncode != 0:
        raise RuntimeError(f"build {cfg} failed:\n{p.stderr[-2000:]}")
    row = json.loads(p.stdout.strip().splitlines()[-1])
    return {**cfg, **row}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="add the default and a finer mesh")
    ap.add_argument("--json", action="store_true", help="print the table as JSON")
    ap.add_argument("--load", type=float, default=2750.0, help="vertical load, N")
    args = ap.parse_args(argv)
    grid = SMALL + (FULL if args.full else [])
    rows = []
    for cfg in grid:
        rows.append(run(cfg, args.load))
        if not args.json:
            r = rows[-1]
            st = r["stage_seconds"]
            static = st.get("inflation", 0.0) + st.get("loading", 0.0)
            print(
                f"{r['contact_spacing_deg']:4.1f}/{r['spacing_deg']:4.1f} deg "
                f"meridian {r['meridian_refinement']}: {r['n_dof']:6d} DOF, {r['n_modes']:4d} "
                f"modes (<= {r['max_frequency_hz']:6.1f} Hz): {r['seconds']:7.1f} s "
                f"(static {static:6.1f} s, "
                f"eigen {r['stage_seconds']['eigen']:6.1f} s), peak {r['peak_rss_mb']:7.0f} MB",
                flush=True,
            )
    # ratios measured in this run: cost of modes at fixed mesh, of DOF at fixed modes
    ratios = {}
    by = {
        (tuple(r["meridian_refinement"]), r["contact_spacing_deg"], r["n_modes"]): r for r in rows
    }
    a, b = by.get(((6, 3), 4.0, 20)), by.get(((6, 3), 4.0, 100))
    if a and b:
        ratios["eigen_time_100_vs_20_modes_coarse"] = (
            b["stage_seconds"]["eigen"] / a["stage_seconds"]["eigen"]
        )
    c = by.get(((8, 4), 2.0, 20))
    if a and c:
        ratios["total_time_medium_vs_coarse_20_modes"] = c["seconds"] / a["seconds"]
        ratios["dof_medium_vs_coarse"] = c["n_dof"] / a["n_dof"]
    if args.json:
        print(json.dumps({"rows": rows, "ratios": ratios}))
    else:
        for k, v in ratios.items():
            print(f"{k}: {v:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
