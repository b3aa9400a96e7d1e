"""Texture spectra (ISO 13473-4), ISO 8608 PSD and class, and synthesis round trips."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from contactsim.roads import (
    ISO8608_CLASSES,
    ISO8608_N0,
    Road,
    RoadError,
    band_psd,
    bands_from_wavelengths,
    illustrative_levels,
    impose_skewness,
    iso8608_class,
    iso8608_fit,
    iso8608_road,
    profile_psd,
    road_from_texture_spectrum,
    road_mpd,
    road_texture_spectrum,
    skewness,
    synthesize_map,
    synthesize_profile,
    texture_spectrum,
)

DX = 0.5e-3


def test_level_of_a_sine_in_its_band():
    x = DX * np.arange(8000)
    a = 0.3e-3
    ts = texture_spectrum(a * np.sin(2 * np.pi * x / 10e-3), DX)
    i = int(np.flatnonzero(ts.k == 20)[0])  # 10 mm band
    assert_allclose(ts.level_db[i], 20 * np.log10(a / np.sqrt(2) / 1e-6), atol=0.1,
                    err_msg="L = 20 log10(a_rms / 1 um) in the 10 mm band")  # fmt: skip
    assert np.all(np.delete(ts.level_db, i) < ts.level_db[i] - 25), "no leakage to neighbours"


def test_parseval_of_band_sums_on_a_periodic_profile():
    k, lv = illustrative_levels(10e-3)
    z = synthesize_profile(band_psd(k, lv), 4.0, DX, seed=3)
    n, g = profile_psd(z, DX, nperseg=z.size, window="boxcar")
    assert_allclose(g.sum() * (n[1] - n[0]), np.var(z), rtol=1e-10, err_msg="PSD integral")
    ts = texture_spectrum(z, DX, k=k, window="boxcar", nperseg=z.size)
    assert_allclose(ts.level_db, lv, atol=1e-8, err_msg="periodic synthesis is exact per band")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_synthesis_then_analysis_within_1p5_db(seed):
    """Random phase, then the standard (Welch, Hann) analysis a user would run on a file."""
    k, lv = illustrative_levels(12e-3, 48.0, 5.0, 3.0)
    z = synthesize_profile(band_psd(k, lv), 11.0, DX, seed=seed)
    ts = texture_spectrum(z, DX)
    common = np.isin(ts.k, k)
    assert common.sum() >= 12, "the analysis resolves most of the bands"
    err = ts.level_db[common] - lv[np.isin(k, ts.k)]
    assert np.max(np.abs(err)) < 1.5, f"band errors {np.round(err, 2)} dB"


def test_band_lookup_of_nominal_wavelengths():
    assert list(bands_from_wavelengths(np.array([10, 8, 6.3, 3.15, 2.5]) * 1e-3)) == [
        20, 21, 22, 25, 26]  # fmt: skip
    with pytest.raises(RoadError, match="not a 1/3-octave band centre"):
        bands_from_wavelengths([9e-3])


@pytest.mark.parametrize("cls", ["A", "C", "E", "H"])
def test_iso8608_synthesis_matches_its_psd(cls):
    r = iso8608_road(cls, length=200.0, seed=7)
    assert r.periodic and r.spacing == pytest.approx(0.01)
    g0 = ISO8608_CLASSES[cls]
    # exact: the periodogram of the periodic profile is the target on every bin
    n, g = profile_psd(r.z, r.spacing, nperseg=r.nx, window="boxcar")
    sel = (n >= 0.011) & (n <= 2.83)
    assert_allclose(g[sel], g0 * (n[sel] / ISO8608_N0) ** -2, rtol=1e-9, err_msg="exact PSD")
    # the estimator a user runs (Welch): fitted level and octave bands within 5 %
    fit = iso8608_fit(r.z, r.spacing)
    assert fit["iso8608_class"] == cls
    assert_allclose(fit["gd_n0_m3"], g0, rtol=0.05, err_msg="fitted Gd(n0)")
    n, g = profile_psd(r.z, r.spacing, nperseg=2000)
    for lo in (0.8, 1.6):
        s = (n >= lo) & (n < min(2 * lo, 2.83))
        assert_allclose(g[s].mean(), np.mean(g0 * (n[s] / ISO8608_N0) ** -2), rtol=0.05,
                        err_msg=f"Welch PSD, octave from {lo} cycles/m")  # fmt: skip


def test_iso8608_class_limits():
    for c, m in ISO8608_CLASSES.items():
        assert iso8608_class(m) == c
        assert iso8608_class(1.99 * m) == c
    assert iso8608_class(0.0) == "A" and iso8608_class(1.0) == "H"
    assert iso8608_fit(np.zeros(10) + np.arange(10) * 1e-9, 0.5e-3) is None


def test_map_lines_spectrum_and_lateral_correlation():
    k, lv = illustrative_levels(8e-3)
    lc = 5e-3
    y, z = synthesize_map(band_psd(k, lv), 2.0, DX, 0.06, 1e-3, lateral_correlation=lc, seed=2)
    assert z.shape == (61, 4000) and y[0] == pytest.approx(-0.03)
    m = Road(z, DX, y=y, periodic=True)
    ts = road_texture_spectrum(m, k=k, window="boxcar", nperseg=z.shape[1])
    err = ts.level_db - lv
    assert np.max(np.abs(err[4:])) < 1.5, f"mean over lines {np.round(err, 2)} dB"
    zc = z - z.mean(axis=1, keepdims=True)
    for lag in (1, 5, 10):
        c = np.mean(zc[:-lag] * zc[lag:]) / np.mean(zc * zc)
        assert_allclose(c, np.exp(-lag * 1e-3 / lc), atol=0.05,
                        err_msg=f"lateral correlation at {lag} mm")  # fmt: skip


def test_skewness_and_mpd_calibration():
    rng = np.random.default_rng(0)
    z = rng.normal(size=20000) * 1e-3
    for target in (-1.0, 0.5):
        w = impose_skewness(z, target)
        assert abs(skewness(w) - target) < 2e-3
        assert_allclose([w.mean(), w.std()], [z.mean(), z.std()], rtol=1e-9, atol=1e-15)
    k, lv = illustrative_levels(11e-3)
    r = road_from_texture_spectrum(k, lv, length=3.0, seed=4, target_mpd=1.2e-3, skew=-0.5)
    assert_allclose(road_mpd(r).mpd, 1.2e-3, rtol=5e-3, err_msg="calibrated MPD")
    assert "amplitude" in r.provenance and r.periodic
    raw = road_from_texture_spectrum(k, lv, length=3.0, seed=4)
    assert abs(road_mpd(raw).mpd / 1.2e-3 - 1) > 0.01, "calibration did something"


def test_bad_inputs_of_synthesis_and_io(tmp_path):
    from contactsim.roads import (
        calibrate_mpd,
        flat,
        iso8608_psd,
        read_spectrum,
        save_road,
    )

    k, lv = illustrative_levels(10e-3)
    cases = [
        (lambda: band_psd(k, lv[:-1]), "same length"),
        (lambda: band_psd([20, 20], [40, 41]), "distinct"),
        (lambda: synthesize_profile(band_psd(k, lv), 1e-3, DX), "only 2 samples"),
        (lambda: synthesize_profile(lambda n: -np.ones_like(n), 1.0, DX), "non-negative"),
        (lambda: iso8608_psd("C", 1.0, 0.5), "n_min < n_max"),
        (lambda: impose_skewness(np.ones(10) + np.arange(10), 5.0), "within -2 .. 2"),
        (lambda: calibrate_mpd(Road(np.zeros(4000), DX), -1.0), "positive"),
        (lambda: save_road(flat(), tmp_path / "f.npz"), "no samples to save"),
        (lambda: save_road(Road([0.0, 1e-3], DX), tmp_path / "f.xls"), "cannot save"),
        (lambda: read_spectrum(tmp_path / "none.csv"), "not found"),
        (lambda: Road(np.zeros(10), DX).check_covers(1.0, 0.0), "bad interval"),
        (lambda: Road(np.zeros(10), DX).extended(-1.0), "positive length"),
        (lambda: texture_spectrum(np.zeros(12), DX), "too short"),
        (lambda: iso8608_class(float("nan")), "finite non-negative"),
    ]
    for fn, msg in cases:
        with pytest.raises(RoadError, match=msg):
            fn()
    f = tmp_path / "s.csv"
    f.write_text("wavelength_mm,level_db\n10,40,3\n")
    with pytest.raises(RoadError, match="expected wavelength_mm, level_db"):
        read_spectrum(f)
    f.write_text("# only a comment\n")
    with pytest.raises(RoadError, match="no rows"):
        read_spectrum(f)


def test_empty_band_level_is_none_in_as_dict():
    d = road_texture_spectrum(Road(np.zeros(4000), DX)).as_dict()
    assert d["texture_level_db"] and all(v is None for v in d["texture_level_db"])
