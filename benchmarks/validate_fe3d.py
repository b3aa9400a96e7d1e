"""Physics sanity of the built-in FE tyre (issue 3 item 2).

Measures, on the default 0.8/4 deg mesh unless ``--quick``:
- unloaded (n, 0) radial family (paper Fig. 2: first radial modes ~80-100 Hz),
- vertical stiffness (N/mm), patch length x width (mm), total static contact force,
- loaded vs unloaded first 20 frequencies (Fig. 3), 2750 N vs 4350 N,
- Eulerian eigenfrequencies vs speed: modes below 300 Hz at 0/60/100 km/h (Fig. 4),
- mesh convergence of the first 20 unloaded frequencies (meridian and circumference).
Builds go through the cache (``$CONTACTSIM_CACHE_DIR``), so reruns are fast.

    python benchmarks/validate_fe3d.py [--quick] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from contactsim.tyres.fe3d import cached_build_fe3d, mode_table, radial_family

DEFAULT_MESH = dict(contact_spacing_deg=0.8, spacing_deg=4.0, meridian_refinement=(10, 5))
QUICK_MESH = dict(contact_spacing_deg=4.0, spacing_deg=12.0, meridian_refinement=(6, 3))


def _build(load, n_modes, mesh, progress):
    t0 = time.perf_counter()
    basis, info = cached_build_fe3d(load_N=load, n_modes=n_modes, progress=progress, **mesh)
    info["wall_seconds_this_run"] = time.perf_counter() - t0
    return basis, info


def eulerian_counts(basis, speeds_kmh=(0.0, 60.0, 100.0), f_max=300.0):
    """Number of Eulerian eigenfrequencies below f_max (Hz) at each speed (km/h)."""
    from contactsim.rolling import RollingModel, RollingTyre

    model = RollingModel.from_basis(basis, nodes="contact")
    out = {}
    for v in speeds_kmh:
        tyre = RollingTyre.from_speed(model, v)
        f = np.asarray(tyre.eigenfrequencies())
        out[f"{v:g}"] = int(np.sum((f > 0) & (f < f_max)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse mesh only (a smoke run)")
    ap.add_argument("--json", action="store_true", help="print the results as JSON")
    ap.add_argument("--modes", type=int, default=600, help="modes of the default builds")
    args = ap.parse_args(argv)
    prog = not args.json
    mesh = QUICK_MESH if args.quick else DEFAULT_MESH
    n_modes = 60 if args.quick else args.modes
    res: dict = {"mesh": {k: list(v) if isinstance(v, tuple) else v for k, v in mesh.items()}}
    bu, iu = _build(0.0, n_modes, mesh, prog)
    bl, il = _build(2750.0, n_modes, mesh, prog)
    tab_u = mode_table(bu)
    res["unloaded_n0_family_hz"] = radial_family(bu, n_max=8, table=tab_u)
    res["unloaded_first20_hz"] = [round(f, 2) for f in bu.frequencies_hz[:20]]
    res["unloaded_first20_kind"] = [f"{r['kind'][0]}{r['n']}" for r in tab_u[:20]]
    res["loaded_first20_hz"] = [round(f, 2) for f in bl.frequencies_hz[:20]]
    res["loaded_over_unloaded_first50_median"] = float(
        np.median(bl.frequencies_hz[:50] / bu.frequencies_hz[:50])
    )
    for key in (
        "static_contact_force_N",
        "vertical_stiffness_N_per_mm",
        "vertical_stiffness_tangent_N_per_mm",
        "deflection_mm",
        "patch_length_mm",
        "patch_width_mm",
        "n_dof",
        "n_modes",
        "max_frequency_hz",
        "build_seconds",
        "stage_seconds",
        "tyre_mass_kg",
        "rolling_radius_m",
    ):
        res[f"loaded_{key}"] = il.get(key)
    res["unloaded_build_seconds"] = iu["build_seconds"]
    # 4350 N (fewer modes: the comparison is on the lowest 50)
    b2, i2 = _build(4350.0, 50 if not args.quick else 30, mesh, prog)
    k = min(50, b2.n_modes)
    res["f4350_over_f2750_first50"] = {
        "median": float(np.median(b2.frequencies_hz[:k] / bl.frequencies_hz[:k])),
        "max_abs_dev": float(np.max(np.abs(b2.frequencies_hz[:k] / bl.frequencies_hz[:k] - 1))),
    }
    res["loaded4350_vertical_stiffness_N_per_mm"] = i2["vertical_stiffness_N_per_mm"]
    res["loaded4350_patch_mm"] = [i2["patch_length_mm"], i2["patch_width_mm"]]
    res["loaded4350_first20_hz"] = [round(f, 2) for f in b2.frequencies_hz[:20]]
    res["eulerian_modes_below_300Hz"] = {
        "loaded": eulerian_counts(bl),
        "unloaded": eulerian_counts(bu),
    }
    # mesh convergence of the first 20 unloaded frequencies
    conv = []
    grid = (
        [((4, 2), 4.0, 12.0), ((6, 3), 4.0, 12.0), ((8, 4), 4.0, 12.0)]
        if args.quick
        else [((6, 3), 0.8, 4.0), ((10, 5), 0.8, 4.0), ((14, 7), 0.8, 4.0), ((10, 5), 0.8, 2.0)]
    )
    for mer, cs, s in grid:
        m = dict(contact_spacing_deg=cs, spacing_deg=s, meridian_refinement=mer)
        b, i = _build(0.0, 20, m, prog)
        conv.append(
            {
                "meridian": list(mer),
                "contact_spacing_deg": cs,
                "spacing_deg": s,
                "n_dof": i["n_dof"],
                "first20_hz": [round(f, 2) for f in b.frequencies_hz[:20]],
            }
        )
    res["mesh_convergence_unloaded"] = conv
    if args.json:
        print(json.dumps(res))
    else:
        for k_, v in res.items():
            print(f"{k_}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
