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
small PNGs and ``summary.md``. Every number in the summary comes from this run.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "PAPER_SPIN",
    "PAPER_NODES",
    "select_paper_nodes",
    "green_metrics",
    "eigen_metrics",
    "contact_metrics",
    "assess",
    "truncate_modes",
    "run_paper_study",
    "StudyConfig",
]

#: The paper's spin per travel speed, rad/s (Sec. 4.3): 60 km/h -> 55.7, 100 km/h -> 87.8.
PAPER_SPIN = {0.0: 0.0, 60.0: 55.7, 100.0: 87.8}

#: The paper's nodes of Fig. 5: (material angle, rad; lateral offset, m).
PAPER_NODES = {
    1: (0.0, 0.0),
    2: (0.0, 0.038),
    3: (math.radians(-10.4), 0.0),
    4: (math.radians(10.4), 0.0),
}

#: Green's functions of Figs. 6-7 as (response node, excitation node).
PAPER_PAIRS = (
    ("g11", 1, 1),
    ("g22", 2, 2),
    ("g33", 3, 3),
    ("g44", 4, 4),
    ("g31", 3, 1),
    ("g41", 4, 1),
)


# ----------------------------------------------------------------------------- nodes
def select_paper_nodes(tyre, *, y_tol: float = 5e-3) -> dict[int, dict[str, Any]]:
    """Basis node ids nearest to the paper's nodes 1-4 on the outer tread.

    Parameters
    ----------
    tyre : ModalBasis or RollingModel
        For a RollingModel only its kept nodes (``node_ids``) are candidates.
    y_tol : float
        m; a paper node whose lateral offset has no tread line within this distance is
        reported as unavailable (an in-plane ring has only y = 0).

    Returns
    -------
    dict
        ``{label: {"id": int or None, "theta_deg": float, "y_m": float, "note": str}}`` with
        the angle and offset actually chosen.
    """
    given = getattr(tyre, "paper_nodes", None) or {
        int(k): int(v)
        for k, v in (getattr(tyre, "extra", None) or {}).get("paper_nodes", {}).items()
    }
    if given and all(k in given for k in PAPER_NODES):
        # the builder's own choice (the FE tyre records its nodes 1-4)
        ids = np.asarray(getattr(tyre, "node_ids", np.arange(len(tyre.theta_ref))), int)
        ref = np.asarray(getattr(tyre, "positions_ref", getattr(tyre, "nodes_ref", None)), float)
        out = {}
        for k in PAPER_NODES:
            nid = int(given[k])
            row = int(np.flatnonzero(ids == nid)[0]) if hasattr(tyre, "node_ids") else nid
            out[k] = {
                "id": nid,
                "theta_deg": math.degrees(float(tyre.theta_ref[row])),
                "y_m": float(ref[row, 1]),
                "note": "the tyre builder's paper node",
            }
        return out
    if hasattr(tyre, "modes") and hasattr(tyre, "section"):
        ids = np.arange(tyre.n_nodes)
        ref = np.asarray(tyre.nodes_ref, float)
        th = np.asarray(tyre.theta_ref, float)
        lines = tyre.section
    else:
        ids = np.asarray(tyre.node_ids, int)
        ref = np.asarray(tyre.positions_ref, float)
        th = np.asarray(tyre.theta_ref, float)
        lines = None
    r = np.hypot(ref[:, 0], ref[:, 2])
    out: dict[int, dict[str, Any]] = {}
    for label, (theta, y) in PAPER_NODES.items():
        dy = np.abs(ref[:, 1] - y)
        if dy.min() > y_tol:
            out[label] = {
                "id": None,
                "theta_deg": math.degrees(theta),
                "y_m": y,
                "note": f"no tread node within {y_tol * 1e3:.0f} mm of y = {y} m",
            }
            continue
        near = dy <= dy.min() + 1e-3
        if lines is not None:
            # the outermost circumferential line among those at this y
            cand_lines = np.unique(lines[near])
            r_line = np.array([r[lines == s].mean() for s in cand_lines])
            cand = lines == cand_lines[np.argmax(r_line)]
        else:
            cand = near & (r >= r[near].max() - 2e-3)
        dth = np.abs(np.angle(np.exp(1j * (th - theta))))
        dth[~cand] = np.inf
        k = int(np.argmin(dth))
        out[label] = {
            "id": int(ids[k]),
            "theta_deg": math.degrees(float(th[k])),
            "y_m": float(ref[k, 1]),
            "note": "",
        }
    return out


# ----------------------------------------------------------------------------- metrics
def _first_peak_time(t: np.ndarray, g: np.ndarray, frac: float = 0.5) -> float:
    """Time at which |g| first reaches ``frac`` of its maximum, s (wave arrival)."""
    a = np.abs(g)
    if a.max() <= 0:
        return float("nan")
    k = int(np.argmax(a >= frac * a.max()))
    if k == 0:
        return float(t[0])
    # linear interpolation between samples
    a0, a1 = a[k - 1], a[k]
    return float(t[k - 1] + (frac * a.max() - a0) / (a1 - a0) * (t[k] - t[k - 1]))


def _mean_period(t: np.ndarray, g: np.ndarray) -> float:
    """Period of the response as twice its first zero crossing, s (NaN if none).

    The crossing is the first sign change against the sign of the initial response (the
    first sample with |g| above 1 % of max |g|), linearly interpolated; for
    exp(-a t) sin(w t) it is pi / w, so the estimate is exactly 2 pi / w.
    """
    g = np.asarray(g, float)
    a = np.abs(g)
    if a.max() <= 0:
        return float("nan")
    k0 = int(np.argmax(a > 0.01 * a.max()))
    s0 = np.sign(g[k0])
    after = np.flatnonzero(np.sign(g[k0:]) == -s0)
    if after.size == 0:
        return float("nan")
    k = k0 + int(after[0])
    tz = t[k - 1] - g[k - 1] * (t[k] - t[k - 1]) / (g[k] - g[k - 1])
    return float(2.0 * tz)


def green_metrics(t: np.ndarray, g: dict[str, np.ndarray]) -> dict[str, float]:
    """Numbers of one tyre at one speed from its Green's functions (m/(N s)).

    Keys: ``peak_<gjl>`` max |g| over the window; ``init_peak_<gjl>`` max |g| in the first
    1.5 ms; ``period_<gjj>`` twice the first zero crossing (s); ``arrival_<g31|g41>`` time at which
    |g| first reaches half its maximum (s); ``asym_33_44`` = max|g33 - g44| / max|g33|.
    """
    out: dict[str, float] = {}
    early = t <= 1.5e-3
    for name, v in g.items():
        out[f"peak_{name}"] = float(np.max(np.abs(v)))
        out[f"init_peak_{name}"] = float(np.max(np.abs(v[early])))
        if name[1] == name[2]:
            out[f"period_{name}"] = _mean_period(t, v)
        else:
            out[f"arrival_{name}"] = _first_peak_time(t, v)
    if "g33" in g and "g44" in g:
        out["asym_33_44"] = float(np.max(np.abs(g["g33"] - g["g44"])) / np.max(np.abs(g["g33"])))
    if "g31" in g and "g41" in g:
        out["asym_31_41"] = float(np.max(np.abs(g["g31"] - g["g41"])) / np.max(np.abs(g["g31"])))
    return out


def eigen_metrics(freqs: dict[str, np.ndarray], n: int = 50) -> dict[str, float]:
    """Fig. 3 numbers from the lowest eigenfrequencies (Hz) per load label.

    ``freqs`` keys: ``"unloaded"``, ``"loaded"`` and optionally ``"heavy"``. Returns the
    fraction of mode ranks where the loaded frequency is below the unloaded one, the median
    and min/max of their ratio, and the median / max relative difference between the two
    loads.
    """
    out: dict[str, float] = {}
    fu = np.asarray(freqs["unloaded"])[:n]
    fl = np.asarray(freqs["loaded"])[:n]
    m = min(len(fu), len(fl))
    ratio = fl[:m] / fu[:m]
    out["n_compared"] = float(m)
    out["frac_loaded_below"] = float(np.mean(ratio < 1.0))
    out["median_ratio_loaded_unloaded"] = float(np.median(ratio))
    out["min_ratio_loaded_unloaded"] = float(np.min(ratio))
    out["max_ratio_loaded_unloaded"] = float(np.max(ratio))
    if "heavy" in freqs and freqs["heavy"] is not None:
        fh = np.asarray(freqs["heavy"])[:n]
        k = min(len(fh), len(fl))
        rel = np.abs(fh[:k] - fl[:k]) / fl[:k]
        out["median_rel_diff_heavy_loaded"] = float(np.median(rel))
        out["max_rel_diff_heavy_loaded"] = float(np.max(rel))
        out["frac_heavy_below_loaded"] = float(np.mean(fh[:k] < fl[:k]))
    return out


def speed_metrics(fs: dict[float, np.ndarray], n: int = 50, f_band: float | None = None):
    """Fig. 4 numbers for one tyre: ``fs`` maps speed (km/h) -> ascending Eulerian
    frequencies (Hz). Returns the median over the n lowest ranks of f(V)/f(0) per speed and
    the number of modes below ``f_band`` (default: the frequency of rank n/2 at 0 km/h, well
    inside the retained modes, so modes shifted down from above can be counted)."""
    f0 = np.asarray(fs[0.0])[:n]
    band = float(f0[max(len(f0) // 2 - 1, 0)]) if f_band is None else float(f_band)
    out: dict[str, float] = {"band_hz": band}
    for v, f in fs.items():
        f = np.asarray(f)
        k = min(len(f), len(f0))
        out[f"median_ratio_{v:g}"] = float(np.median(f[:k] / f0[:k]))
        out[f"modes_below_band_{v:g}"] = float(np.sum(f <= band))
    return out


def contact_metrics(
    t: np.ndarray,
    total: np.ndarray,
    centroid_x: np.ndarray,
    *,
    t_skip: float = 0.0,
    f_max: float = 1000.0,
) -> dict[str, float]:
    """Numbers of one contact run: mean, peak and RMS fluctuation of the total force (N),
    the spectral centroid of the force fluctuation below ``f_max`` (Hz: the tyre's modal
    range; above it texture and tread compliance dominate) and the mean force centroid x
    (mm). ``t_skip`` (s) drops an initial stretch."""
    m = t >= t[0] + t_skip
    f = np.asarray(total)[m]
    dt = float(np.median(np.diff(t)))
    fluct = f - f.mean()
    spec = np.abs(np.fft.rfft(fluct * np.hanning(len(f)))) ** 2
    freq = np.fft.rfftfreq(len(f), dt)
    band = freq <= f_max
    p = spec[band]
    sc = float(np.sum(freq[band] * p) / np.sum(p)) if np.sum(p) > 0 else float("nan")
    return {
        "mean_force_N": float(f.mean()),
        "peak_force_N": float(f.max()),
        "rms_fluct_N": float(np.sqrt(np.mean(fluct**2))),
        "spectral_centroid_hz": sc,
        "centroid_x_mm": 1e3 * float(np.mean(np.asarray(centroid_x)[m])),
    }


# ----------------------------------------------------------------------------- verdicts
@dataclass
class Verdict:
    """One of the paper's conclusions, the numbers that decide it and the decision."""

    claim: str
    holds: bool | None
    evidence: str
    criterion: str


def assess(m: dict[str, Any]) -> list[Verdict]:
    """Decide each of the paper's conclusions (see :func:`_assess`); a conclusion whose
    inputs are missing (a speed left out as unstable, a node unavailable) is reported as
    not decided (``holds=None``) instead of failing the report."""
    try:
        return _assess(m)
    except (KeyError, TypeError, IndexError) as exc:
        partial = []
        for key in ("eigen", "speed", "green", "contact"):
            if key in m:
                try:
                    partial.extend(_assess({key: m[key]}))
                except (KeyError, TypeError, IndexError) as exc2:
                    partial.append(
                        Verdict(
                            f"conclusions that need '{key}' data",
                            None,
                            f"not decided: missing {exc2!r}",
                            "-",
                        )
                    )
        if not partial:
            partial.append(Verdict("all conclusions", None, f"not decided: {exc!r}", "-"))
        return partial


def _assess(m: dict[str, Any]) -> list[Verdict]:
    """Decide each of the paper's conclusions from the study's metrics ``m``.

    ``m`` holds ``eigen`` (from :func:`eigen_metrics`), ``speed`` ({"unloaded": ...,
    "loaded": ...} from :func:`speed_metrics`), ``green`` ({tyre: {speed: metrics}}) and,
    if contact runs were made, ``contact`` ({tyre: {speed: metrics}}).
    """
    out: list[Verdict] = []
    e = m.get("eigen", {})
    if e:
        out.append(
            Verdict(
                "Fig. 3: loading lowers the eigenfrequencies of the non-rotating tyre",
                e["frac_loaded_below"] >= 0.8,
                f"loaded < unloaded at {100 * e['frac_loaded_below']:.0f} % of the "
                f"{int(e['n_compared'])} lowest ranks; median ratio loaded/unloaded "
                f"{e['median_ratio_loaded_unloaded']:.3f} (range "
                f"{e['min_ratio_loaded_unloaded']:.3f}-{e['max_ratio_loaded_unloaded']:.3f})",
                "loaded below unloaded at >= 80 % of the ranks",
            )
        )
        if "median_rel_diff_heavy_loaded" in e:
            out.append(
                Verdict(
                    "Fig. 3: 4350 N gives almost the same eigenfrequencies as 2750 N",
                    e["median_rel_diff_heavy_loaded"] < 0.05,
                    f"median |f4350 - f2750| / f2750 = "
                    f"{100 * e['median_rel_diff_heavy_loaded']:.2f} %, "
                    f"max {100 * e['max_rel_diff_heavy_loaded']:.2f} %",
                    "median relative difference < 5 %",
                )
            )
    s = m.get("speed", {})
    if s:
        ev, ok = [], True
        for tyre in ("unloaded", "loaded"):
            if tyre not in s:
                continue
            d = s[tyre]
            r100 = d.get("median_ratio_100")
            n0, n100 = d.get("modes_below_band_0"), d.get("modes_below_band_100")
            ok &= r100 is not None and r100 < 1.0 and n100 > n0
            ev.append(
                f"{tyre}: median f(100)/f(0) = {r100:.3f}, f(60)/f(0) = "
                f"{d.get('median_ratio_60', float('nan')):.3f}; modes below "
                f"{d['band_hz']:.0f} Hz: {n0:.0f} / {d.get('modes_below_band_60', 0):.0f} /"
                f" {n100:.0f} at 0/60/100 km/h"
            )
        out.append(
            Verdict(
                "Fig. 4: speed lowers the (rank-ordered) eigenfrequencies and raises the modal "
                "density, unloaded and loaded alike",
                bool(ok),
                "; ".join(ev),
                "median ratio f(100)/f(0) < 1 and more modes below the band at 100 km/h, "
                "both tyres",
            )
        )
        if "unloaded" in s and "loaded" in s:
            ru, rl = s["unloaded"]["median_ratio_100"], s["loaded"]["median_ratio_100"]
            out.append(
                Verdict(
                    "Sec. 5/6: the loaded tyre's frequencies decrease faster with speed",
                    rl < ru,
                    f"median f(100)/f(0): loaded {rl:.4f} vs unloaded {ru:.4f}",
                    "loaded ratio below unloaded ratio",
                )
            )
    g = m.get("green", {})
    if "unloaded" in g and "loaded" in g:
        gu, gl = g["unloaded"][0.0], g["loaded"][0.0]
        r1 = gl["init_peak_g11"] / gu["init_peak_g11"]
        txt = f"initial peak g11 loaded/unloaded = {r1:.2f}"
        ok = r1 > 1.0
        if "init_peak_g22" in gl and "init_peak_g22" in gu:
            r2 = gl["init_peak_g22"] / gu["init_peak_g22"]
            txt += f", g22 (0.038 m off-centre) {r2:.2f}"
            ok = ok and r2 < r1
        else:
            txt += " (node 2 not available: the centre-line part is not checked)"
        out.append(
            Verdict(
                "Fig. 7: loading softens the patch: larger point responses, most on the "
                "centre line",
                bool(ok),
                txt,
                "loaded/unloaded initial-peak ratio of g11 > 1 (and larger than that of g22)",
            )
        )
        a0 = max(gu["asym_33_44"], gl["asym_33_44"])
        out.append(
            Verdict(
                "Figs. 6-7: g33 = g44 and g31 = g41 for the non-rotating tyre (symmetry)",
                a0 < 0.02 and max(gu.get("asym_31_41", 0), gl.get("asym_31_41", 0)) < 0.02,
                f"max|g33-g44|/max|g33| at 0 km/h: unloaded {gu['asym_33_44']:.2e}, loaded "
                f"{gl['asym_33_44']:.2e}; g31 vs g41: unloaded {gu.get('asym_31_41', 0):.2e}, "
                f"loaded {gl.get('asym_31_41', 0):.2e}",
                "relative differences < 2 %",
            )
        )
        au = [g["unloaded"][v]["asym_33_44"] for v in (60.0, 100.0)]
        al = [g["loaded"][v]["asym_33_44"] for v in (60.0, 100.0)]
        out.append(
            Verdict(
                "Fig. 7 vs 6: rotation makes g33 and g44 differ much more for the loaded tyre, "
                "growing with speed",
                bool(al[1] > 2.0 * au[1] and al[1] > al[0] and al[1] > 1e-3),
                f"max|g33-g44|/max|g33| at 60/100 km/h: unloaded {au[0]:.3f}/{au[1]:.3f}, loaded "
                f"{al[0]:.3f}/{al[1]:.3f}",
                "loaded asymmetry at 100 km/h > 2x the unloaded one and > 0.1 %, and growing "
                "from 60 to 100 km/h",
            )
        )
        l100 = g["loaded"][100.0]
        p3, p4 = l100["peak_g33"], l100["peak_g44"]
        T3, T4 = l100["period_g33"], l100["period_g44"]
        out.append(
            Verdict(
                "Fig. 7: at 100 km/h the leading edge (node 3) has a lower amplitude and a longer "
                "period than the trailing edge (node 4)",
                bool(p3 < 0.99 * p4 and T3 > 1.01 * T4),
                f"loaded, 100 km/h: peak |g33| = {p3:.3e}, |g44| = {p4:.3e} m/(N s); period "
                f"g33 {1e3 * T3:.2f} ms, g44 {1e3 * T4:.2f} ms (2 x first zero crossing)",
                "peak g33 at least 1 % below peak g44 and period g33 at least 1 % longer",
            )
        )
        ev, ok = [], True
        for tyre in ("unloaded", "loaded"):
            a = [g[tyre][v]["arrival_g31"] for v in (0.0, 60.0, 100.0)]
            b = [g[tyre][v]["arrival_g41"] for v in (0.0, 60.0, 100.0)]
            ok &= a[2] > a[0] and b[2] < b[0]
            ev.append(
                f"{tyre}: arrival at node 3 {1e3 * a[0]:.3f}/{1e3 * a[1]:.3f}/"
                f"{1e3 * a[2]:.3f} ms, node 4 {1e3 * b[0]:.3f}/{1e3 * b[1]:.3f}/"
                f"{1e3 * b[2]:.3f} ms at 0/60/100 km/h"
            )
        out.append(
            Verdict(
                "Figs. 6-7: waves reach the leading edge later and the trailing edge earlier as "
                "speed grows",
                bool(ok),
                "; ".join(ev),
                "arrival (|g| at half its max) at node 3 later and at node 4 earlier at 100 than "
                "at 0 km/h, both tyres",
            )
        )
        ev, ok = [], True
        for tyre in ("unloaded", "loaded"):
            T = [g[tyre][v]["period_g11"] for v in (0.0, 60.0, 100.0)]
            ok &= T[2] > 1.01 * T[0]
            ev.append(
                f"{tyre}: period of g11 (2 x first zero crossing) "
                f"{1e3 * T[0]:.2f}/{1e3 * T[1]:.2f}/{1e3 * T[2]:.2f} ms"
            )
        out.append(
            Verdict(
                "Figs. 6-7: the period of the response grows with speed",
                bool(ok),
                "; ".join(ev),
                "period at 100 km/h > 1.01 x that at 0 km/h, both tyres",
            )
        )
    c = m.get("contact", {})
    if "unloaded" in c and "loaded" in c:
        speeds = sorted(set(c["unloaded"]) & set(c["loaded"]))
        ev, ok_force, ok_freq = [], True, True
        for v in speeds:
            u, lo = c["unloaded"][v], c["loaded"][v]
            ok_force &= (
                lo["peak_force_N"] < u["peak_force_N"] and lo["rms_fluct_N"] < u["rms_fluct_N"]
            )
            ok_freq &= lo["spectral_centroid_hz"] < u["spectral_centroid_hz"]
            ev.append(
                f"{v:g} km/h: mean {u['mean_force_N']:.0f}/{lo['mean_force_N']:.0f} N, peak "
                f"{u['peak_force_N']:.0f}/{lo['peak_force_N']:.0f} N, RMS fluctuation "
                f"{u['rms_fluct_N']:.1f}/{lo['rms_fluct_N']:.1f} N, spectral centroid "
                f"{u['spectral_centroid_hz']:.0f}/{lo['spectral_centroid_hz']:.0f} Hz "
                "(unloaded/loaded)"
            )
        out.append(
            Verdict(
                "Sec. 6: the loaded tyre's Green's functions give smaller contact forces",
                bool(ok_force),
                "; ".join(ev),
                "peak force and RMS fluctuation lower for the loaded tyre at every speed",
            )
        )
        out.append(
            Verdict(
                "Sec. 6: lower frequencies are present in the loaded tyre's contact force",
                bool(ok_freq),
                "spectral centroids as above",
                "spectral centroid (0-1000 Hz) of the force fluctuation lower for the loaded tyre",
            )
        )
        if len(speeds) >= 2:
            x = [c["loaded"][v]["centroid_x_mm"] for v in speeds]
            out.append(
                Verdict(
                    "Sec. 5: the resultant force acts at the front of the patch and moves forward "
                    "with speed (loaded tyre)",
                    bool(x[-1] > 0 and x[-1] > x[0]),
                    "loaded mean centroid x "
                    + ", ".join(
                        f"{xx:+.3f} mm at {v:g} km/h" for xx, v in zip(x, speeds, strict=True)
                    )
                    + " (textured road, paper's formulation: a dynamic effect only, "
                    "CONVENTIONS section 5)",
                    "centroid x > 0 at the highest speed and larger than at the lowest",
                )
            )
    return out


# ----------------------------------------------------------------------------- running
@dataclass
class StudyConfig:
    """Inputs of :func:`run_paper_study`.

    Attributes
    ----------
    unloaded, loaded, heavy : str or object
        Tyre specs (``contactsim.tyres.resolve``) or ModalBasis/RollingModel objects for the
        unloaded tyre, the 2750 N tyre and the 4350 N tyre.
    heavy_load_N : float or None
        N; when ``heavy`` is None and ``loaded`` is ``builtin:ring-loaded`` or
        ``builtin:fe3d``, the heavier tyre is built with that builder at this load (only
        its frequencies are used: the FE build keeps ``n_fig3 + 20`` modes). None: Fig. 3
        shows two curves and says so.
    speeds_kmh : tuple
        Speeds of Figs. 4, 6, 7 (km/h), each mapped to the paper's Omega by ``spin``.
    spin : dict
        km/h -> rad/s; default :data:`PAPER_SPIN`.
    dt, duration : float
        Green's function sampling, s (paper: 1e-4 and 0.02).
    n_fig3, n_fig4 : int
        Mode ranks shown in Figs. 3 and 4.
    contact_speeds_kmh : tuple
        Speeds of the contact runs (km/h); empty skips them.
    road : str
        Road spec of the contact runs (both tyres roll on the same one).
    contact_duration, contact_dt : float
        s.
    alpha, beta : float
        Rayleigh damping, 1/s and s (paper: 30 and 1e-4).
    max_frequency_hz : float or None
        Keep only the modes up to this frequency, Hz (paper: 600 modes up to ~800 Hz);
        None keeps all.
    """

    unloaded: Any = "builtin:fe3d-unloaded"
    loaded: Any = "builtin:fe3d"
    heavy: Any = None
    heavy_load_N: float | None = 4350.0
    speeds_kmh: tuple = (0.0, 60.0, 100.0)
    spin: dict = field(default_factory=lambda: dict(PAPER_SPIN))
    dt: float = 1e-4
    duration: float = 0.02
    n_fig3: int = 50
    n_fig4: int = 60
    contact_speeds_kmh: tuple = (60.0, 100.0)
    road: str = "texture:preset=sma-0-11,length=4m,seed=1"
    contact_duration: float = 0.1
    contact_dt: float = 1e-4
    alpha: float = 30.0
    beta: float = 1e-4
    max_frequency_hz: float | None = 800.0


def truncate_modes(tyre, max_frequency_hz: float | None):
    """The tyre with only the modes up to ``max_frequency_hz`` (Hz), as the paper's 600
    modes up to about 800 Hz; returns (tyre, n_dropped).

    A ModalBasis keeps its first k modes; a RollingModel the leading k x k blocks of G1, S2,
    E and the first k columns of phi, which equals reducing the truncated basis (each entry
    of G1, S2, E involves only its two modes).
    """
    import dataclasses

    if max_frequency_hz is None:
        return tyre, 0
    f = np.asarray(tyre.omega) / (2 * np.pi)
    k = int(np.searchsorted(f, float(max_frequency_hz), side="right"))
    if k == f.size:
        return tyre, 0
    if k == 0:
        raise ValueError(f"no mode of {_name(tyre)} is below {max_frequency_hz} Hz")
    if hasattr(tyre, "G1"):
        out = dataclasses.replace(
            tyre,
            omega=tyre.omega[:k],
            G1=tyre.G1[:k, :k],
            S2=tyre.S2[:k, :k],
            E=tyre.E[:k, :k],
            phi=tyre.phi[:, :, :k],
            # the operator diagnostics describe the full model, not these k modes
            diagnostics={
                "truncated_from_modes": int(f.size),
                "kept_modes": k,
                "full_model_diagnostics": dict(getattr(tyre, "diagnostics", {}) or {}),
            },
        )
    else:
        out = dataclasses.replace(tyre, omega=tyre.omega[:k], modes=tyre.modes[:, :, :k])
    return out, f.size - k


def _resolve(spec):
    if spec is None or not isinstance(spec, str | Path):
        return spec
    from ..tyres import resolve

    return resolve(str(spec))


def _freqs_static(tyre) -> np.ndarray:
    om = np.asarray(tyre.omega, float)
    return np.sort(om) / (2 * np.pi)


def _model_with_nodes(tyre, nodes: dict[int, dict]):
    """A RollingModel that keeps the paper's nodes (from a basis) or the given model."""
    from ..rolling import RollingModel

    if hasattr(tyre, "G1"):
        return tyre
    extra = [d["id"] for d in nodes.values() if d["id"] is not None]
    return RollingModel.from_basis(tyre, nodes=sorted(set(extra)))


def _green_set(rt, nodes: dict[int, dict], t: np.ndarray) -> dict[str, np.ndarray]:
    labels = [k for k in (1, 2, 3, 4) if nodes[k]["id"] is not None]
    ids = [nodes[k]["id"] for k in labels]
    pairs = [(n, "z") for n in ids]
    G = np.asarray(rt.green(response=pairs, excitation=pairs)(t))
    pos = {k: i for i, k in enumerate(labels)}
    out = {}
    for name, j, l in PAPER_PAIRS:
        if j in pos and l in pos:
            out[name] = G[:, pos[j], pos[l]].real.astype(float)
    return out


def run_paper_study(
    out: str | Path,
    config: StudyConfig | None = None,
    *,
    progress: bool = True,
    contact_runner=None,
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
    dict with ``metrics``, ``verdicts`` (list of dicts), ``files``, ``seconds``.
    """
    from . import _plots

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
        _plots.fig3(
            out / "fig3_eigen_load.png", freqs, n=cfg.n_fig3, labels=_load_labels(tyres, heavy)
        )
    ]
    tick("fig3")

    # Figs. 4, 6, 7
    from ..rolling import RollingTyre, UnstablePoleError

    t = np.arange(int(round(cfg.duration / cfg.dt)) + 1) * cfg.dt
    nodes_all, speed_f, greens = {}, {}, {}
    for name, tyre in tyres.items():
        nodes = select_paper_nodes(tyre)
        model = _model_with_nodes(tyre, nodes)
        if model is not tyre:
            nodes = select_paper_nodes(model)
        nodes_all[name] = nodes
        speed_f[name], greens[name] = {}, {}
        for v in cfg.speeds_kmh:
            try:
                rt = RollingTyre(model, spin=_spin(cfg, v), alpha=cfg.alpha, beta=cfg.beta)
            except UnstablePoleError as exc:
                notes.append(f"{name} tyre at {v:g} km/h: {exc} -- that speed is left out")
                continue
            f = np.sort(np.asarray(rt.eigenfrequencies(), float))
            speed_f[name][float(v)] = f[f > 0]
            greens[name][float(v)] = _green_set(rt, nodes, t)
        for k, d in nodes.items():
            if d["id"] is None:
                notes.append(f"{name} tyre: paper node {k} unavailable ({d['note']})")
    metrics["speed"] = {k: speed_metrics(v, cfg.n_fig3) for k, v in speed_f.items()}
    metrics["green"] = {
        k: {v: green_metrics(t, g) for v, g in d.items()} for k, d in greens.items()
    }
    metrics["nodes"] = nodes_all
    files.append(_plots.fig4(out / "fig4_eigen_speed.png", speed_f, n=cfg.n_fig4, spin=cfg.spin))
    tick("fig4")
    for name, fig in (("unloaded", "fig6_green_unloaded.png"), ("loaded", "fig7_green_loaded.png")):
        files.append(_plots.green_grid(out / fig, t, greens[name], title=f"{name} tyre"))
    tick("green")

    # contact forces
    runs = {}
    if cfg.contact_speeds_kmh:
        runner = contact_runner or _default_runner()
        if runner is None:
            notes.append("contact engine (contactsim.simulate) not available: contact part skipped")
        else:
            load = float(getattr(tyres["loaded"], "load_N", None) or 2750.0)
            metrics["contact"] = {}
            from ..rolling import RollingModel

            for name, tyre in tyres.items():
                metrics["contact"][name] = {}
                # reduce a basis once per tyre, not once per speed inside simulate
                model = (
                    tyre if hasattr(tyre, "G1") else RollingModel.from_basis(tyre, nodes="contact")
                )
                for v in cfg.contact_speeds_kmh:
                    res = runner(
                        model, cfg.road, float(v), cfg.contact_duration, cfg.contact_dt, load
                    )
                    runs[(name, float(v))] = res
                    metrics["contact"][name][float(v)] = contact_metrics(
                        np.asarray(res.t),
                        np.asarray(res.total_force),
                        np.asarray(res.centroid)[:, 0],
                        t_skip=0.1 * cfg.contact_duration,
                    )
            files += _plots.contact_figures(out, runs)
    tick("contact")

    verdicts = assess(metrics)
    seconds = time.perf_counter() - t_start
    summary = _summary_md(cfg, metrics, verdicts, notes, files, timings, seconds, tyres, heavy)
    (out / "summary.md").write_text(summary)
    (out / "metrics.json").write_text(json.dumps(_jsonable(metrics), indent=1))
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


def _build_heavy(loaded_spec, load_N: float, n_modes: int, progress: bool):
    """(basis or None, note) for the Fig. 3 tyre at a second load, from the loaded builder."""
    spec = str(loaded_spec) if isinstance(loaded_spec, str | Path) else ""
    try:
        if spec == "builtin:ring-loaded":
            from ..tyres.ring import build_loaded_ring

            return build_loaded_ring(load=load_N, name=f"ring loaded {load_N:.0f} N"), ""
        if spec == "builtin:fe3d":
            from ..tyres.fe3d import cached_build_fe3d

            basis, _ = cached_build_fe3d(load_N=load_N, n_modes=n_modes, progress=progress)
            return basis, ""
    except ImportError as exc:
        return None, f"cannot build the {load_N:.0f} N tyre ({exc}): Fig. 3 has two curves"
    return None, (
        f"no builder known for {spec or type(loaded_spec).__name__} at "
        f"{load_N:.0f} N: Fig. 3 has two curves (give --heavy SPEC)"
    )


def _default_runner():
    try:
        from ..contact import simulate
    except ImportError:
        return None

    def run(tyre, road, speed_kmh, duration, dt, load_N):
        sf = getattr(tyre, "static_force", None)  # a loaded basis/model brings its own load
        kw = {} if sf is not None and np.any(np.asarray(sf) != 0) else {"load": load_N}
        return simulate(tyre, road, speed_kmh=speed_kmh, duration=duration, dt=dt, **kw)

    return run


def _spin(cfg, v) -> float:
    """The configured spin (rad/s) of speed v (km/h), or a ValueError naming the speeds."""
    try:
        return float(cfg.spin[float(v)])
    except KeyError:
        known = ", ".join(f"{k:g}" for k in sorted(cfg.spin))
        raise ValueError(
            f"no spin (rad/s) configured for {float(v):g} km/h: StudyConfig.spin has "
            f"{known} km/h; add {float(v):g} to spin or drop it from speeds_kmh"
        ) from None


def _load_labels(tyres, heavy):
    lab = {"unloaded": "unloaded"}
    ln = getattr(tyres["loaded"], "load_N", None)
    lab["loaded"] = f"{ln:.0f} N" if ln else "loaded"
    if heavy is not None:
        hn = getattr(heavy, "load_N", None)
        lab["heavy"] = f"{hn:.0f} N" if hn else "heavier load"
    return lab


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _name(t) -> str:
    return str(getattr(t, "name", "") or type(t).__name__)


def _summary_md(cfg, metrics, verdicts, notes, files, timings, seconds, tyres, heavy) -> str:
    L = ["# Paper study: Green's functions for a loaded rolling tyre", ""]
    L.append(
        f"Generated by `contactsim report` in {seconds:.0f} s. Tyres: unloaded "
        f"`{_name(tyres['unloaded'])}`, loaded `{_name(tyres['loaded'])}`"
        + (f", heavier load `{_name(heavy)}`" if heavy is not None else "")
        + "."
    )
    L.append("")
    L.append(
        "Speeds use the paper's spin values, not V/R: "
        + ", ".join(f"{v:g} km/h -> Omega = {_spin(cfg, v):g} rad/s" for v in cfg.speeds_kmh)
        + " (the paper's own pairs imply R = 0.299 m and 0.316 m). Rayleigh damping "
        f"alpha = {cfg.alpha:g} 1/s, beta = {cfg.beta:g} s; Green's functions at dt = "
        f"{cfg.dt:g} s over 0-{cfg.duration:g} s, vertical (z) excitation and response."
    )
    if "contact" in metrics:
        L += [
            "",
            f"Contact runs: both tyres on the road `{cfg.road}` at "
            + ", ".join(f"{v:g}" for v in cfg.contact_speeds_kmh)
            + f" km/h for {cfg.contact_duration:g} s at dt = {cfg.contact_dt:g} s, the "
            "unloaded tyre pressed to the loaded tyre's load by a static contact solve, "
            "the engine's default tread compliance (Winkler layer); the first 10 % of each "
            "run is left out of the statistics.",
        ]
    L += [
        "",
        "## Conclusions of the paper, checked",
        "",
        "| # | paper's conclusion | reproduced? | numbers (this run) | criterion |",
        "|---|---|---|---|---|",
    ]
    for i, v in enumerate(verdicts, 1):
        mark = {True: "yes", False: "**no**", None: "n/a"}[v.holds]
        L.append(f"| {i} | {v.claim} | {mark} | {v.evidence} | {v.criterion} |")
    n_yes = sum(v.holds is True for v in verdicts)
    L += ["", f"{n_yes} of {len(verdicts)} checked conclusions hold for these tyres.", ""]
    L += [
        "How to read: 'yes' means the built-in tyre shows the paper's effect by the stated "
        "criterion, '**no**' that it does not (the numbers say by how much), 'n/a' that the "
        "inputs were missing (see Notes). The force-centroid check uses the paper's "
        "formulation on a textured road, where any forward shift is dynamic: on a flat road "
        "f = f0 at every speed (CONVENTIONS section 5); the steady convective load of the "
        "static deformation, which would shift it, is beyond the paper and not used here.",
        "",
    ]
    L += ["## Tyres", ""]
    for name, ty in [*tyres.items(), *([("heavier load", heavy)] if heavy is not None else [])]:
        f = np.asarray(ty.omega) / (2 * np.pi)
        nc = len(
            getattr(ty, "contact_nodes", None)
            if getattr(ty, "contact_nodes", None) is not None
            else []
        )
        builder = ""
        try:
            builder = json.loads(getattr(ty, "provenance", "") or "{}").get("builder", "")
        except (ValueError, AttributeError):
            builder = ""
        load = getattr(ty, "load_N", None)
        rr_ = getattr(ty, "rolling_radius", None) or getattr(ty, "rolling_radius_m", None)
        L.append(
            f"- {name}: `{_name(ty)}` ({type(ty).__name__}{', ' + builder if builder else ''}),"
            f" {f.size} modes {f.min():.1f}-{f.max():.1f} Hz, {nc} contact nodes"
            + (f", load {load:.0f} N" if load is not None else "")
            + (f", rolling radius {rr_:.4f} m" if rr_ else "")
        )
    L += ["", "## Paper nodes used", ""]
    for name, nodes in metrics.get("nodes", {}).items():
        parts = []
        for k, d in nodes.items():
            if d["id"] is None:
                parts.append(f"{k}: unavailable")
            else:
                parts.append(
                    f"{k}: id {d['id']} (theta {d['theta_deg']:+.2f} deg, y "
                    f"{1e3 * d['y_m']:.1f} mm)"
                )
        L.append(f"- {name}: " + "; ".join(parts))
    L += ["", "## Figures", ""]
    for f in files:
        L.append(f"- `{Path(f).name}`")
    if notes:
        L += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    L += ["", "## Timing", ""] + [f"- {k}: {v:.1f} s" for k, v in timings.items()]
    L.append("")
    return "\n".join(L)
