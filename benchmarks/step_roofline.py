"""The 1 mm grid's step against its minimum work (issue 25, docs/performance.md).

The main job's configuration (``RunOptions.converged()``: ``builtin:fe3d``, 1 mm grid,
viscoelastic tread, suspension axle, ``sma-0-11-map``, 80 km/h, dt auto 9e-5 s), static
start, ``--duration`` s. Measured, single-threaded (BLAS held at one thread as the loop
does), process CPU time:

- the step (the loop's CPU time a step), its CG iterations on the near-field operator
  ``A`` and its exact products ``C f`` (counted);
- one exact product ``C f`` (the layer's FFT pair + the structure's low-rank product),
  one product with ``A`` (sparse, from the cells in contact; and from every cell), the
  modal update (``L z`` and ``R df``, complex128), each on the run's last forces;
- their minimum work: floating-point operations and bytes each must touch, and the rate
  achieved (GFlop/s, GB/s).

The step's floor is taken as one exact product plus the modal update: every step needs
the exact gaps of its road once and the modal state's update once; the ratio of the
measured step to it is the step's distance from that floor. The CPU model is printed
with every figure.

    python benchmarks/step_roofline.py --json
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the benchmarks' helpers
from _machine import cpu_model  # noqa: E402


def _cpu_time(fn, reps: int) -> float:
    """Process CPU seconds of one call (the median of ``reps`` timed blocks of calls)."""
    fn()
    per = []
    for _ in range(5):
        t = time.process_time()
        for _ in range(reps):
            fn()
        per.append((time.process_time() - t) / reps)
    return float(np.median(per))


def measure(duration: float) -> dict:
    from contactsim.contact import _fft_layer, prepare_run
    from contactsim.options import RunOptions
    from contactsim.roads import map_of

    o = RunOptions.from_keywords(duration=duration, start="static").converged()
    run = prepare_run("builtin:fe3d", map_of("sma-0-11"), 80.0, o)
    run.load_kernel()
    calls = {"fft": 0}
    convolve = _fft_layer.FFTLayer._convolve

    def counted(self, *a, **k):
        calls["fft"] += 1
        return convolve(self, *a, **k)

    _fft_layer.FFTLayer._convolve = counted
    try:
        c0 = time.process_time()
        res = run.execute()
        cpu = time.process_time() - c0
    finally:
        _fft_layer.FFTLayer._convolve = convolve
    n = res.params["steps"]
    # the frames the loop keeps (REGULAR_FRAMES) each cost a displacement (one FFT pair)
    frames = int(res.frame_index.size)
    exact = (calls["fft"] - frames) / n
    op, fg, system = run.op, run.fine, run.system
    f = np.ascontiguousarray(res.node_force[-1], float)
    nnz = int(np.count_nonzero(f))
    A = op.near_operator()
    t_C = _cpu_time(lambda: op(f), 200)
    t_fft = _cpu_time(lambda: op.layer.apply_masked(f, fg.mask), 200)
    t_struct = _cpu_time(lambda: op._structure("C", f), 400)
    A.select(None)
    t_A_all = _cpu_time(lambda: A(f), 400)
    sub = np.flatnonzero(f > 0)
    A.select(sub)
    fs = f[sub]
    t_A_contact = _cpu_time(lambda: A(fs), 400)
    A.select(None)
    z = np.ascontiguousarray(np.ones(system.L.shape[1], complex))
    x = np.ascontiguousarray(fg.W.T @ f - run.f0)
    L, R = system.L, system.R
    t_modal = _cpu_time(lambda: (L @ z, R @ x), 400)
    # minimum work (flops and bytes) of each piece
    Px, Py = op.layer.shape_padded
    nx = op.layer.nx
    nc, nm = L.shape
    taps = int(np.count_nonzero(A.S))
    # pruned rfft2 / irfft2 pair (FFTLayer._convolve): nx row transforms of Py (real) and
    # Py/2+1 column transforms of Px (complex), forward and back: 2.5 N log2 N a real
    # transform, 5 N log2 N a complex one
    fft_flops = 2 * (2.5 * nx * Py * math.log2(Py) + 5 * Px * (Py // 2 + 1) * math.log2(Px))
    fft_bytes = 2 * (8 * nx * Py + 16 * Px * (Py // 2 + 1))
    struct_flops = 2 * nc * nc + 4 * 3 * fg.n
    struct_bytes = 8 * nc * nc + 3 * 12 * fg.n
    stencil_flops = 2 * taps * nnz + 2 * nc * nc
    stencil_bytes = 4 * nc * nc + 4 * (fg.n + (nx + 12) * (fg.shape[1] + 12))
    modal_flops = 8 * nc * nm + 4 * nm * nc
    modal_bytes = 2 * 16 * nc * nm
    floor = t_C + t_modal
    step = cpu / n
    gf = 1e-9

    def rate(flops, nbytes, t):
        return {"gflop_s": round(gf * flops / t, 2), "gb_s": round(gf * nbytes / t, 2)}

    return {
        "case": f"builtin:fe3d, converged configuration, 1 mm ({fg.n} cells, {nnz} in contact "
        f"at the last step), {nm} modes on {nc} FE nodes, static start, {n} steps of "
        f"{run.params.dt_s:.3g} s",
        "cpu": cpu_model(),
        "load_average": os.getloadavg()[0],
        "step_ms": 1e3 * step,
        "cg_iterations_per_step": float(np.mean(res.iterations[1:])),
        "exact_products_per_step": exact,
        "exact_product_ms": 1e3 * t_C,
        "exact_product_fft_ms": 1e3 * t_fft,
        "exact_product_structure_ms": 1e3 * t_struct,
        "near_product_contact_ms": 1e3 * t_A_contact,
        "near_product_all_cells_ms": 1e3 * t_A_all,
        "modal_update_ms": 1e3 * t_modal,
        "floor_ms": 1e3 * floor,
        "step_over_floor": step / floor,
        "accounted_ms": 1e3 * (exact * t_C + res.iterations[1:].mean() * t_A_contact + t_modal),
        "work": {
            "fft_pair": {
                "mflop": round(1e-6 * fft_flops, 2),
                "mbyte": round(1e-6 * fft_bytes, 2),
                **rate(fft_flops, fft_bytes, t_fft),
            },
            "structure": {
                "mflop": round(1e-6 * struct_flops, 2),
                "mbyte": round(1e-6 * struct_bytes, 2),
                **rate(struct_flops, struct_bytes, t_struct),
            },
            "near_product_contact": {
                "taps": taps,
                "mflop": round(1e-6 * stencil_flops, 2),
                "mbyte": round(1e-6 * stencil_bytes, 2),
                **rate(stencil_flops, stencil_bytes, t_A_contact),
            },
            "modal_update": {
                "mflop": round(1e-6 * modal_flops, 2),
                "mbyte": round(1e-6 * modal_bytes, 2),
                **rate(modal_flops, modal_bytes, t_modal),
            },
        },  # fmt: skip
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=0.05, help="simulated time, s")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    a = p.parse_args(argv)
    out = measure(a.duration)
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
