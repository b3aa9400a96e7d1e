"""Synthesis of periodic random roads: from texture spectra and ISO 8608 classes, 1D and 2D.

Every synthetic profile is a finite Fourier series (random phase, seeded), so it is exactly
periodic: repeating it has no seam (``Road(periodic=True)``). Amplitudes are deterministic
per frequency bin in 1D, so a band's mean square equals the target exactly; 2D maps use
complex Gaussian coefficients correlated across the width (exponential correlation), so
every lateral line has the target spectrum in expectation.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from ._mpd import road_mpd
from ._presets import TEXTURE_PRESETS
from ._road import Road
from ._spectra import (
    A_REF,
    ISO8608_CLASSES,
    ISO8608_N0,
    ISO8608_RANGE,
    band_edges,
    third_octave_centres,
)
from ._types import RoadError, RoadWarning

__all__ = [
    "band_psd",
    "synthesize_profile",
    "synthesize_map",
    "iso8608_psd",
    "iso8608_road",
    "impose_skewness",
    "calibrate_mpd",
    "texture_road",
    "road_from_texture_spectrum",
    "bands_from_wavelengths",
    "read_spectrum",
    "skewness",
]


def band_psd(k: Any, levels_db: Any) -> Any:
    """A PSD ``G(n)`` (m^3) holding the given 1/3-octave texture levels, as a callable.

    Within each band ``G`` follows a log-log line through the neighbouring band centres
    and is then scaled so the band integral is exactly ``(1e-6 m 10^(L/20))^2``. Zero
    outside the outermost band edges.

    Parameters
    ----------
    k : array_like of int
        Band indices (centre frequency ``10^(k/10)`` cycles/m).
    levels_db : array_like
        Texture levels, dB re 1e-6 m.
    """
    k = np.asarray(k, dtype=int)
    lv = np.asarray(levels_db, dtype=float)
    if k.shape != lv.shape or k.size == 0:
        raise RoadError("k and levels_db must be non-empty and of the same length")
    if np.any(np.diff(np.sort(k)) == 0):
        raise RoadError("band indices k must be distinct")
    order = np.argsort(k)
    k, lv = k[order], lv[order]
    c = third_octave_centres(k)
    lo, hi = band_edges(c)
    ms = (A_REF * 10.0 ** (lv / 20.0)) ** 2
    dens = ms / (hi - lo)  # mean density in each band

    def shape(n: np.ndarray) -> np.ndarray:
        if c.size == 1:
            return np.full_like(n, dens[0])
        return np.exp(np.interp(np.log(n), np.log(c), np.log(dens)))

    def psd(n: Any, dn: float | None = None) -> np.ndarray:
        n = np.asarray(n, dtype=float)
        out = np.zeros_like(n)
        with np.errstate(divide="ignore"):
            base = shape(np.where(n > 0, n, 1.0))
        for i in range(c.size):
            sel = (n >= lo[i]) & (n < hi[i])
            if not sel.any():
                continue
            if dn is None:  # continuous normalisation: integral of the shape over the band
                nn = np.geomspace(lo[i], hi[i], 257)
                integral = np.trapezoid(shape(nn), nn)
            else:  # discrete: the bins present carry the band's mean square exactly
                integral = float(base[sel].sum() * dn)
            out[sel] = base[sel] * ms[i] / integral
        return out

    psd.k = k  # type: ignore[attr-defined]
    psd.levels_db = lv  # type: ignore[attr-defined]
    return psd


#: Most samples a synthesised road may have (a profile, or a map's rows times columns): a
#: 10 km profile at 0.1 mm; beyond it a typo in a spec (length=1000km) would exhaust memory.
MAX_SAMPLES = 100_000_000


def _check_size(n: float, what: str) -> None:
    if n > MAX_SAMPLES:
        raise RoadError(
            f"{what} would need {n:.3g} samples ({8 * n / 1e9:.3g} GB), more than the "
            f"{MAX_SAMPLES:.0e} allowed; shorten it or use a coarser spacing (dx=)"
        )


def _bins(length: float, spacing: float) -> tuple[int, np.ndarray, float]:
    if not (math.isfinite(length) and length > 0 and math.isfinite(spacing) and spacing > 0):
        raise RoadError(f"length and spacing must be positive (m), got {length}, {spacing}")
    _check_size(length / spacing, f"a {length:.4g} m road at {spacing * 1e3:.4g} mm")
    n = int(round(length / spacing))
    if n < 8:
        raise RoadError(f"length {length} m at spacing {spacing} m gives only {n} samples")
    if n % 2:
        n += 1
    freqs = np.fft.rfftfreq(n, d=spacing)
    return n, freqs, 1.0 / (n * spacing)


def synthesize_profile(
    psd: Any,
    length: float,
    spacing: float,
    *,
    seed: int = 0,
    discrete: bool = True,
) -> np.ndarray:
    """A periodic random-phase profile with one-sided PSD ``psd(n)`` (m^3), heights m.

    Parameters
    ----------
    psd : callable
        ``psd(n)`` (or ``psd(n, dn)`` from :func:`band_psd`) in m^3 for n in cycles/m.
    length : float
        Period, m (rounded to an even number of samples).
    spacing : float
        Sample spacing, m.
    seed : int
        Seed of the phases (``numpy.random.default_rng``).
    discrete : bool
        Let :func:`band_psd` normalise each band over the bins present (exact band
        levels); False samples the continuous PSD.

    Returns
    -------
    numpy.ndarray
        ``z`` (m), ``round(length / spacing)`` samples (made even), period ``n * spacing``.
    """
    n, f, dn = _bins(length, spacing)
    try:
        g = psd(f, dn) if discrete else psd(f)
    except TypeError:
        g = psd(f)
    g = np.asarray(g, dtype=float)
    if g.shape != f.shape or not np.all(np.isfinite(g)) or np.any(g < 0):
        raise RoadError("psd(n) must return finite non-negative values (m^3) for every n")
    g[0] = 0.0
    g[-1] = 0.0  # no power at Nyquist (a real cosine there has no phase)
    amp = np.sqrt(2.0 * g * dn)  # cosine amplitude per bin, m
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, f.size)
    spec = 0.5 * n * amp * np.exp(1j * phase)
    return np.fft.irfft(spec, n)


def synthesize_map(
    psd: Any,
    length: float,
    spacing: float,
    width: float,
    dy: float,
    *,
    lateral_correlation: float | None = None,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """A 2D periodic random map: every lateral line has PSD ``psd(n)`` in expectation.

    For each longitudinal frequency bin the complex amplitudes of neighbouring lateral
    lines are correlated as ``exp(-|dy| / Lc)`` (an AR(1) sequence across the width).

    Parameters
    ----------
    psd : callable
        One-sided PSD, m^3, of n (cycles/m).
    length, spacing : float
        Period and longitudinal spacing, m.
    width, dy : float
        Lateral extent and spacing, m (rows at ``-width/2 .. width/2``).
    lateral_correlation : float, optional
        ``Lc``, m, the same for every wavelength. Default: near-isotropic, ``Lc`` equal
        to half of each bin's wavelength (long undulations stay coherent across a tread,
        short texture does not).
    seed : int

    Returns
    -------
    y : (ny,) numpy.ndarray
        Lateral positions, m.
    z : (ny, nx) numpy.ndarray
        Heights, m.
    """
    n, f, dn = _bins(length, spacing)
    if not (width > 0 and dy > 0 and width >= dy and math.isfinite(width)):
        raise RoadError(f"width and dy must be positive with width >= dy (m), got {width}, {dy}")
    _check_size(n * (width / dy + 1), f"a {width * 1e3:.4g} mm wide map")
    ny = int(round(width / dy)) + 1
    y = (np.arange(ny) - 0.5 * (ny - 1)) * dy
    try:
        g = np.asarray(psd(f, dn), dtype=float)
    except TypeError:
        g = np.asarray(psd(f), dtype=float)
    g[0] = 0.0
    g[-1] = 0.0
    amp = np.sqrt(2.0 * g * dn)
    with np.errstate(divide="ignore"):
        lc = (
            0.5 / np.where(f > 0, f, np.inf)
            if lateral_correlation is None
            else np.full(f.size, float(lateral_correlation))
        )
    if np.any(lc[1:-1] <= 0):
        raise RoadError("lateral_correlation must be positive (m)")
    rho = np.exp(-dy / np.where(lc > 0, lc, 1.0))
    rng = np.random.default_rng(seed)

    def cn(size):
        return (rng.standard_normal(size) + 1j * rng.standard_normal(size)) / math.sqrt(2.0)

    c = np.empty((ny, f.size), dtype=complex)
    c[0] = cn(f.size)
    s = np.sqrt(1.0 - rho**2)
    for j in range(1, ny):
        c[j] = rho * c[j - 1] + s * cn(f.size)
    spec = 0.5 * n * amp[None, :] * c
    return y, np.fft.irfft(spec, n, axis=1)


def iso8608_psd(cls: str | float, n_min: float, n_max: float, waviness: float = 2.0) -> Any:
    """ISO 8608 PSD ``Gd(n0) (n / n0)^-w`` (m^3) on ``[n_min, n_max]`` cycles/m, else 0.

    ``cls`` is a class letter A..H (its mean ``Gd(n0)``) or ``Gd(n0)`` in m^3.
    """
    if isinstance(cls, str):
        key = cls.strip().upper()
        if key not in ISO8608_CLASSES:
            raise RoadError(f"ISO 8608 class must be one of A..H, got {cls!r}")
        gd0 = ISO8608_CLASSES[key]
    else:
        gd0 = float(cls)
    if not (0 < n_min < n_max):
        raise RoadError(f"need 0 < n_min < n_max (cycles/m), got {n_min}, {n_max}")

    def psd(n: Any, dn: float | None = None) -> np.ndarray:
        n = np.asarray(n, dtype=float)
        out = np.zeros_like(n)
        sel = (n >= n_min) & (n <= n_max)
        out[sel] = gd0 * (n[sel] / ISO8608_N0) ** (-waviness)
        return out

    psd.gd0 = gd0  # type: ignore[attr-defined]
    return psd


def iso8608_road(
    cls: str,
    *,
    length: float = 100.0,
    spacing: float = 0.01,
    seed: int = 0,
    n_min: float | None = None,
    n_max: float = ISO8608_RANGE[1],
) -> Road:
    """A periodic ISO 8608 class road (unevenness), heights m.

    Parameters
    ----------
    cls : str
        Class A..H (Gd(n0) = 16e-6 .. 262144e-6 m^3, n0 = 0.1 cycles/m, w = 2).
    length : float
        Period, m (default 100 m).
    spacing : float
        Sample spacing, m (default 10 mm).
    seed : int
        Phase seed.
    n_min, n_max : float
        Band of the PSD, cycles/m (default ``max(0.011, 1/length)`` .. 2.83, ISO 8608's).
    """
    lo = max(ISO8608_RANGE[0], 1.0 / length) if n_min is None else float(n_min)
    n_max = min(float(n_max), 0.5 / spacing)
    psd = iso8608_psd(cls, lo, n_max)
    z = synthesize_profile(psd, length, spacing, seed=seed)
    return Road(
        z,
        spacing,
        name=f"iso8608-{str(cls).upper()}",
        provenance=(
            f"synthesised: ISO 8608 class {str(cls).upper()} (Gd(n0) = {psd.gd0:.6g} m^3, "
            f"w = 2) on n = {lo:.4g} .. {n_max:.4g} cycles/m, random phase seed {seed}, "
            f"periodic {z.size * spacing:.6g} m"
        ),
        periodic=True,
        meta={"iso8608_class": str(cls).upper(), "gd_n0_m3": psd.gd0, "seed": seed},
    )


def skewness(z: Any) -> float:
    """Sample skewness (third standardised moment) of the heights."""
    z = np.asarray(z, dtype=float)
    d = z - z.mean()
    s = np.sqrt(np.mean(d**2))
    return float(np.mean(d**3) / s**3) if s > 0 else 0.0


def _skew_transform(u: np.ndarray, g: float) -> np.ndarray:
    if abs(g) < 1e-9:
        return u.copy()
    return np.expm1(g * u) / g


def impose_skewness(z: Any, target: float, *, tol: float = 1e-3) -> np.ndarray:
    """Map heights monotonically (``(exp(g u) - 1) / g`` of the standardised heights) to a
    target skewness, keeping mean and rms; ``g`` by bisection. The spectrum changes a
    little (the map is nonlinear): measure it afterwards.

    Parameters
    ----------
    z : array_like
        Heights, m.
    target : float
        Skewness wanted (|target| <= 2; porous and SMA surfaces are negative, "positive
        texture" such as chip seal is positive).
    """
    z = np.asarray(z, dtype=float)
    if not (math.isfinite(target) and abs(target) <= 2.0):
        raise RoadError(f"skewness target must be within -2 .. 2, got {target}")
    mu, sd = z.mean(), z.std()
    if sd == 0:
        return z.copy()
    u = (z - mu) / sd

    def out(g):
        v = _skew_transform(u, g)
        return mu + sd * (v - v.mean()) / v.std()

    s0 = skewness(u)
    if abs(s0 - target) < tol:
        return z.copy()
    lo, hi = (0.0, 3.0) if target > s0 else (-3.0, 0.0)
    f_lo, f_hi = skewness(out(lo)) - target, skewness(out(hi)) - target
    if f_lo * f_hi > 0:
        raise RoadError(f"skewness {target} is out of reach of the transform")
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        fm = skewness(out(mid)) - target
        if abs(fm) < tol:
            break
        if fm * f_lo > 0:
            lo, f_lo = mid, fm
        else:
            hi = mid
    return out(mid)


def calibrate_mpd(
    road: Road, target: float, *, tol: float = 0.005, max_iter: int = 12, **mpd_kw: Any
) -> tuple[Road, float]:
    """Scale the heights of ``road`` so its MPD (ISO 13473-1, :func:`road_mpd`) is ``target``.

    MPD is not linear in the amplitude only because of the fixed spike threshold, so a
    few fixed-point iterations converge to ``tol`` (relative).

    Returns
    -------
    (Road, float)
        The scaled road and the scale factor applied.
    """
    if not (math.isfinite(target) and target > 0):
        raise RoadError(f"target MPD must be positive (m), got {target}")
    scale = 1.0
    base = road.z
    for _ in range(max_iter):
        r = Road(base * scale, road.spacing, x0=road.x0, y=road.y, periodic=road.periodic)
        m = road_mpd(r, **mpd_kw).mpd
        if not math.isfinite(m) or m <= 0:
            raise RoadError("MPD of the synthesised road is not valid; cannot calibrate it")
        if abs(m / target - 1.0) < tol:
            break
        scale *= target / m
    else:
        warnings.warn(
            f"MPD calibration stopped at {m * 1e3:.4g} mm for a target of {target * 1e3:.4g} mm",
            RoadWarning,
            stacklevel=2,
        )
    out = Road(
        base * scale,
        road.spacing,
        x0=road.x0,
        y=road.y,
        name=road.name,
        provenance=road.provenance,
        periodic=road.periodic,
        meta={**road.meta, "mpd_scale": scale},
    )
    return out, scale


def bands_from_wavelengths(wavelengths: Any) -> np.ndarray:
    """1/3-octave band indices ``k`` of centre wavelengths (m), e.g. 10 mm -> k = 20.

    Raises :class:`RoadError` if a wavelength is more than 3 % off a band centre
    ``10^(-k/10)`` m (nominal values such as 6.3 or 3.15 mm are within that).
    """
    lam = np.asarray(wavelengths, dtype=float)
    if lam.size == 0 or not np.all(np.isfinite(lam)) or np.any(lam <= 0):
        raise RoadError("band wavelengths must be finite and positive (m)")
    k = np.round(-10.0 * np.log10(lam)).astype(int)
    off = np.abs(lam / 10.0 ** (-k / 10.0) - 1.0)
    if np.any(off > 0.03):
        bad = lam[np.argmax(off)]
        raise RoadError(
            f"wavelength {bad * 1e3:.4g} mm is not a 1/3-octave band centre "
            f"(10^(-k/10) m: ..., 12.5, 10, 8, 6.3, 5, 4, 3.15, 2.5, ... mm)"
        )
    return k


def road_from_texture_spectrum(
    k: Any,
    levels_db: Any,
    *,
    length: float = 12.0,
    spacing: float = 0.5e-3,
    seed: int = 0,
    target_mpd: float | None = None,
    skew: float | None = None,
    width: float | None = None,
    dy: float = 1e-3,
    lateral_correlation: float | None = None,
    name: str = "synthetic",
    source: str = "user spectrum",
) -> Road:
    """Synthesise a periodic road from a 1/3-octave texture level spectrum.

    Parameters
    ----------
    k : array_like of int
        Band indices (centre wavelength ``10^(-k/10)`` m; see :func:`bands_from_wavelengths`).
    levels_db : array_like
        Texture levels, dB re 1e-6 m.
    length, spacing : float
        Period and sample spacing, m.
    seed : int
        Random-phase seed.
    target_mpd : float, optional
        Calibrate the amplitude to this MPD, m (ISO 13473-1 spot, alpha 3). Random phase
        does not preserve MPD; without a target the levels are reproduced exactly.
    skew : float, optional
        Impose this skewness before the calibration (changes the spectrum slightly).
    width, dy, lateral_correlation : float, optional
        Make a 2D map ``width`` wide (m) with lateral spacing ``dy`` (m) and correlation
        length (m; default half of each wavelength), see :func:`synthesize_map`.
    name, source : str
        Label and where the spectrum comes from (in the provenance).
    """
    psd = band_psd(k, levels_db)
    if width is None:
        z = synthesize_profile(psd, length, spacing, seed=seed)
        y = None
    else:
        y, z = synthesize_map(
            psd, length, spacing, float(width), float(dy),
            lateral_correlation=lateral_correlation, seed=seed,
        )  # fmt: skip
    if skew is not None:
        z = impose_skewness(z, skew)
    prov = f"synthesised: spectrum {source}; random phase seed {seed}"
    if skew is not None:
        prov += f"; skewness {skew:g} imposed"
    if width is not None:
        lc = (
            "half of each wavelength"
            if lateral_correlation is None
            else (f"{lateral_correlation * 1e3:.4g} mm")
        )
        prov += f"; 2D {width * 1e3:.4g} mm wide, lateral correlation {lc}"
    road = Road(
        z, spacing, y=y, name=name, periodic=True,
        provenance=prov + f"; periodic {z.shape[-1] * spacing:.6g} m",
        meta={"seed": seed, "k": [int(v) for v in np.atleast_1d(k)],
              "levels_db": [float(v) for v in np.atleast_1d(levels_db)]},
    )  # fmt: skip
    if target_mpd is not None:
        road, scale = calibrate_mpd(road, float(target_mpd))
        road.provenance += (
            f"; amplitude x{scale:.4g} to MPD {target_mpd * 1e3:.4g} mm (ISO 13473-1 spot, "
            f"alpha 3; levels shift by {20 * math.log10(scale):+.2f} dB)"
        )
        road.meta["target_mpd_m"] = float(target_mpd)
    return road


def texture_road(
    preset: str,
    *,
    length: float | None = None,
    spacing: float | None = None,
    seed: int = 0,
    target_mpd: float | None = None,
    width: float | None = None,
    dy: float | None = None,
    lateral_correlation: float | None = None,
) -> Road:
    """A synthetic textured road from a preset of :data:`contactsim.roads.TEXTURE_PRESETS`.

    Random-phase synthesis of the preset's 1/3-octave spectrum, its skewness imposed, then
    the amplitude calibrated to the preset's (or ``target_mpd``) MPD. ``width`` (m) makes
    a 2D map with lateral spacing ``dy`` (default 1 mm) and correlation
    ``lateral_correlation`` (m; default near-isotropic). Lengths in m; periodic.
    """
    key = preset.strip().lower()
    if key not in TEXTURE_PRESETS:
        raise RoadError(
            f"unknown texture preset {preset!r}; known: {', '.join(sorted(TEXTURE_PRESETS))}"
        )
    p = TEXTURE_PRESETS[key]
    return road_from_texture_spectrum(
        p["k"],
        p["levels_db"],
        length=p["length"] if length is None else float(length),
        spacing=p["spacing"] if spacing is None else float(spacing),
        seed=seed,
        target_mpd=p["mpd"] if target_mpd is None else float(target_mpd),
        skew=p.get("skewness"),
        width=width,
        dy=1e-3 if dy is None else float(dy),
        lateral_correlation=lateral_correlation,
        name=key if width is None else f"{key}-map",
        source=f"{p['title']}: {p['source']}",
    )


def read_spectrum(path: Any) -> tuple[np.ndarray, np.ndarray]:
    """Read a texture spectrum table: rows ``wavelength_mm, level_db`` (CSV/TSV, ``#``
    comments, optional header). Returns ``(k, levels_db)``."""
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        raise RoadError(f"spectrum file not found: {path}")
    rows = []
    for lineno, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        tok = [t for t in s.replace(",", " ").replace(";", " ").split()]
        try:
            vals = [float(t) for t in tok]
        except ValueError:
            if not rows:
                continue  # header
            raise RoadError(f"{path}: line {lineno} is not numeric: {s[:60]!r}") from None
        if len(vals) != 2:
            raise RoadError(f"{path}: line {lineno}: expected wavelength_mm, level_db")
        rows.append(vals)
    if not rows:
        raise RoadError(f"{path}: no rows of wavelength_mm, level_db")
    a = np.asarray(rows)
    return bands_from_wavelengths(a[:, 0] * 1e-3), a[:, 1]
