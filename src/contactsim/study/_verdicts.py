"""The paper's conclusions decided from the study's metrics (:func:`assess`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Verdict", "assess"]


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
