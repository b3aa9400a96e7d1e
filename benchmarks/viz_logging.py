"""Cost of writing a run to Rerun (contactsim.viz.log_result) vs the run itself.

Two parts, measured in one run:
1. synthetic results of (steps, contact nodes) sizes: log time, file size, frames;
2. if the contact engine is installed (``contactsim.simulate``), a real simulation on the
   built-in tyre: simulation time, log time (flat strip; with the tyre surface; with the
   road strip, whose heights ``contactsim.study.viewer_inputs`` samples in
   ``road_strip_s``), and their ratio ``log_over_sim``.

Usage: ``python benchmarks/viz_logging.py [--json] [--sizes 2000x100 5000x400]
[--tyre builtin:ring-loaded] [--duration 0.2] [--dt 1e-4] [--speed-kmh 60]``
(durations in s, speed in km/h).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))


class _Result:
    """Arrays with SimulationResult's field names (no engine needed)."""

    def __init__(self, nt, nc, dt=1e-4, seed=0):
        rng = np.random.default_rng(seed)
        nx = max(2, int(np.sqrt(nc * 2)))
        ny = max(1, nc // nx)
        nc = nx * ny
        gx, gy = np.meshgrid(
            np.linspace(-0.06, 0.06, nx), np.linspace(-0.05, 0.05, ny), indexing="ij"
        )
        self.node_xy = np.column_stack([gx.ravel(), gy.ravel()])
        self.node_z = -0.3 + 0.5 * self.node_xy[:, 0] ** 2
        self.t = np.arange(nt) * dt
        r2 = (self.node_xy[:, 0] / 0.05) ** 2 + (self.node_xy[:, 1] / 0.045) ** 2
        base = np.where(r2 < 1, 1 - r2, 0.0)
        self.node_force = base * (1 + 0.3 * rng.standard_normal((nt, nc))).clip(0) * 10.0
        self.node_disp = 1e-4 * rng.standard_normal((nt, nc))
        self.total_force = self.node_force.sum(1)
        w = np.maximum(self.total_force, 1e-12)
        self.centroid = np.column_stack(
            [
                (self.node_force * self.node_xy[:, 0]).sum(1) / w,
                (self.node_force * self.node_xy[:, 1]).sum(1) / w,
            ]
        )
        self.contact_area = (self.node_force > 0).sum(1) * 1e-4
        self.residual = np.zeros(nt)
        self.iterations = np.ones(nt, dtype=int)
        self.params = {"speed_kmh": 60.0, "road_z": -0.3}


def synthetic_rows(sizes, tmp: Path):
    from contactsim.viz import log_result

    rows = []
    log_result(_Result(20, 10), tmp / "warmup.rrd")  # imports
    for nt, nc in sizes:
        r = _Result(nt, nc)
        path = tmp / f"syn_{nt}_{nc}.rrd"
        st = log_result(r, path)
        rows.append(
            {
                "case": "synthetic",
                "steps": int(nt),
                "contact_nodes": int(r.node_xy.shape[0]),
                "frames": int(st.n_frames),
                "log_s": st.seconds,
                "file_mb": st.file_bytes / 1e6,
                "log_us_per_step": 1e6 * st.seconds / nt,
            }
        )
    return rows


def simulation_row(args, tmp: Path):
    try:
        from contactsim import resolve_model as resolve
        from contactsim.contact import simulate
        from contactsim.study import viewer_inputs
        from contactsim.viz import log_result
    except ImportError as exc:
        return {"case": "simulation", "skipped": f"engine not available: {exc}"}
    tyre = resolve(args.tyre)
    t0 = time.perf_counter()
    res = simulate(
        tyre,
        "flat" if args.road is None else args.road,
        speed_kmh=args.speed_kmh,
        duration=args.duration,
        dt=args.dt,
    )
    sim_s = time.perf_counter() - t0
    # warm the kernels once so sim_s is the run, not the Numba compilation
    t0 = time.perf_counter()
    res = simulate(tyre, args.road, speed_kmh=args.speed_kmh, duration=args.duration, dt=args.dt)
    sim_s = time.perf_counter() - t0
    # the road heights under the patch, computed outside the viewer (as the CLI does)
    t0 = time.perf_counter()
    inputs = viewer_inputs(res, road="flat" if args.road is None else args.road)
    inputs_s = time.perf_counter() - t0
    # best of two: the first call also pays one-off imports
    st = min(
        (log_result(res, tmp / "sim.rrd") for _ in range(2)),
        key=lambda s: s.seconds,
    )
    st_t = min(
        (log_result(res, tmp / "sim_tyre.rrd", tyre=tyre) for _ in range(2)),
        key=lambda s: s.seconds,
    )
    st_r = min(
        (log_result(res, tmp / "sim_road.rrd", **inputs) for _ in range(2)),
        key=lambda s: s.seconds,
    )
    return {
        "case": f"simulation {args.tyre} {args.speed_kmh:g} km/h",
        "steps": int(len(res.t)),
        "contact_nodes": int(res.node_xy.shape[0]),
        "frames": int(st.n_frames),
        "sim_s": sim_s,
        "log_s": st.seconds,
        "log_with_tyre_s": st_t.seconds,
        "road_strip_s": inputs_s,
        "log_with_road_s": st_r.seconds,
        "log_over_sim": st.seconds / sim_s,
        "log_with_tyre_over_sim": st_t.seconds / sim_s,
        "file_mb": st_t.file_bytes / 1e6,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument(
        "--sizes",
        nargs="*",
        default=["2000x100", "5000x400", "20000x1000"],
        help="STEPSxNODES of the synthetic results",
    )
    ap.add_argument("--tyre", default="builtin:ring-loaded")
    ap.add_argument("--road", default="sma-0-11", help="road spec of the real run")
    ap.add_argument("--duration", type=float, default=0.2, help="s")
    ap.add_argument("--dt", type=float, default=1e-4, help="s")
    ap.add_argument("--speed-kmh", type=float, default=60.0, help="km/h")
    args = ap.parse_args(argv)
    sizes = [tuple(int(v) for v in s.lower().split("x")) for s in args.sizes]
    with tempfile.TemporaryDirectory() as d:
        rows = synthetic_rows(sizes, Path(d))
        rows.append(simulation_row(args, Path(d)))
    if args.json:
        print(json.dumps({"benchmark": "viz_logging", "rows": rows}, indent=1))
    else:
        for r in rows:
            print(
                "  ".join(
                    f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()
                )
            )


if __name__ == "__main__":
    main()
