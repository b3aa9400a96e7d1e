"""SimulationResult: derived quantities, HDF5 round trip, spectrum, plot, rerun hook."""

import numpy as np
import pytest

from contactsim.results import SimulationResult, third_octave_bands


def _result(nt=2000, dt=1e-4, f_hz=100.0, amp=30.0):
    t = np.arange(nt) * dt
    nc = 4
    xy = np.array([[-0.01, 0.0], [0.0, 0.0], [0.01, 0.0], [0.02, 0.0]])
    F = np.zeros((nt, nc))
    F[:, 1] = 500 + amp * np.sin(2 * np.pi * f_hz * t)
    F[:, 2] = 250.0
    F[:10, :] = 0.0
    return SimulationResult.from_arrays(
        t=t,
        node_force=F,
        node_disp=np.zeros((nt, nc)),
        residual=np.zeros(nt),
        iterations=np.ones(nt, dtype=np.int64),
        node_xy=xy,
        node_z=np.zeros(nc),
        node_area=np.full(nc, 1e-5),
        params={
            "dt": dt,
            "engine": "recursive",
            "speed_kmh": 50.0,
            "runtime_s": 0.1,
            "tyre": "t",
            "road": "r",
        },
    )


def test_derived_quantities():
    r = _result()
    n = 100
    np.testing.assert_allclose(r.total_force[n], r.node_force[n].sum())
    expected_x = (r.node_force[n, 1] * 0.0 + 250 * 0.01) / r.total_force[n]
    np.testing.assert_allclose(r.centroid[n], [expected_x, 0.0], err_msg="force centroid")
    np.testing.assert_allclose(r.contact_area[n], 2e-5, err_msg="area of loaded nodes")
    assert np.all(np.isnan(r.centroid[:10])), "no contact: centroid undefined"
    s = r.summary()
    assert s["steps"] == r.t.size - 1 and s["realtime_factor"] == pytest.approx(r.t[-1] / 0.1)
    np.testing.assert_allclose(s["peak_force_N"], r.total_force.max())


def test_save_load_round_trip(tmp_path):
    r = _result()
    r.params["interrupted"] = True
    p = r.save(tmp_path / "run.h5")
    q = SimulationResult.load(p)
    for k in ("t", "node_force", "total_force", "centroid", "contact_area", "iterations"):
        np.testing.assert_array_equal(getattr(q, k), getattr(r, k), err_msg=k)
    assert q.params["engine"] == "recursive" and q.interrupted
    import h5py

    with h5py.File(p, "r") as f:
        assert {"t", "total_force", "node_force", "centroid"} <= set(f.keys())
    with pytest.raises(FileNotFoundError):
        SimulationResult.load(tmp_path / "none.h5")


def test_third_octave_spectrum_parseval_and_tone():
    r = _result(nt=10000, dt=1e-4, f_hz=100.0, amp=30.0)
    fc, rms, level = r.third_octave_spectrum()
    np.testing.assert_allclose(fc, third_octave_bands(fc[0], fc[-1]))
    k = int(np.argmin(np.abs(fc - 100.0)))
    np.testing.assert_allclose(rms[k], 30 / np.sqrt(2), rtol=0.02, err_msg="tone in its band")
    x = r.total_force - r.total_force.mean()
    total = np.sum(rms**2)
    assert total <= np.mean(x**2) * (1 + 1e-12), "band powers cannot exceed the variance"
    np.testing.assert_allclose(level[k], 20 * np.log10(rms[k]), rtol=1e-12)


def test_plot_writes_png(tmp_path):
    r = _result(nt=300)
    out = tmp_path / "run.png"
    r.plot(out)
    assert out.stat().st_size > 10_000


def test_log_rerun_delegates_to_viz(tmp_path):
    r = _result(nt=200)
    import contactsim.viz as viz

    if hasattr(viz, "log_result"):
        r.log_rerun(tmp_path / "run.rrd")
        rrd = tmp_path / "run.rrd"
        assert rrd.exists() and rrd.stat().st_size > 0, "log_rerun must write a non-empty .rrd"
    else:
        with pytest.raises(ImportError, match="log_result"):
            r.log_rerun(tmp_path / "run.rrd")


def test_third_octave_default_bands_are_resolved():
    """Default bands follow the roads' resolved-band rule: upper edge <= 0.8 Nyquist and
    at least 4 FFT bins per band; explicit f_min / f_max keep bands by centre."""
    from contactsim.roads._spectra import band_edges

    r = _result(nt=2000, dt=1e-4)
    fc, _, _ = r.third_octave_spectrum()
    lo, hi = band_edges(fc)
    assert np.all(hi <= 0.8 * 0.5 / 1e-4), "upper edge within 0.8 Nyquist"
    assert np.all((hi - lo) * 2000 * 1e-4 >= 4), "at least 4 bins per band"
    assert fc[-1] == pytest.approx(10**3.5) and fc[0] == pytest.approx(10**2.0)
    fc2, _, _ = r.third_octave_spectrum(f_min=5.0, f_max=5000.0)
    np.testing.assert_allclose(fc2, third_octave_bands(5.0, 5000.0))
