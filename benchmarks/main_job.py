"""The README's main job phase by phase, as a user runs it: on fresh caches and warm.

The main job is ``contactsim simulate`` on its defaults (``builtin:fe3d``, 600 modes, 481
contact nodes, ``sma-0-11``, 80 km/h, 0.5 s at dt "auto" (4.95e-5 s: 10101 steps), rolling
start with its run-in, recursive engine). Each run is a
new Python process that times, wall and CPU: imports, model load, eigen-solve, static
solve (``prepare_run``: road, tread, static contact, FOH coefficients), kernel
load/compile (``Run.load_kernel``), the loop (``Run.execute``), HDF5 write and Rerun
write (with the viewer inputs). ``cold`` uses a new temporary ``NUMBA_CACHE_DIR`` and a
new eigen cache (``CONTACTSIM_CACHE_DIR``); ``warm`` repeats it on the caches ``cold``
filled. ``process_wall_s`` is the whole process as the parent saw it (interpreter start
included). Also: the number of kernel specialisations the job compiled, the loop's
steps/s and real-time factor, and the step time against the BLAS bound of its two
mat-vecs (``L z`` and ``R f``, numpy, single-threaded, in a separate process) in complex128
and complex64 (the bound of ``precision="single"``).

``--grid converged`` (the default since the CLI's default became it) times the main job
as ``contactsim simulate`` runs it: the regular 1 mm grid over ``sma-0-11-map`` with the
viscoelastic tread (``RunOptions.converged()``; dt auto 9e-5 s, 5556 steps, its run-in in
the set-up phase); ``--grid nodes`` the FE-node preview above. ``--compare-nodes`` runs
both, cold and warm, interleaved in one run, and prints both walls and their ratio
(``converged_over_nodes_warm``: the warm whole processes).

``--src PATH`` times another checkout's package (e.g. ``/work/main/src`` for the "before"
table); ``--cli`` also times ``python -m contactsim simulate`` itself, cold and warm.
The machine may be shared: CPU seconds are less noisy than wall seconds there.

Usage: python benchmarks/main_job.py [--json] [--cli] [--src PATH] [--duration 0.5]
[--grid converged|nodes] [--compare-nodes]
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the benchmarks' helpers
from _machine import cpu_model  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_SRC = HERE.parent / "src"
TYRE, ROAD, SPEED_KMH, DT = "builtin:fe3d", "sma-0-11", 80.0, "auto"


class _Clock:
    def __init__(self):
        self.rows = []

    def __call__(self, name, fn, *a, **k):
        w, c = time.perf_counter(), time.process_time()
        out = fn(*a, **k)
        self.rows.append(
            {
                "phase": name,
                "wall_s": time.perf_counter() - w,
                "cpu_s": time.process_time() - c,
            }
        )
        return out


def worker(duration: float, out_dir: str, grid: str = "nodes") -> dict:
    """One main job in this process, phase by phase (the parent starts a fresh one);
    ``grid`` "nodes" (the FE nodes over the 1D profile) or "converged" (the CLI's
    default)."""
    clock = _Clock()

    def imports():
        import contactsim.contact  # noqa: F401
        import contactsim.results  # noqa: F401
        import contactsim.roads  # noqa: F401
        from contactsim._models import resolve_model

        return resolve_model

    resolve_model = clock("imports", imports)
    from contactsim.contact import contact_system, prepare_run

    model = clock("model load", resolve_model, TYRE)
    kw = {"cache": True} if "cache" in inspect.signature(contact_system).parameters else {}
    system = clock("eigen-solve", contact_system, model, SPEED_KMH, **kw)
    eigen_source = system.info.get("eigen", {}).get("source", "computed (no cache)")
    if grid == "converged":
        from contactsim.options import RunOptions
        from contactsim.roads import map_of

        opts = RunOptions.from_keywords(duration=duration, dt=DT).converged()
        run = clock("static solve", prepare_run, system, map_of(ROAD), None, opts)
    else:
        run = clock("static solve", prepare_run, system, ROAD, duration=duration, dt=DT)
    clock("kernel load/compile", run.load_kernel)
    result = clock("loop", run.execute)
    loop_s = clock.rows[-1]["wall_s"]
    clock("HDF5 write", result.save, os.path.join(out_dir, "run.h5"))

    def rerun_write():
        from contactsim.study import viewer_inputs

        return result.log_rerun(
            os.path.join(out_dir, "run.rrd"), **viewer_inputs(result, road=run.road)
        )

    clock("Rerun write", rerun_write)
    from contactsim.contact import _kernels as K

    specs = {
        name: len(getattr(K, name).signatures)
        for name in dir(K)
        if hasattr(getattr(K, name), "signatures")
    }
    return {
        "grid": grid,
        "phases": clock.rows,
        "eigen_source": eigen_source,
        "n_modes": int(system.poles.size),
        "n_contact": int(run.params.n_contact),
        "run_in_steps": int(getattr(run, "start_info", {}).get("run_in_steps", 0)),
        "n_steps": int(run.n_steps),
        "loop_s": loop_s,
        "steps_per_s": run.n_steps / loop_s,
        "step_us": 1e6 * loop_s / run.n_steps,
        "realtime_factor_loop": run.params.duration_s / loop_s,
        "kernel_specialisations": int(sum(specs.values())),
        "kernel_specialisations_by_kernel": {k: v for k, v in specs.items() if v},
        "mean_force_N": float(result.summary()["mean_force_N"]),
    }


def blas_worker(reps: int = 400) -> dict:
    """Time ``L z`` and ``R f`` (complex128, numpy) on the main job's factors."""
    import numpy as np

    from contactsim._models import resolve_model
    from contactsim.contact import contact_system

    system = contact_system(resolve_model(TYRE), SPEED_KMH)
    L, R = system.L, system.R
    rng = np.random.default_rng(0)
    z = rng.standard_normal(L.shape[1]) + 1j * rng.standard_normal(L.shape[1])
    f = rng.standard_normal(R.shape[1])
    out = {}
    for name, ct, ft in (("", np.complex128, np.float64), ("_c64", np.complex64, np.float32)):
        Lc, Rc, zc, fc = L.astype(ct), R.astype(ct), z.astype(ct), f.astype(ft)
        Lc @ zc, Rc @ fc
        t = time.perf_counter()
        for _ in range(reps):
            Lc @ zc
            Rc @ fc
        out[f"blas_two_matvecs{name}_us"] = 1e6 * (time.perf_counter() - t) / reps
    return out


def _child(args: list[str], env: dict) -> tuple[dict | None, float, str]:
    t = time.perf_counter()
    p = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=3600
    )
    wall = time.perf_counter() - t
    if p.returncode != 0:
        return None, wall, (p.stderr.strip().splitlines() or ["(no stderr)"])[-1]
    return json.loads(p.stdout.strip().splitlines()[-1]), wall, ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--cli", action="store_true", help="also time the simulate CLI")
    ap.add_argument("--src", default=str(DEFAULT_SRC), help="package source to time")
    ap.add_argument("--duration", type=float, default=0.5, help="simulated time, s")
    ap.add_argument("--grid", choices=["converged", "nodes"], default="converged",
                    help="the main job's grid (default converged, the CLI's default)")  # fmt: skip
    ap.add_argument("--compare-nodes", action="store_true",
                    help="time the converged job and the FE-node preview in one run")  # fmt: skip
    ap.add_argument("--worker", choices=["job", "blas"], help=argparse.SUPPRESS)
    ap.add_argument("--out-dir", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker == "job":
        print(json.dumps(worker(args.duration, args.out_dir, args.grid)))
        return 0
    if args.worker == "blas":
        print(json.dumps(blas_worker()))
        return 0

    rows, errors = [], []
    with tempfile.TemporaryDirectory(prefix="contactsim-main-job-") as tmp:
        env = dict(os.environ)
        env["PYTHONPATH"] = args.src + os.pathsep + env.get("PYTHONPATH", "")
        env["NUMBA_CACHE_DIR"] = os.path.join(tmp, "numba")
        env["CONTACTSIM_CACHE_DIR"] = os.path.join(tmp, "cache")
        env.setdefault("MPLBACKEND", "Agg")
        me = str(Path(__file__).resolve())
        grids = ["converged", "nodes"] if args.compare_nodes else [args.grid]
        plan = [(g, label) for label in ("cold", "warm") for g in grids]
        for grid, label in plan:
            out, wall, err = _child(
                [me, "--worker", "job", "--out-dir", tmp, "--duration", str(args.duration),
                 "--grid", grid], env,
            )  # fmt: skip
            name = label if len(grids) == 1 else f"{label} {grid}"
            if out is None:
                errors.append(f"{name}: {err}")
                continue
            phases = out.pop("phases")
            row = {"run": name, "process_wall_s": wall, **out}
            for ph in phases:
                key = ph["phase"].replace(" ", "_").replace("/", "_")
                row[f"{key}_wall_s"] = ph["wall_s"]
                row[f"{key}_cpu_s"] = ph["cpu_s"]
            rows.append(row)
        blas_env = dict(env, OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1", OMP_NUM_THREADS="1")
        blas, _, err = _child([me, "--worker", "blas"], blas_env)
        if blas is None:
            errors.append(f"blas: {err}")
        if args.cli:
            cli_env = dict(env, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cli"))
            cli_env["CONTACTSIM_CACHE_DIR"] = os.path.join(tmp, "cache-cli")
            for label in ("cold", "warm"):
                t = time.perf_counter()
                p = subprocess.run(
                    [sys.executable, "-m", "contactsim", "simulate", "--json", "--no-progress"]
                    + ["--duration", str(args.duration), "--out", os.path.join(tmp, "cli.h5")],
                    capture_output=True,
                    text=True,
                    env=cli_env,
                    timeout=3600,
                )
                if p.returncode != 0:
                    errors.append(f"cli {label}: {p.stderr.strip()[-300:]}")
                    continue
                rows.append({"run": f"cli {label}", "process_wall_s": time.perf_counter() - t})
    # the BLAS bound is of the FE-node step (its two modal mat-vecs)
    warm = next((r for r in rows if r["run"].startswith("warm") and r.get("grid") == "nodes"), None)
    summary = {
        "benchmark": "main_job",
        "src": args.src,
        "duration_s": args.duration,
        "blas_threads": 1,
        "cpu": cpu_model(),
    }
    if args.compare_nodes:
        by = {r["run"]: r for r in rows}
        for label in ("cold", "warm"):
            c, n = by.get(f"{label} converged"), by.get(f"{label} nodes")
            if c is not None and n is not None:
                summary[f"converged_{label}_wall_s"] = c["process_wall_s"]
                summary[f"nodes_{label}_wall_s"] = n["process_wall_s"]
                summary[f"converged_over_nodes_{label}"] = c["process_wall_s"] / n["process_wall_s"]
    if blas is not None:
        summary.update(blas)
        if warm is not None:
            summary["step_over_blas_ratio"] = warm["step_us"] / blas["blas_two_matvecs_us"]
            summary["step_over_blas_c64_ratio"] = warm["step_us"] / blas["blas_two_matvecs_c64_us"]
    if errors:
        summary["errors"] = errors
    payload = {**summary, "rows": rows}
    if args.json:
        print(json.dumps(payload, indent=1))
    else:
        for r in rows:
            print(f"== {r['run']}: process {r['process_wall_s']:.2f} s wall")
            for k, v in r.items():
                if k.endswith("_wall_s") and k != "process_wall_s":
                    name = k[: -len("_wall_s")]
                    print(f"   {name:24s} {v:8.3f} s wall {r[name + '_cpu_s']:8.3f} s cpu")
            if "steps_per_s" in r:
                print(
                    f"   loop {r['steps_per_s']:.0f} steps/s ({r['step_us']:.0f} us/step), "
                    f"real-time factor {r['realtime_factor_loop']:.3g}; eigen "
                    f"{r['eigen_source']}; {r['kernel_specialisations']} kernel "
                    "specialisations"
                )
                print(f"   by kernel: {r['kernel_specialisations_by_kernel']}")
        for k, v in summary.items():
            print(f"{k}: {v}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
