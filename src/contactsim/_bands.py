"""How far each 1/3-octave band of the total contact force is converged (issue 23).

Four criteria, each a rule on the band's **upper edge** (``centre x 10^(1/20)``, base-10
bands) read from the project's convergence study (docs/convergence/index.md, section
"Which bands are converged", with the numbers behind every threshold). "Converged" means
what the study states as its accuracy: the band level within about 1 dB of the finer /
fuller run.

grid
    The contact grid samples the road every ``s`` along x; a road moving at ``V`` passes
    the grid at ``V / s`` (5.6 kHz for ``builtin:fe3d``'s 3.94 mm at 80 km/h, 5.4 kHz for
    ``builtin:ring-loaded``'s 4.13 mm).

    - FE contact nodes: ``upper edge <= V / (11 s)`` (:data:`GRID_NODES_DIVISOR`; 513 Hz
      for fe3d at 80 km/h). Against the 0.5 mm grid (docs/convergence/fine-grid.md) the
      FE-node run is within 0.1-0.6 dB at 100-500 Hz = up to ``V / (11.3 s)``, but 2.4-2.8
      dB off at 0.5-1 kHz, 1.5-3.6 dB at 1-2 kHz and 10 dB at 2-5 kHz (its node-passing
      tone folds in); in 1/3-octave bands (against the 2 mm grid, 0.1 s) within 1.0 dB at
      200-400 Hz, 1.7-2.4 dB at 0.5-0.8 kHz, 6 dB at 1.25 kHz, 17 dB at 2 kHz and 21 dB
      at 5 kHz, where the node-passing tone (5.2-5.6 kHz over the nodes' spacings) lies;
      coarsening the nodes 2x moved bands 5-32 dB.
    - regular grid of spacing ``h``: ``upper edge <= V / (4 h)`` (:data:`GRID_REGULAR_DIVISOR`;
      1.39 / 2.78 / 5.56 kHz at 4 / 2 / 1 mm, 80 km/h). Inside that limit every measured
      band is within 1.1 dB of the finest grid (4 mm against 1 mm to 1 kHz: 0.03 / 0.5 dB;
      2 mm against 0.5 mm to 2 kHz: 0.3 / 0.4 / 1.1 dB; 1 mm against 0.5 mm to 5 kHz:
      0.05-0.5 dB, and within 0.8 dB in the 1/3-octave bands 1.25-4 kHz); just outside it
      the 4 mm grid is 1.5 dB off at 1-2 kHz and 6 dB at 2-5 kHz. On the converged
      configuration (suspension, rolling start, 2D map, viscoelastic tread;
      docs/convergence/converged.md) 2 mm against 1 mm is within 0.8 dB inside the limit
      except 63 Hz (1.6 dB) and 0.8 / 1 kHz (1.8 / 1.9 dB): at 2 mm the flag means about
      2 dB.

dt
    The road is read every ``V dt``; texture shorter than ``2 V dt`` aliases.

    - FE contact nodes: ``V dt > 1.1 mm`` (:data:`ROAD_PER_STEP_MAX_M`): no band (dt 1e-4 s
      at 80 km/h, 2.2 mm a step, was 5 dB off at 100 Hz and 14 dB at 794 Hz; on the 2 and
      1 mm grids of that study the force std changed 5x).
    - regular grid: ``V dt > min(2 h, 2 mm)`` (:data:`ROAD_PER_STEP_MAX_REGULAR_M`,
      :data:`CELLS_PER_STEP_MAX`): no band. On the converged configuration two cells a
      step at 1 mm (dt 9e-5 s, 2 mm) is within 0.45 dB of one cell up to the 2.5 kHz band
      and 1.0 dB at 3.15 kHz (docs/convergence/converged.md); 2.2 mm a step is the bad case
      above.
    - FE contact nodes: ``upper edge <= 1 / (16 dt)`` (:data:`DT_NODES_DIVISOR`; 1263 Hz at
      dt auto, 4.95e-5 s): dt 5e-5 s (1.1 mm a step) is within 1 dB of 2.5e-5 s up to the
      1 kHz band (upper edge 1/(17.8 dt)) and not at 1.25 kHz (1/(14.2 dt); 7-14 dB at
      1.26-2 kHz).
    - regular grid: ``upper edge <= 1 / (4.5 dt)`` (:data:`DT_REGULAR_DIVISOR`; 2.47 kHz
      at dt auto, 9e-5 s at 1 mm and 80 km/h): halving dt 4.5e-5 -> 2.25e-5 s moved the
      1 mm grid's bands by at most 0.44 dB and the 2 mm grid's by 1.1 dB up to 5 kHz
      (= 1/(4.44 dt)), the highest frequency measured; at 9e-5 s the 2.5 kHz band (upper
      edge 1/(3.9 dt)) is within 0.45 dB of 4.5e-5 s and 3.15 kHz (1/(3.1 dt)) 1.0 dB off.

modes
    ``upper edge <= 0.4 f_top`` (:data:`MODES_FRACTION`), ``f_top`` the rolling tyre's
    highest mode in the vehicle frame (max ``|Im s|`` / 2 pi of its poles; 979 Hz for fe3d
    at 80 km/h, 985 Hz for ring-loaded). Above it a band is carried by the residual
    flexibility, which is static. On the converged configuration (docs/convergence/
    converged.md, run ``g1-m400``) fe3d's lowest 400 modes (789 Hz) with the exact residual
    of the rest are within 0.5 dB of its 600 in every band to 250 Hz (upper edge 0.36
    ``f_top``) and 2.15 dB off at 316 Hz (0.45 ``f_top``): the fraction was 0.5 from the
    earlier study below, which that run contradicts. From the truncation study (each
    truncation with the exact residual of the rest, against all modes): below ``0.5 f_top``
    the FE tyre's 400 modes are within 1.3 dB of its 600 and the ring's 40 / 80 modes within
    0.7 / 0.2 dB of all; from about ``f_top`` up errors reach 4-10 dB (FE 400 -> 600 modes
    moved the 1 kHz band by 4.0 dB, 1.4 ``f_top``; FE 200 5.4 dB at 500 Hz, 1.0 ``f_top``;
    ring 20 9.9 dB at 500 Hz, 1.4 ``f_top``). The coarsest truncations (FE 100, 200, ring
    20) are 1.9-8.8 dB off already below ``0.5 f_top``: the rule presumes a model whose
    modes reach well into the band (hundreds, as the shipped tyres).

tread
    A static elastic tread (one modulus at every frequency: the Winkler / half-space /
    layer treads, the regular grid's sub-node layer, and the tread meshed into an FE model
    under ``tread="none"``) is converged only in the bands its stiffness does not move by
    more than 1 dB: rubber stiffens with frequency, and the 5 MPa is a guess. Measured
    (80 km/h, SMA 0/11, fixed axle, static start, dt 4.95e-5 s, 0.1-0.4 s after 10 ms),
    :data:`TREAD_LIMIT_HZ`:

    - regular grid (its 5 MPa layer, 3.94 mm thick): ``upper edge <= 500 Hz`` (between
      the 400 Hz band, upper edge 447 Hz, and the 500 Hz band, 562 Hz). On the
      2 mm grid doubling the modulus moved 200-794 Hz by at most 0.9 dB, 1 kHz by 1.6 dB,
      1.25 kHz by 3.6 dB (15 MPa: 5.8 dB); doubling the layer's thickness moved 200-400 Hz
      by at most 0.8 dB and 0.5-1 kHz by 1.0-2.4 dB.
    - FE contact nodes, ``tread="none"`` (the meshed tread; its compliance is in the
      residual flexibility): ``upper edge <= 400 Hz`` (between the 315 Hz band, upper edge
      355 Hz, and the 400 Hz band, 447 Hz). Halving the residual moved
      ``builtin:fe3d``'s bands 80-316 Hz by 0.2-1.3 dB, 400 Hz by 2.2 dB, 0.5-0.63 kHz by
      1.9-2.9 dB and 1-6.3 kHz by 2.4-9.5 dB.
    - FE contact nodes with a Winkler / half-space / layer tread: no band. Doubling the
      modulus of ``builtin:ring-loaded``'s Winkler tread moved every band 50 Hz-6.3 kHz by
      1.1-5.5 dB (on ``builtin:fe3d`` with a Winkler layer: 0.2-1.9 dB below 450 Hz,
      2.2-7.6 dB from 500 Hz up; the rule cannot tell the tyres apart, so it takes the
      ring's).

    - ``tread="viscoelastic"`` (the regular grid's layer as the compound's Prony series,
      docs/tread.md): ``upper edge <= 630 Hz`` (between the 500 Hz band, upper edge 562
      Hz, and the 630 Hz band, 708 Hz), from the compound's published spread: on the
      converged configuration at 2 mm (docs/convergence/converged.md) the ``low`` and
      ``high`` parameter sets moved 100-500 Hz by at most 0.65 dB, 630 Hz by 1.14 dB,
      0.8 kHz by 0.8 dB and 1-6.3 kHz by 1.8-5.2 dB (the contact area 2408 / 1519 / 886
      mm^2 for low / nominal / high). They also moved 40-80 Hz, levels of about 1 N, by
      0.8-3.1 dB, which this rule of upper edges does not flag.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "CRITERIA",
    "LETTERS",
    "LEGEND",
    "BandConvergence",
    "band_convergence",
    "band_limited_peak",
    "criterion_limits",
]

#: the four criteria, in the order of the flags
CRITERIA = ("grid", "dt", "modes", "tread")
#: the letter of each criterion in a printed table (t: time step; r: rubber, the tread)
LETTERS = {"grid": "g", "dt": "t", "modes": "m", "tread": "r"}
#: one-line legend of :data:`LETTERS`
LEGEND = (
    "ok = converged in grid, time step, modes and tread; else the failing ones: "
    "g grid, t time step, m modes, r tread (its stiffness or compound spread)"
)

#: FE contact nodes: a band is grid-converged when its upper edge <= V / (this x spacing)
GRID_NODES_DIVISOR = 11.0
#: regular grid: a band is grid-converged when its upper edge <= V / (this x spacing)
GRID_REGULAR_DIVISOR = 4.0
#: road moved per step above which no band is dt-converged, m
ROAD_PER_STEP_MAX_M = 1.1e-3
#: on a regular grid: road moved per step above which no band is dt-converged, m
ROAD_PER_STEP_MAX_REGULAR_M = 2.0e-3
#: on a regular grid: grid cells of road a step above which no band is dt-converged
CELLS_PER_STEP_MAX = 2.0
#: FE contact nodes: a band is dt-converged when its upper edge <= 1 / (this x dt)
DT_NODES_DIVISOR = 16.0
#: regular grid: a band is dt-converged when its upper edge <= 1 / (this x dt)
DT_REGULAR_DIVISOR = 4.5
#: a band is modes-converged when its upper edge <= this x the highest mode frequency
MODES_FRACTION = 0.4
#: tread model -> highest upper band edge it leaves within 1 dB, Hz (keyed "<grid>:<tread>",
#: then "<grid>:*"): a static elastic tread's stiffness, a viscoelastic one's compound spread
TREAD_LIMIT_HZ: dict[str, float] = {
    "nodes:none": 400.0,
    "nodes:*": 0.0,
    "regular:*": 500.0,
    "regular:viscoelastic": 630.0,
    "nodes:viscoelastic": 630.0,
}
#: tread models whose modulus depends on frequency (their limit is the compound's spread)
VISCOELASTIC_TREADS = frozenset({"viscoelastic"})

_HALF_BAND = 10.0 ** (1.0 / 20.0)  # upper edge / centre of a base-10 1/3-octave band


@dataclass(frozen=True)
class BandConvergence:
    """Which bands are converged, by criterion.

    ``flags[i]`` is ``{criterion: bool}`` for band ``centre_hz[i]`` (True = converged by
    the rule); ``limit_hz[criterion]`` the highest upper band edge the rule admits (0: no
    band, inf: every band); ``reasons[criterion]`` one line for each criterion that fails
    in at least one band; ``trusted_band_hz`` the (lowest, highest) centre of the bands
    converged in all four, None when there is none.
    """

    centre_hz: tuple[float, ...]
    flags: tuple[dict[str, bool], ...]
    limit_hz: dict[str, float]
    reasons: dict[str, str] = field(default_factory=dict)
    trusted_band_hz: tuple[float, float] | None = None

    def marks(self) -> list[str]:
        """Per band ``"ok"`` or the letters (:data:`LETTERS`) of its failing criteria."""
        return ["".join(LETTERS[c] for c in CRITERIA if not f[c]) or "ok" for f in self.flags]

    def to_dict(self) -> dict:
        """JSON-safe form (an infinite limit as None)."""
        return {
            "converged": [dict(f) for f in self.flags],
            "trusted_band_hz": None if self.trusted_band_hz is None else list(self.trusted_band_hz),
            "limit_hz": {
                k: (None if math.isinf(v) else float(v)) for k, v in self.limit_hz.items()
            },
            "reasons": dict(self.reasons),
        }


def criterion_limits(
    *,
    grid: str,
    spacing_m: float,
    speed_m_s: float,
    dt_s: float,
    top_mode_hz: float | None,
    tread: str,
    fe_spacing_m: float | None = None,
) -> tuple[dict[str, float], dict[str, str]]:
    """The highest upper band edge each criterion admits, Hz, and one line for each
    criterion (why a band above its limit is not converged). Arguments as
    :func:`band_convergence`."""
    regular = grid == "regular"
    s = float(spacing_m if regular or fe_spacing_m is None else fe_spacing_m)
    V, dt = float(speed_m_s), float(dt_s)
    lim: dict[str, float] = {}
    why: dict[str, str] = {}
    known = math.isfinite(V) and V >= 0
    # -- grid
    div = GRID_REGULAR_DIVISOR if regular else GRID_NODES_DIVISOR
    if not (s > 0 and math.isfinite(s) and known):
        lim["grid"] = 0.0
        why["grid"] = "grid: the contact grid's spacing or the speed is not recorded"
    elif V == 0:
        lim["grid"], why["grid"] = math.inf, ""
    else:
        lim["grid"] = V / (div * s)
        what = (
            f"the {s * 1e3:.3g} mm grid"
            if regular
            else (f"the FE contact nodes ({s * 1e3:.3g} mm apart, passing at {V / s:.0f} Hz)")
        )
        fix = "a finer --grid-mm" if regular else "the regular grid of --grid converged"
        why["grid"] = (
            f"grid: {what} resolve the road to V/({div:g} s) = {lim['grid']:.0f} Hz ({fix})"
        )
    # -- time step
    step = V * dt
    cap = ROAD_PER_STEP_MAX_M
    if regular:
        cap = min(ROAD_PER_STEP_MAX_REGULAR_M, CELLS_PER_STEP_MAX * s)
    if not (dt > 0 and known):
        lim["dt"], why["dt"] = 0.0, "dt: the time step or the speed is not recorded"
    elif step > cap * (1.0 + 1e-9):
        lim["dt"] = 0.0
        why["dt"] = (
            f"dt: the road moves {step * 1e3:.3g} mm a step, more than {cap * 1e3:.3g} mm: "
            "texture aliases into every band (--dt auto)"
        )
    else:
        d = DT_REGULAR_DIVISOR if regular else DT_NODES_DIVISOR
        lim["dt"] = 1.0 / (d * dt)
        why["dt"] = (
            f"dt: {dt:.3g} s converges to 1/({d:g} dt) = {lim['dt']:.0f} Hz (a smaller --dt)"
        )
    # -- modes
    if top_mode_hz is None or not math.isfinite(top_mode_hz) or top_mode_hz <= 0:
        lim["modes"] = 0.0
        why["modes"] = "modes: the highest mode frequency is not recorded in this result"
    else:
        lim["modes"] = MODES_FRACTION * float(top_mode_hz)
        why["modes"] = (
            f"modes: above {MODES_FRACTION:g} x {top_mode_hz:.0f} Hz (the rolling tyre's "
            f"highest mode) = {lim['modes']:.0f} Hz the static residual carries the band "
            "(a model with more modes)"
        )
    # -- tread
    if tread in VISCOELASTIC_TREADS:
        lim["tread"] = TREAD_LIMIT_HZ[f"{'regular' if regular else 'nodes'}:{tread}"]
        why["tread"] = (
            f"tread: the {tread} compound's published spread (--tread-spread low/high) moves "
            f"the levels above {lim['tread']:.0f} Hz by more than 1 dB "
            "(docs/convergence/converged.md)"
        )
    else:
        kind = "regular" if regular else "nodes"
        lim["tread"] = TREAD_LIMIT_HZ.get(f"{kind}:{tread}", TREAD_LIMIT_HZ[f"{kind}:*"])
        name = (
            "the grid's sub-node layer"
            if regular
            else ("the meshed tread" if tread == "none" else f"the {tread} tread")
        )
        upto = f"above {lim['tread']:.0f} Hz" if lim["tread"] > 0 else "in every band measured"
        why["tread"] = (
            f"tread: {name} is static elastic; its stiffness moves the levels {upto} by more "
            "than 1 dB (tread='viscoelastic')"
        )
    return lim, why


def band_convergence(
    centres_hz: Sequence[float] | np.ndarray,
    *,
    grid: str,
    spacing_m: float,
    speed_m_s: float,
    dt_s: float,
    top_mode_hz: float | None,
    tread: str,
    fe_spacing_m: float | None = None,
) -> BandConvergence:
    """Flag each 1/3-octave band converged or not in grid, time step, modes and tread.

    Parameters
    ----------
    centres_hz : sequence of float
        Base-10 band centres ``10^(k/10)``, Hz.
    grid : {"nodes", "regular"}
        Contact grid: the FE contact nodes or a regular grid.
    spacing_m : float
        Spacing of the contact grid along x, m (the FE nodes', or the regular grid's).
    speed_m_s : float
        Travel speed, m/s.
    dt_s : float
        Time step, s.
    top_mode_hz : float or None
        Highest mode frequency of the rolling tyre in the vehicle frame (max ``|Im s|`` /
        2 pi of its poles), Hz; None: not known (no band is modes-converged).
    tread : str
        Tread model of the run (``run_params.tread``; "viscoelastic": converged up to its
        compound spread's limit).
    fe_spacing_m : float, optional
        Spacing of the FE contact nodes along x, m (the FE-node rule uses it when given).

    Returns
    -------
    BandConvergence
        The flags, the limits and a reason for each failing criterion (module docstring
        for the rules and their evidence).
    """
    centres = [float(c) for c in np.asarray(centres_hz, dtype=float).ravel()]
    lim, why = criterion_limits(
        grid=grid, spacing_m=spacing_m, speed_m_s=speed_m_s, dt_s=dt_s,
        top_mode_hz=top_mode_hz, tread=tread, fe_spacing_m=fe_spacing_m,
    )  # fmt: skip
    # a relative slack so a limit computed to equal an edge admits it
    flags = tuple({k: c * _HALF_BAND <= lim[k] * (1.0 + 1e-12) for k in CRITERIA} for c in centres)
    failing = {k for f in flags for k in CRITERIA if not f[k]}
    reasons = {k: why[k] for k in CRITERIA if k in failing}
    ok = [c for c, f in zip(centres, flags, strict=True) if all(f.values())]
    return BandConvergence(
        centre_hz=tuple(centres),
        flags=flags,
        limit_hz=lim,
        reasons=reasons,
        trusted_band_hz=(ok[0], ok[-1]) if ok else None,
    )


def band_limited_peak(x: np.ndarray, dt_s: float, f_cut_hz: float) -> float:
    """Peak of the series ``x`` (sampled every ``dt_s``) low-passed at ``f_cut_hz``: ``x``
    extended by its mirror image (so the period has no jump at the ends), every Fourier
    component above ``f_cut_hz`` removed, the largest value of the first half."""
    x = np.asarray(x, dtype=float).ravel()
    if x.size < 2:
        return float(np.max(x)) if x.size else float("nan")
    y = np.concatenate([x, x[::-1]])
    X = np.fft.rfft(y)
    X[np.fft.rfftfreq(y.size, float(dt_s)) > f_cut_hz] = 0.0
    return float(np.max(np.fft.irfft(X, y.size)[: x.size]))
