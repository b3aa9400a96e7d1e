"""Benchmark of sweeps on Dask: cases/s, the speed-up of 2 workers over 1, and the time
saved by sharing the per-(tyre, speed) preparation (model load and eigen-solve).

A sweep of ``--tyre`` (default builtin:ring-loaded) at ``--speeds`` km/h on one texture
road with ``--seeds`` seeds, ``--duration`` s at dt = 1e-4 s, on loopback process
LocalClusters of 1 and 2 workers. Every worker is first warmed (imports, model build,
Numba cache), then the timed sweeps run (in-memory stores): shared preparation on 1 and
on 2 workers, and on 2 workers with every case preparing its own system. Cluster start
and warm-up times are reported apart. All timings in one run, with the problem sizes.

Usage: python benchmarks/sweep.py [--json] [--tyre SPEC] [--speeds 40,60,80] [--seeds 4]
[--duration 0.1]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

ROAD = "texture:preset=sma-0-11,length=4m"


def _warm_worker(tyre: str) -> float:
    """Imports, model build and the Numba kernels on one worker; returns its time, s."""
    t0 = time.perf_counter()
    from contactsim.contact import simulate

    simulate(tyre, ROAD + ",seed=99", speed_kmh=40.0, duration=0.002, dt=1e-4)
    return time.perf_counter() - t0


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true")
    p.add_argument("--tyre", default="builtin:ring-loaded")
    p.add_argument("--speeds", default="40,60,80", help="km/h, comma-separated")
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--duration", type=float, default=0.1, help="s per case")
    args = p.parse_args(argv)

    from contactsim.sweep import local_client, run_sweep
    from contactsim.sweep._case import load_model, prepare_system

    speeds = [float(v) for v in args.speeds.split(",")]
    spec = {
        "tyre": [args.tyre],
        "speed_kmh": speeds,
        "road": [ROAD],
        "seed": list(range(1, args.seeds + 1)),
        "duration": args.duration,
        "dt": 1e-4,
    }
    warm = dict(spec, speed_kmh=[speeds[0]], seed=[99], duration=0.01)
    n_cases = len(speeds) * args.seeds
    row: dict = {
        "tyre": args.tyre,
        "cases": n_cases,
        "speeds": len(speeds),
        "seeds": args.seeds,
        "steps_per_case": int(round(args.duration / 1e-4)),
        "cores": os.cpu_count(),
    }
    # one preparation in this process: what sharing saves per case
    opts = {"steady_convective": False, "alpha": 30.0, "beta": 1e-4, "damping_form": "paper"}
    load_model(args.tyre)  # imports, first build
    model, row["model_load_s"] = _timed(lambda: load_model(args.tyre))
    _, row["eigen_solve_s"] = _timed(lambda: prepare_system(args.tyre, speeds[0], opts, model))

    walls = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        with local_client(workers, processes=True) as client:
            row[f"cluster_start_{workers}w_s"] = time.perf_counter() - t0
            # every worker warmed (imports, Numba cache), then a one-case sweep
            row[f"worker_warmup_{workers}w_s"] = max(client.run(_warm_worker, args.tyre).values())
            run_sweep(warm, client=client)
            ds, walls[workers] = _timed(lambda c=client: run_sweep(spec, client=c))
            assert int(ds["done"].sum()) == n_cases
            if workers == 2:
                _, walls["unshared"] = _timed(
                    lambda c=client: run_sweep(spec, client=c, share=False)
                )
    row["wall_1w_s"] = walls[1]
    row["wall_2w_s"] = walls[2]
    row["wall_2w_unshared_s"] = walls["unshared"]
    row["cases_per_s_1w"] = n_cases / walls[1]
    row["cases_per_s_2w"] = n_cases / walls[2]
    row["speedup_2w_over_1w"] = walls[1] / walls[2]
    row["sharing_saved_s"] = walls["unshared"] - walls[2]
    row["unshared_over_shared_ratio"] = walls["unshared"] / walls[2]
    if args.json:
        json.dump({"benchmark": "sweep", "rows": [row]}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        for k, v in row.items():
            print(f"{k:28s} {v:.4g}" if isinstance(v, float) else f"{k:28s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
