"""Reproduction of the paper's study (Figs. 3, 4, 6, 7 and its contact-force conclusions).

:func:`run_paper_study` computes, for an unloaded and a loaded tyre (and a second, heavier
load for Fig. 3):

- Fig. 3: the 50 lowest eigenfrequencies of the non-rotating tyre per load, Hz;
- Fig. 4: the Eulerian eigenfrequencies vs mode number at 0, 60 and 100 km/h, using the
  paper's spin values Omega = 0, 55.7 and 87.8 rad/s (they imply rolling radii of 0.299 m
  and 0.316 m, CONVENTIONS section 3: the paper's Omega is used, not V / R);
- Figs. 6-7: the vertical Green's functions g11, g22, g33, g44, g31, g41 at the paper's
  nodes 1-4 (node 1 at the contact centre, node 2 at 0.038 m axial offset, nodes 3 and 4 at
  -10.4 deg (leading) and +10.4 deg (trailing) material angle), dt = 1e-4 s, 0-0.02 s;
- contact forces of the loaded and the unloaded tyre on the same road at the same speeds
  (mean, peak and RMS force, spectra, force centroid);

then the metrics that decide each of the paper's conclusions (:func:`assess`) and writes
small PNGs (drawn by ``contactsim.viz``), ``summary.md`` and ``metrics.json``. Every number
in the summary comes from this run.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._config import StudyConfig
from ._metrics import contact_metrics, eigen_metrics, green_metrics, speed_metrics
from ._runner import (
    _build_heavy,
    _default_runner,
    _freqs_static,
    _resolve,
    contact_runs,
    rolling_runs,
    truncate_modes,
)
from ._summary import jsonable, load_labels, summary_markdown
from ._verdicts import assess

__all__ = ["run_paper_study"]


def run_paper_study(
    out: str | Path,
    config: StudyConfig | None = None,
    *,
    progress: bool = True,
    contact_runner: Callable[
        [RollingModel, str, float, float, float, float], SimulationResult | None  # noqa: F821
    ]
    | None = None,
) -> dict[str, Any]:
    """Compute the paper's study, write PNGs, ``summary.md`` and ``metrics.json`` to ``out``.

    Parameters
    ----------
    out : path
        Output directory (created).
    config : StudyConfig, optional
    progress : bool
        tqdm bar on stderr.
    contact_runner : callable, optional
        ``runner(tyre, road, speed_kmh, duration, dt, load_N) -> SimulationResult``; default
        ``contactsim.simulate``. None-returning or missing engines skip the contact part
        (the summary says so).

    Returns
    -------
    dict with ``metrics``, ``verdicts`` (list of dicts), ``files``, ``seconds``, ``notes``.
    """
    from .. import viz

    cfg = config or StudyConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    timings: dict[str, float] = {}
    notes: list[str] = []

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=6, desc="paper study", unit="part")

    def tick(label):
        timings[label] = time.perf_counter() - t_start - sum(timings.values())
        if bar is not None:
            bar.set_postfix_str(label)
            bar.update(1)

    tyres = {"unloaded": _resolve(cfg.unloaded), "loaded": _resolve(cfg.loaded)}
    heavy = _resolve(cfg.heavy)
    tick("tyres")
    if heavy is None and cfg.heavy_load_N:
        heavy, note = _build_heavy(cfg.loaded, float(cfg.heavy_load_N), cfg.n_fig3 + 20, progress)
        if note:
            notes.append(note)
        tick("heavy tyre")
    for name in list(tyres):
        tyres[name], dropped = truncate_modes(tyres[name], cfg.max_frequency_hz)
        if dropped:
            notes.append(
                f"{name} tyre: {dropped} modes above {cfg.max_frequency_hz:g} Hz "
                f"dropped ({tyres[name].omega.size} kept), as the paper's ~800 Hz"
            )
    if heavy is not None:
        heavy, _ = truncate_modes(heavy, cfg.max_frequency_hz)

    # Fig. 3
    freqs = {k: _freqs_static(v) for k, v in tyres.items()}
    if heavy is not None:
        freqs["heavy"] = _freqs_static(heavy)
    else:
        notes.append("no tyre at the second load: Fig. 3 shows unloaded and loaded only")
    metrics: dict[str, Any] = {"eigen": eigen_metrics(freqs, cfg.n_fig3)}
    files = [
        viz.plot_eigen_load(
            out / "fig3_eigen_load.png", freqs, n=cfg.n_fig3, labels=load_labels(tyres, heavy)
        )
    ]
    tick("fig3")

    # Figs. 4, 6, 7
    t = np.arange(int(round(cfg.duration / cfg.dt)) + 1) * cfg.dt
    nodes_all, speed_f, greens = rolling_runs(cfg, tyres, t, notes)
    metrics["speed"] = {k: speed_metrics(v, cfg.n_fig3) for k, v in speed_f.items()}
    metrics["green"] = {
        k: {v: green_metrics(t, g) for v, g in d.items()} for k, d in greens.items()
    }
    metrics["nodes"] = nodes_all
    files.append(
        viz.plot_eigen_speed(out / "fig4_eigen_speed.png", speed_f, n=cfg.n_fig4, spin=cfg.spin)
    )
    tick("fig4")
    for name, fig in (("unloaded", "fig6_green_unloaded.png"), ("loaded", "fig7_green_loaded.png")):
        files.append(viz.plot_green_grid(out / fig, t, greens[name], title=f"{name} tyre"))
    tick("green")

    # contact forces
    if cfg.contact_speeds_kmh:
        runner = contact_runner or _default_runner()
        if runner is None:
            notes.append("contact engine (contactsim.simulate) not available: contact part skipped")
        else:
            load = float(getattr(tyres["loaded"], "load_N", None) or 2750.0)
            runs = contact_runs(cfg, tyres, runner, load)
            metrics["contact"] = {name: {} for name in tyres}
            for (name, v), res in runs.items():
                metrics["contact"][name][v] = contact_metrics(
                    np.asarray(res.t),
                    np.asarray(res.total_force),
                    np.asarray(res.centroid)[:, 0],
                    t_skip=0.1 * cfg.contact_duration,
                )
            # base-10 1/3-octave centres (Hz) and levels (dB re 1 N) of each run's force
            spectra = {k: r.third_octave_spectrum(f_min=20.0) for k, r in runs.items()}
            files += viz.plot_contact_forces(out, runs, spectra)
    tick("contact")

    verdicts = assess(metrics)
    seconds = time.perf_counter() - t_start
    summary = summary_markdown(cfg, metrics, verdicts, notes, files, timings, seconds, tyres, heavy)
    (out / "summary.md").write_text(summary)
    (out / "metrics.json").write_text(json.dumps(jsonable(metrics), indent=1))
    tick("summary")
    if bar is not None:
        bar.close()
    return {
        "metrics": metrics,
        "verdicts": [v.__dict__ for v in verdicts],
        "files": [str(f) for f in files] + [str(out / "summary.md")],
        "seconds": seconds,
        "notes": notes,
    }
