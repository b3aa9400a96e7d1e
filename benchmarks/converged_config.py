"""Convergence of the default configuration (issue 23, items 1 and 4).

The configuration (``contactsim simulate``'s default, ``--grid converged``):
``builtin:fe3d`` at its 2750 N, 80 km/h, 0.5 s, the suspension axle and the rolling start,
a regular contact grid, the viscoelastic tread, over the curated 2D map ``sma-0-11-map``
(SMA 0/11, 3 m x 160 mm, 1 mm cells, seed 101), dt auto (two cells, at most 2 mm, a step:
9e-5 s at 1 mm). Runs:

- ``g1``   the 1 mm grid: the default, the main job;
- ``g2``   the 2 mm grid;
- ``g05``  the 0.5 mm grid (the grid reference; at dt 2.25e-5 s, a quarter of g1's);
- ``g1-dt05``, ``g1-dt025``  the 1 mm grid at half and a quarter of its dt (4.5e-5 and
  2.25e-5 s: one cell and half a cell of road a step), the time step's convergence;
- ``g1-m400``  the 1 mm grid on the tyre's lowest 400 modes with the exact residual of
  the other 200 (``convergence.truncate``), the modes' convergence;
- ``g1-long``  the 1 mm grid over 1.0 s, the run length's;
- ``g1-s102``, ``g1-s103``  the 1 mm grid over two more maps of the same preset and size,
  seeds 102 and 103 (the seed-to-seed spread of the bands);
- ``g2-1d``  the 2 mm grid over the 1D profile ``sma-0-11`` (laterally uniform);
- ``g2-s102``, ``g2-s103``  the 2 mm grid over the maps of seeds 102 and 103;
- ``nodes``  the FE contact nodes over the 1D profile: the main job of 0.5 (the "before").

The 2 mm runs, ``g05`` and ``nodes`` were made before dt auto became two cells a step
(their dt is in the table: 4.5e-5 s at 2 mm); a rerun makes them at today's dt auto.
Each run is saved as ``<runs>/<name>.h5`` (tens of MB each, so not in the repository)
and skipped when that file exists (``--rerun`` redoes it); the table is made from the
files. Writes ``<out>/converged.json`` and ``<out>/converged-tables.md`` (the tables of
docs/convergence/converged.md).

Usage::

    nice -n 5 python benchmarks/converged_config.py --out docs/convergence --runs /tmp/cc
    python benchmarks/converged_config.py --out DIR --runs DIR --only g2 nodes --duration 0.1
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

RUNS = ("g2", "g1", "g05", "g2-1d", "g2-s102", "g2-s103", "nodes", "g1-dt05", "g1-dt025",
        "g1-m400", "g1-long", "g1-s102", "g1-s103")  # fmt: skip
#: grid spacing of each regular-grid run, mm (the rest: 2 mm)
SPACING_MM = {"g05": 0.5, **{n: 1.0 for n in RUNS if n.startswith("g1")}}
#: the time step of the runs not on dt auto, s: one cell and half a cell a step at 1 mm
DT_S = {"g1-dt05": 1e-3 / (80 / 3.6), "g1-dt025": 0.5e-3 / (80 / 3.6)}
#: the simulated time of the runs not of --duration, s
DURATION_S = {"g1-long": 1.0}
#: modes of the runs on a truncated tyre (with the exact residual of the rest)
MODES = {"g1-m400": 400}


def _road(name: str):
    from contactsim.roads import road_from_spec, texture_road

    if name == "g2-1d" or name == "nodes":
        return road_from_spec("sma-0-11")
    if "-s" in name:
        seed = int(name.split("-s")[1])
        return texture_road("sma-0-11", seed=seed, length=3.0, spacing=1e-3, width=0.16, dy=1e-3)
    return road_from_spec("sma-0-11-map")


def _progress(name: str):
    from tqdm import tqdm

    bar = tqdm(desc=name, unit="step", mininterval=5.0)

    def cb(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    return cb


def _run(name: str, duration: float, path: Path) -> float:
    from contactsim import simulate

    kw = {} if name == "nodes" else {"grid_mm": SPACING_MM.get(name, 2.0), "tread": "viscoelastic"}
    if name in DT_S:
        kw["dt"] = DT_S[name]
    tyre = "builtin:fe3d"
    if name in MODES:
        import sys

        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from contactsim import resolve_model
        from convergence import truncate

        tyre = truncate(resolve_model(tyre), MODES[name])
    t0 = time.perf_counter()
    res = simulate(
        tyre,
        _road(name),
        speed_kmh=80.0,
        duration=DURATION_S.get(name, duration),
        start="rolling",
        progress=_progress(name),
        **kw,
    )
    wall = time.perf_counter() - t0
    res.params["wall_s"] = wall
    res.save(path)
    return wall


def _row(path: Path) -> dict:
    from contactsim import SimulationResult

    r = SimulationResult.load(path)
    s = r.summary()
    F = r.total_force - np.mean(r.total_force)
    spec = np.abs(np.fft.rfft(F)) ** 2
    f = np.fft.rfftfreq(F.size, float(r.t[1] - r.t[0]))
    above = float(spec[f > 4000].sum() / spec[1:].sum())
    b = s["third_octave"]
    return {
        "steps": s["steps"],
        "dt_s": float(r.t[1] - r.t[0]),
        "runtime_s": s["runtime_s"],
        "mean_N": s["mean_force_N"],
        "std_N": s["std_force_N"],
        "peak_N": s["peak_force_N"],
        "peak_band_limited_N": s["peak_force_band_limited_N"],
        "band_limit_hz": s["band_limit_hz"],
        "area_mm2": s["mean_contact_area_mm2"],
        "variance_above_4khz": above,
        "trusted_band_hz": b.get("trusted_band_hz"),
        "centre_hz": b["centre_hz"],
        "level_db": b["level_db"],
    }


def _db(rows: dict, name: str) -> dict[float, float]:
    r = rows[name]
    pairs = zip(r["centre_hz"], r["level_db"], strict=True)
    return {round(c): v for c, v in pairs if v is not None}


def _table(rows: dict) -> list[str]:
    names = [n for n in RUNS if n in rows]
    lines = [
        "| quantity | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for key, fmt in (("dt_s", "{:.3g}"), ("std_N", "{:.1f}"), ("peak_N", "{:.0f}"),
                     ("peak_band_limited_N", "{:.0f}"),
                     ("area_mm2", "{:.0f}"), ("variance_above_4khz", "{:.1%}"),
                     ("runtime_s", "{:.0f}")):  # fmt: skip
        vals = [rows[n][key] for n in names]
        cells = [fmt.format(v) if v is not None and math.isfinite(v) else "-" for v in vals]
        lines.append(f"| {key} | " + " | ".join(cells) + " |")
    lines.append("")
    ref = next((n for n in ("g05", "g1") if n in rows), names[0])
    levels = {n: _db(rows, n) for n in names}
    centres = sorted(set().union(*[set(v) for v in levels.values()]))
    lines.append(f"1/3-octave levels, dB re 1 N (mean removed), and each run minus {ref}:")
    lines.append("")
    lines.append("| band, Hz | " + " | ".join(f"{n}" for n in names) + " | "
                 + " | ".join(f"{n} - {ref}" for n in names if n != ref)
                 + " | seed spread (max - min of g2, g2-s102, g2-s103) |")  # fmt: skip
    lines.append("|---|" + "---|" * (2 * len(names)))
    for c in centres:
        vals = [levels[n].get(c) for n in names]
        diffs = [
            None if levels[n].get(c) is None or levels[ref].get(c) is None
            else levels[n][c] - levels[ref][c]
            for n in names if n != ref
        ]  # fmt: skip
        seeds = [levels[n][c] for n in ("g2", "g2-s102", "g2-s103") if c in levels.get(n, {})]
        spread = max(seeds) - min(seeds) if len(seeds) == 3 else None
        cell = [f"{v:.1f}" if v is not None else "-" for v in vals]
        cell += [f"{d:+.1f}" if d is not None else "-" for d in diffs]
        cell.append(f"{spread:.1f}" if spread is not None else "-")
        lines.append(f"| {c} | " + " | ".join(cell) + " |")
    lines += _one_mm_table(rows, levels, centres)
    return lines


def _one_mm_table(rows: dict, levels: dict, centres: list) -> list[str]:
    """The 1 mm runs against g1: time step (against its finest), modes, run length and
    seeds."""
    dts = [n for n in ("g1", "g1-dt05", "g1-dt025") if n in rows]
    lines: list[str] = []
    if len(dts) == 3:  # the time step at 1 mm, against its finest
        lines += ["", "The time step at 1 mm, dB re 1 N, and each against g1-dt025 (dt 2.25e-5 s):",
                  "", "| band, Hz | g1 (9e-5 s) | g1-dt05 (4.5e-5 s) | g1-dt025 (2.25e-5 s) | "
                  "g1 - g1-dt025 | g1-dt05 - g1-dt025 |", "|---|---|---|---|---|---|"]  # fmt: skip
        for c in centres:
            v = [levels[n].get(c) for n in dts]
            if any(x is None for x in v):
                continue
            lines.append(f"| {c} | {v[0]:.1f} | {v[1]:.1f} | {v[2]:.1f} | "
                         f"{v[0] - v[2]:+.2f} | {v[1] - v[2]:+.2f} |")  # fmt: skip
    others = [n for n in ("g1-m400", "g1-long", "g1-s102", "g1-s103") if n in rows]
    if "g1" in rows and others:
        seeds = [n for n in ("g1", "g1-s102", "g1-s103") if n in rows]
        lines += ["", "Modes, run length and seeds at 1 mm, each minus g1 (dB), and the seed "
                  "spread (max - min of g1, g1-s102, g1-s103):", "",
                  "| band, Hz | g1 | " + " | ".join(f"{n} - g1" for n in others)
                  + " | seed spread |", "|---|---|" + "---|" * (len(others) + 1)]  # fmt: skip
        for c in centres:
            if levels["g1"].get(c) is None:
                continue
            g = levels["g1"][c]
            d = [levels[n].get(c) for n in others]
            cell = ["-" if x is None else f"{x - g:+.2f}" for x in d]
            sv = [levels[n][c] for n in seeds if c in levels[n]]
            spread = f"{max(sv) - min(sv):.1f}" if len(seeds) == 3 and len(sv) == 3 else "-"
            lines.append(f"| {c} | {g:.1f} | " + " | ".join(cell) + f" | {spread} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="folder for the runs and the table")
    p.add_argument("--runs", required=True, help="folder for the runs' result files")
    p.add_argument("--only", nargs="*", choices=RUNS, default=list(RUNS))
    p.add_argument("--duration", type=float, default=0.5, help="simulated time, s")
    p.add_argument("--rerun", action="store_true", help="redo runs whose file exists")
    args = p.parse_args(argv)
    out = Path(args.out)
    runs = Path(args.runs)
    out.mkdir(parents=True, exist_ok=True)
    runs.mkdir(parents=True, exist_ok=True)
    for name in args.only:
        path = runs / f"{name}.h5"
        if path.exists() and not args.rerun:
            continue
        print(f"[converged_config] {name} ...", flush=True)
        wall = _run(name, args.duration, path)
        print(f"[converged_config] {name}: {wall:.0f} s", flush=True)
    rows = {n: _row(runs / f"{n}.h5") for n in RUNS if (runs / f"{n}.h5").exists()}
    (out / "converged.json").write_text(json.dumps(rows, indent=1) + "\n")
    (out / "converged-tables.md").write_text("\n".join(_table(rows)) + "\n")
    print("\n".join(_table(rows)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
