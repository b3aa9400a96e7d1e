"""The Road type, analytic roads and spec strings: values, coverage, extension, bad input."""

import math
import warnings

import numpy as np
import pytest
from numpy.testing import assert_allclose

from contactsim.roads import (
    DEFAULT_ROAD,
    Road,
    RoadError,
    RoadWarning,
    parse_length,
    road_from_samples,
    road_from_spec,
)


def test_analytic_specs_values_and_units():
    s = road_from_spec("sine:amp=0.5mm,wl=10mm")
    xi = np.array([0.0, 2.5e-3, 5e-3, 7.5e-3, 1234.0025])
    assert_allclose(s.height(xi), 0.5e-3 * np.sin(2 * np.pi * xi / 0.01), atol=1e-15)
    assert s.xi_range == (-math.inf, math.inf) and s.spacing == 0.0 and not s.is_2d
    # bare numbers are mm, m and um accepted
    assert_allclose(road_from_spec("sine:amp=0.5,wl=0.01m").height(xi), s.height(xi), atol=1e-15)
    assert parse_length("30um") == pytest.approx(30e-6) and parse_length("0.2m") == 0.2
    st = road_from_spec("step:h=5mm,x=0.2m")
    assert_allclose(st.height([0.1, 0.2, 0.3]), [0, 5e-3, 5e-3])
    cl = road_from_spec("cleat:h=10mm,w=20mm,x=0.2m")
    assert_allclose(cl.height([0.199, 0.2, 0.219, 0.2201]), [0, 0.01, 0.01, 0])
    fl = road_from_spec("flat")
    h = fl.height(np.zeros((3, 4)), np.ones((3, 4)))
    assert h.shape == (3, 4) and not h.any()
    st.check_covers(-1e6, 1e6)  # analytic: unbounded
    assert st.extended(100.0) is st


@pytest.mark.parametrize(
    "spec, msg",
    [
        ("bumpy", "unknown road spec"),
        ("sine:amp=1mm", "missing wl"),
        ("sine:amp=1furlong,wl=1mm", "unknown unit"),
        ("sine:amp=1mm,wl=-2mm", "positive wavelength"),
        ("cleat:h=1mm,w=0mm", "positive width"),
        ("step:height", "key=value"),
        ("sine:amp=1mm,wl=2mm,colour=red", "unknown key"),
        ("iso8608:class=Z", "A..H"),
        ("iso8608:class=C,length=100", r"no unit; a bare number is mm, .* 0\.1 m road"),
        ("iso8608:class=C,length=1000", "Give the unit: length=1000m"),
        ("texture:preset=sma-0-11,length=11", "has no unit"),
        ("iso8608:class=C,seed=1.5", "seed must be a non-negative integer, got '1.5'"),
        ("texture:preset=sma-0-11,seed=x", "seed must be a non-negative integer"),
        ("iso8608:class=C,seed=-1", "non-negative integer"),
        ("texture:preset=cobbles", "unknown texture preset"),
        ("no/such/file.csv", "not found"),
    ],
)
def test_bad_specs_say_what_is_wrong(spec, msg):
    with pytest.raises(RoadError, match=msg):
        road_from_spec(spec)


def test_profile_linear_interpolation_and_coverage():
    rng = np.random.default_rng(0)
    z = rng.normal(size=200) * 1e-3
    r = Road(z, 1e-3, x0=0.5, name="t")
    xi = rng.uniform(0.5, 0.5 + 0.199, 1000)
    assert_allclose(r.height(xi), np.interp(xi, r.x, z), rtol=0, atol=1e-15)
    assert_allclose(r.height(r.x), z, atol=1e-15, err_msg="samples are reproduced")
    # y is ignored by a profile (applied across the width)
    assert_allclose(r.height(xi, np.full_like(xi, 0.07)), r.height(xi))
    assert r.height(0.6, np.zeros((2, 3))).shape == (2, 3), "xi and y broadcast"
    assert r.xi_range == pytest.approx((0.5, 0.699))
    with pytest.raises(RoadError, match=r"covers xi = 0.5 .. 0.699 m.*extended"):
        r.height([0.8])
    lo, hi = r.xi_range  # covers() and height() agree at the ends (one tolerance)
    for d in (3e-10, 3e-9):
        assert r.covers(lo - d, hi + d) == (d < 1e-9)
        if d < 1e-9:
            assert_allclose(r.height([lo - d, hi + d]), z[[0, -1]], atol=1e-12)
        else:
            with pytest.raises(RoadError, match="covers xi"):
                r.height([hi + d])
    with pytest.raises(RoadError) as e:
        r.check_covers(0.5, 11.5)
    assert "too short" in str(e.value) and "11 m" in str(e.value) and "--repeat" in str(e.value)
    r.check_covers(0.5, 0.699)


def test_map_bilinear_against_scipy():
    from scipy.interpolate import RegularGridInterpolator

    rng = np.random.default_rng(1)
    x = 1e-3 * np.arange(50)
    y = -0.01 + 2e-3 * np.arange(11)
    z = rng.normal(size=(11, 50)) * 1e-3
    r = Road(z, 1e-3, y=y)
    ref = RegularGridInterpolator((y, x), z, method="linear")
    xi = rng.uniform(0, 0.049, 500)
    yy = rng.uniform(-0.01, 0.01, 500)
    assert_allclose(r.height(xi, yy), ref(np.column_stack([yy, xi])), atol=1e-15)
    assert r.is_2d and r.y_range == pytest.approx((-0.01, 0.01))
    with pytest.raises(RoadError, match="needs the lateral y"):
        r.height(xi)
    with pytest.raises(RoadError, match="mm wide"):
        r.height([0.01], [0.02])


def test_periodic_wraps_seamlessly_and_extension_modes():
    n = 64
    x = np.arange(n) * 1e-3
    z = 1e-3 * np.sin(2 * np.pi * x / (n * 1e-3))
    p = Road(z, 1e-3, periodic=True, name="p")
    xi = np.linspace(-0.3, 0.3, 777)
    assert_allclose(p.height(xi + p.length), p.height(xi), atol=1e-12)
    assert_allclose(p.height(xi), 1e-3 * np.sin(2 * np.pi * xi / p.length), atol=2e-6)
    p.check_covers(0.0, 11.0)
    for mode in ("repeat", "mirror"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a periodic road needs no extension: no warning
            e = p.extended(0.5, mode)
        assert "extended" in e.provenance
        assert e.periodic and e.xi_range == (-math.inf, math.inf), "coverage kept unbounded"
        e.check_covers(-3.0, 11.0)
        assert_allclose(e.height(xi), p.height(xi), atol=1e-15)

    q = Road(np.arange(5.0) * 1e-3, 1e-3, name="ramp")
    with pytest.warns(RoadWarning, match="mirrored"):
        m = q.extended(0.012, "mirror")
    assert_allclose(m.z[:13] * 1e3, [0, 1, 2, 3, 4, 3, 2, 1, 0, 1, 2, 3, 4])
    with pytest.warns(RoadWarning, match="seam"):
        rp = q.extended(0.01, "repeat")
    assert_allclose(rp.z[:9] * 1e3, [0, 1, 2, 3, 0, 1, 2, 3, 0])
    with pytest.raises(RoadError, match="'repeat' or 'mirror'"):
        q.extended(1.0, "wrap")


def test_bad_road_data_messages():
    with pytest.raises(RoadError, match="NaN/Inf"):
        Road([0.0, np.nan, 0.0], 1e-3)
    with pytest.raises(RoadError, match="spacing"):
        Road([0.0, 1.0], 0.0)
    with pytest.raises(RoadError, match="needs the lateral positions"):
        Road(np.zeros((2, 3)), 1e-3)
    with pytest.raises(RoadError, match="NaN/Inf"):
        Road([0.0, 1.0], 1e-3).height([np.nan])


def test_cleaning_gaps_units_spacing_order():
    x = np.arange(0, 0.1, 1e-3)
    z = 1e-3 * np.sin(2 * np.pi * x / 0.02)
    zg = z.copy()
    zg[10:14] = np.nan  # 5 mm gap: within the default 10 mm
    r = road_from_samples(x, zg)
    assert_allclose(r.z[10:14], np.interp(x[10:14], x[[9, 14]], z[[9, 14]]))
    zg[30:50] = np.nan  # 21 mm gap
    with pytest.raises(RoadError, match=r"21 mm at x = 0.03 m.*max_gap = 10 mm"):
        road_from_samples(x, zg)
    assert road_from_samples(x, zg, max_gap=0.05).z.size == x.size
    with pytest.raises(RoadError, match="wrong unit"):
        road_from_samples(x, z * 1e3)  # mm values taken as m
    with pytest.warns(RoadWarning, match="units='m'"):
        road_from_samples(x, z * 1e-6)
    xu = x + np.where(np.arange(x.size) % 2, 3e-4, 0.0)
    with pytest.warns(RoadWarning, match="uneven spacing"):
        ru = road_from_samples(xu, z)
    assert_allclose(np.diff(ru.x), ru.spacing, rtol=1e-9)
    order = np.random.default_rng(2).permutation(x.size)
    with pytest.warns(RoadWarning, match="out of order"):
        ro = road_from_samples(x[order], z[order])
    assert_allclose(ro.z, z, atol=1e-15)
    with pytest.warns(RoadWarning) as rec:
        rd = road_from_samples(np.r_[x, x[5]], np.r_[z, z[5] + 2e-4])
    assert any("duplicated" in str(w.message) for w in rec)
    assert rd.z[5] == pytest.approx(z[5] + 1e-4)


def test_default_road_resolves_to_textured_curated_surface():
    r = road_from_spec(DEFAULT_ROAD)
    assert r.periodic and not r.is_analytic
    r.check_covers(0.0, 11.2)
    assert 0.3e-3 < np.std(r.z) < 3e-3


def test_synthetic_specs():
    r = road_from_spec("iso8608:class=E,length=40m,seed=3,dx=20mm")
    assert r.periodic and r.spacing == pytest.approx(0.02) and r.length == pytest.approx(40.0)
    assert r.meta["iso8608_class"] == "E"
    t = road_from_spec("texture:preset=dac-0-11,length=1m,seed=2,mpd=0.8mm")
    from contactsim.roads import road_mpd

    assert t.periodic and t.length == pytest.approx(1.0)
    assert_allclose(road_mpd(t).mpd, 0.8e-3, rtol=5e-3, err_msg="spec mpd= calibrates")
    m = road_from_spec("texture:preset=sma-0-8,length=0.2m,width=20mm,dy=2mm,lc=4mm")
    assert m.is_2d and m.z.shape == (11, 400)
    with pytest.warns(RoadWarning, match="mirrored"):
        e = Road(m.z[:, :50], m.spacing, y=m.y).extended(0.1, "mirror")
    assert e.z.shape == (11, 201) and e.is_2d


def test_resampled_linear_and_average():
    x = 1e-3 * np.arange(201)
    z = 1e-3 * np.sin(2 * np.pi * x / 0.05)
    r = Road(z, 1e-3)
    fine = r.resampled(0.25e-3)
    assert_allclose(fine.z, np.interp(fine.x, x, z), atol=1e-15)
    assert fine.length == pytest.approx(r.length)
    coarse = r.resampled(2e-3, method="average")
    assert_allclose(coarse.z[1], z[1:3].mean(), atol=1e-15, err_msg="bins ((k-1) dx, k dx]")
    with pytest.raises(RoadError, match="coarser"):
        r.resampled(0.5e-3, method="average")
    w = Road(1e-3 * np.arange(8.0), 1e-3, periodic=True).resampled(2e-3, method="average")
    assert_allclose(w.z * 1e3, [3.5, 1.5, 3.5, 5.5], err_msg="periodic bins wrap into bin 0")
    p = Road(z[:-1], 1e-3, periodic=True)
    q = p.resampled(0.3e-3)  # 200 mm period kept exact
    assert q.periodic and q.length == pytest.approx(p.length, abs=1e-15)
    xi = np.linspace(-0.5, 0.5, 301)
    assert_allclose(q.height(xi), 1e-3 * np.sin(2 * np.pi * xi / 0.05), atol=2e-5)
    m = Road(np.vstack([z, -z]), 1e-3, y=[0.0, 0.01]).resampled(0.5e-3)
    assert m.is_2d and m.z.shape == (2, 401)
    assert_allclose(m.z[1], -m.z[0], atol=1e-15)
