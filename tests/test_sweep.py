"""Sweeps (contactsim.sweep): the spec, the store, sharing, failures, restart, on a
loopback Dask LocalCluster (threads, and processes once) with the ring tyres."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("xarray")
pytest.importorskip("zarr")

import contactsim  # noqa: E402
from contactsim.sweep import (  # noqa: E402
    STATUS,
    TIMING_VARIABLES,
    SpecError,
    SweepStats,
    load_spec,
    local_client,
    plot_levels,
    plot_spectra,
    run_sweep,
    seed_statistics,
    seeded_road,
    summary_rows,
    write_summary,
)

ROAD = "texture:preset=sma-0-11,length=4m"
#: the spec of the issue, as written
ISSUE_SPEC = {
    "sweep": {
        "tyre": ["builtin:ring-loaded"],
        "speed_kmh": [40, 80],
        "road": [ROAD],
        "seed": [1, 2],
        "duration": 0.05,
        "dt": 1e-4,
        "keep": ["summary", "spectra"],
    }
}


def _spec(**kw):
    base = dict(ISSUE_SPEC["sweep"])
    base.update(kw)
    return {"sweep": base}


@pytest.fixture(scope="module")
def threads():
    with local_client(2, processes=False) as client:
        yield client


def assert_same_store(a, b, skip=TIMING_VARIABLES, rtol=0.0):
    """Every variable of ``a`` and ``b`` (but wall times) equal, NaN equal: bit-identical
    by default; ``rtol`` for floats computed in different process layouts."""
    assert set(a.data_vars) == set(b.data_vars)
    assert a.attrs == b.attrs
    for name in a.data_vars:
        if name in skip:
            continue
        x, y = a[name].values, b[name].values
        if x.dtype.kind == "f":
            if rtol:
                np.testing.assert_allclose(x, y, rtol=rtol, atol=0, equal_nan=True, err_msg=name)
            else:
                assert np.array_equal(x, y, equal_nan=True), name
        elif rtol and name == "run_params":  # JSON: its numbers (stability radius) as floats
            for u, v in zip(x.ravel(), y.ravel(), strict=True):
                du, dv = json.loads(str(u) or "null"), json.loads(str(v) or "null")
                if not _close(du, dv, rtol):
                    keys = sorted(set(du) | set(dv)) if isinstance(du, dict) else [None]
                    off = {k: (du.get(k), dv.get(k)) for k in keys
                           if k is not None and not _close(du.get(k), dv.get(k), rtol)}  # fmt: skip
                    raise AssertionError(f"{name} differs in {off or (du, dv)}")
        else:
            assert (x == y).all(), name


def _close(u, v, rtol: float) -> bool:
    """Equal JSON values, floats to ``rtol`` relative; a string holding JSON (the record's
    ``options``, whose static load is an LCP sum) compared as the JSON it holds."""
    if isinstance(u, str) and isinstance(v, str) and u[:1] == v[:1] == "{" and u != v:
        try:
            u, v = json.loads(u), json.loads(v)
        except json.JSONDecodeError:
            return False
    if isinstance(u, list) and isinstance(v, list):
        return len(u) == len(v) and all(_close(a, b, rtol) for a, b in zip(u, v, strict=True))
    if isinstance(u, dict) and isinstance(v, dict):
        return u.keys() == v.keys() and all(_close(u[k], v[k], rtol) for k in u)
    if isinstance(u, float) and isinstance(v, float):
        return bool(np.isclose(u, v, rtol=rtol, atol=0.0, equal_nan=True))
    return u == v


# ----------------------------------------------------------------------------- the spec
def test_spec_issue_example_shape_and_cases(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text(
        "[sweep]\n"
        'tyre = ["builtin:ring-loaded"]\n'
        "speed_kmh = [40, 80]\n"
        f'road = ["{ROAD}"]\n'
        "seed = [1, 2]\n"
        "duration = 0.05\n"
        "dt = 1e-4\n"
        'keep = ["summary", "spectra"]\n'
    )
    spec = load_spec(toml)
    assert spec == load_spec(ISSUE_SPEC)
    assert spec.shape == (1, 1, 2, 1, 2) and spec.n_cases == 4
    roads = [c.road_spec for c in spec.cases()]
    assert roads == [f"{ROAD},seed=1", f"{ROAD},seed=2"] * 2
    assert spec.options["engine"] == "recursive" and spec.load_n == (None,)
    # dashes and scalars: a scalar is one fixed value
    s2 = load_spec({"tyre": "builtin:ring", "speed-kmh": 60, "road": "flat", "duration": 0.01})
    assert s2.shape == (1, 1, 1, 1, 1) and s2.speed_kmh == (60.0,)


@pytest.mark.parametrize(
    ("table", "match"),
    [
        ({"speed": [40]}, "unknown key 'speed'.*did you mean 'seed'|speed_kmh"),
        ({"tyre": []}, "tyre is an empty list"),
        ({"speed_kmh": [40, "fast"]}, "speed_kmh must be a speed"),
        ({"speed_kmh": [40, 40]}, "lists a value twice"),
        ({"speed_kmh": [-1]}, "finite and >= 0"),
        ({"seed": [1.5]}, "seed must be"),
        ({"seed": [-1]}, "non-negative"),
        ({"engine": "fast"}, "engine must be one of recursive, direct, table"),
        ({"dt": 0.0}, "dt .* must be finite and > 0"),
        ({"duration": 1e-5}, "shorter than one step"),
        ({"keep": ["everything"]}, "keep items are summary, spectra, time"),
        ({"road": [ROAD + ",seed=3"]}, "fixes its own seed"),
        ({"load_n": [0]}, "positive load"),
        ({"allow_coarse_dt": 1}, "allow_coarse_dt"),
        ({"tread_spread": "high"}, "tread_spread applies to tread = 'viscoelastic' only"),
        ({"tread": "viscoelastic", "tread_modulus_mpa": 8}, "tread_modulus_mpa is the modulus"),
        ({"tread_spread": "wild", "tread": "viscoelastic"}, "tread_spread must be one of"),
        ({"converged": True, "road": ["sma-0-11"]}, "give its 2D map, road = 'sma-0-11-map'"),
    ],
)
def test_spec_errors_name_the_key(table, match):
    with pytest.raises(SpecError, match=match):
        load_spec(_spec(**table))


def test_spec_converged_sets_grid_and_tread_unless_given():
    from contactsim.options import CONVERGED_GRID_MM
    from contactsim.sweep._spec import run_options

    spec = load_spec(_spec(converged=True, road=["sma-0-11-map"], tread_spread="low"))
    o = run_options(spec.options)
    assert o.grid.spacing_mm == CONVERGED_GRID_MM and o.tread.model == "viscoelastic"
    assert o.tread.spread == "low"
    spec = load_spec(_spec(converged=True, road=["sma-0-11-map"], grid_mm=2, tread="auto"))
    o = run_options(spec.options)
    assert CONVERGED_GRID_MM != 2.0
    assert o.grid.spacing_mm == 2.0 and o.tread.model == "auto"
    assert not run_options(load_spec(_spec()).options).grid.is_regular
    # dt auto on a 1 mm grid: two cells of road a step at the highest speed, as simulate's
    spec = load_spec(_spec(grid_mm=1, speed_kmh=[40, 80], dt="auto"))
    assert spec.options["dt"] == pytest.approx(2e-3 / (80 / 3.6), rel=1e-12)


def test_spec_missing_required_and_bad_files(tmp_path):
    with pytest.raises(SpecError, match="'road' is required"):
        load_spec({"tyre": "builtin:ring", "speed_kmh": 1, "duration": 0.01})
    with pytest.raises(SpecError, match="does not exist"):
        load_spec(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[sweep\n")
    with pytest.raises(SpecError, match="not valid TOML"):
        load_spec(bad)
    other = tmp_path / "other.toml"
    other.write_text('[sweep]\ntyre="builtin:ring"\n[extra]\na=1\n')
    with pytest.raises(SpecError, match="only a \\[sweep\\] table"):
        load_spec(other)


def test_spec_resolves_files_against_its_folder(tmp_path):
    (tmp_path / "road.csv").write_text("0,0\n1000,0.1\n")
    toml = tmp_path / "s.toml"
    toml.write_text(
        '[sweep]\ntyre="builtin:ring"\nspeed_kmh=50\nroad=["road.csv:datum=keep", "flat"]\n'
        "duration=0.01\n"
    )
    spec = load_spec(toml)
    assert spec.road == (str((tmp_path / "road.csv").resolve()) + ":datum=keep", "flat")


def test_seeded_road():
    assert seeded_road("texture:preset=sma-0-8", 4) == "texture:preset=sma-0-8,seed=4"
    assert seeded_road("iso8608:class=C,length=10m", 0) == "iso8608:class=C,length=10m,seed=0"
    assert seeded_road("flat", 3, first=True) == "flat"
    assert seeded_road("flat", 3, first=False) is None
    assert seeded_road("flat", None, first=False) == "flat"


def test_seed_statistics_matches_the_t_interval():
    from scipy import stats

    v = np.array([[1.0, 2.0, 4.0, np.nan], [5.0, np.nan, np.nan, np.nan]])
    mean, half, n = seed_statistics(v)
    x = np.array([1.0, 2.0, 4.0])
    lo, hi = stats.t.interval(0.95, 2, loc=x.mean(), scale=stats.sem(x))
    assert n.tolist() == [3, 1]
    assert mean[0] == pytest.approx(x.mean()) and mean[1] == 5.0
    assert half[0] == pytest.approx((hi - lo) / 2) and np.isnan(half[1])


# ----------------------------------------------------------------------------- sweeps
def test_issue_spec_dataset_matches_direct_simulations(threads, tmp_path):
    stats: list[SweepStats] = []
    ds = contactsim.sweep(ISSUE_SPEC, tmp_path / "s.zarr", client=threads, stats=stats)
    assert dict(ds.sizes) == {"tyre": 1, "load": 1, "speed": 2, "road": 1, "seed": 2, "band": 10}
    assert (ds["status"].values == STATUS["done"]).all() and ds["done"].values.all()
    s = stats[0]
    assert (s.cases, s.computed, s.done, s.failed, s.prepared) == (4, 4, 4, 0, 2)
    # units and provenance
    assert ds["speed"].attrs["units"] == "km/h" and ds["band"].attrs["units"] == "Hz"
    assert ds["mean_force_N"].attrs["units"] == "N"
    assert ds.attrs["contactsim_version"] == contactsim.__version__
    assert json.loads(ds.attrs["spec"])["seed"] == [1, 2]
    rp = json.loads(ds["run_params"].values[0, 0, 1, 0, 1])
    assert rp["road_spec"] == f"{ROAD},seed=2" and rp["speed_kmh"] == pytest.approx(80.0)
    assert rp["tyre_spec"] == "builtin:ring-loaded" and rp["n_steps"] == 500
    # each case is what simulate gives on its own (a different route: the tyre spec, its
    # own eigen-solve, no sharing)
    from contactsim.contact import simulate

    for iv, v in enumerate((40.0, 80.0)):
        for iseed, seed in enumerate((1, 2)):
            r = simulate(
                "builtin:ring-loaded", f"{ROAD},seed={seed}", speed_kmh=v, duration=0.05, dt=1e-4
            )
            F = r.total_force
            got = ds.isel(tyre=0, load=0, speed=iv, road=0, seed=iseed)
            np.testing.assert_allclose(got["mean_force_N"], F.mean(), rtol=1e-10)
            np.testing.assert_allclose(got["force_std_N"], F.std(), rtol=1e-8)
            np.testing.assert_allclose(got["peak_force_N"], F.max(), rtol=1e-10)
            c, rms, _ = r.third_octave_spectrum()
            np.testing.assert_allclose(ds["band"].values, c)
            np.testing.assert_allclose(got["band_force_rms_N"], rms, rtol=1e-8)
    # seeds differ, speeds differ: the sweep varies what it says it varies
    lv = ds["force_level_dB"].values[0, 0, :, 0, :]
    assert lv[0, 0] != lv[0, 1] and lv[0, 0] != lv[1, 0]


def test_sharing_gives_the_same_result_with_one_solve_per_tyre_speed(threads):
    spec = _spec(speed_kmh=[60], seed=[1, 2, 3], duration=0.02)
    shared, alone = [], []
    a = run_sweep(spec, client=threads, stats=shared)
    b = run_sweep(spec, client=threads, stats=alone, share=False)
    assert shared[0].prepared == 1 and alone[0].prepared == 0
    assert shared[0].computed == alone[0].computed == 3
    assert_same_store(a, b)


def test_failed_and_skipped_cases_do_not_stop_the_others(threads, tmp_path):
    spec = {
        "tyre": ["builtin:ring", "builtin:ring-loaded"],
        "load_n": [2000.0],
        "speed_kmh": [50],
        "road": ["flat", ROAD, "texture:preset=sma-0-11,length=0.05m"],
        "seed": [1, 2],
        "duration": 0.02,
        "keep": ["summary"],
    }
    stats: list[SweepStats] = []
    ds = run_sweep(spec, tmp_path / "f.zarr", client=threads, stats=stats)
    st = ds["status"].values[:, 0, 0]  # (tyre, road, seed)
    err = ds["error"].values[:, 0, 0]
    # the unloaded ring at 2000 N: flat once (its second seed slot skipped), the texture
    # road for both seeds; a 5 cm texture road cannot be synthesised
    assert st[0].tolist() == [[1, 3], [1, 1], [2, 2]]
    assert "takes no seed" in err[0, 0, 1]
    assert err[0, 2, 0].startswith("RoadError: ")
    np.testing.assert_allclose(ds["mean_force_N"].values[0, 0, 0, 0, 0], 2000.0, rtol=1e-6)
    # the loaded ring takes no load_n: failed with the reason, every seed slot of it
    assert st[1].tolist() == [[2, 3], [2, 2], [2, 2]] and "loaded basis" in err[1, 1, 0]
    assert np.isnan(ds["mean_force_N"].values[1]).all()
    s = stats[0]
    assert s.done + s.failed + s.skipped == s.cases == 12
    assert (s.done, s.skipped, s.failed) == (3, 2, 7)


@pytest.mark.slow
def test_interrupted_sweep_resumes_to_the_same_store(threads, tmp_path):
    spec = _spec(speed_kmh=[40, 60, 80], duration=0.02, keep=["summary", "spectra", "time"])
    full = run_sweep(spec, tmp_path / "full.zarr", client=threads)

    written = []

    def stop_after_two(done, total, outcome):
        written.append(outcome.index)
        if len(written) == 2:
            raise KeyboardInterrupt

    part_path = tmp_path / "part.zarr"
    stats: list[SweepStats] = []
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, part_path, client=threads, progress=stop_after_two, stats=stats)
    assert stats[0].interrupted and stats[0].computed == 2
    import xarray as xr

    part = xr.open_zarr(part_path, consolidated=False).load()
    done = part["done"].values
    assert done.sum() == 2
    assert np.isnan(part["mean_force_N"].values[~done]).all()
    assert np.isnan(part["total_force_N"].values[~done]).all()
    # the same call again computes only the 4 missing cases
    stats = []
    resumed = run_sweep(spec, part_path, client=threads, stats=stats)
    # one eigen-solve per speed that still has a case to run
    speeds_left = int(np.count_nonzero((~done).any(axis=(0, 1, 3, 4))))
    assert (stats[0].computed, stats[0].done, stats[0].prepared) == (4, 6, speeds_left)
    assert_same_store(resumed, full)
    assert full["total_force_N"].dims[-1] == "time" and full.sizes["time"] == 201
    # nothing left: a third call computes nothing and opens no cluster
    stats = []
    run_sweep(spec, part_path, stats=stats)
    assert stats[0].computed == 0


def test_store_of_another_spec_is_refused(threads, tmp_path):
    out = tmp_path / "s.zarr"
    run_sweep(_spec(speed_kmh=[40], seed=[1], duration=0.01), out, client=threads)
    with pytest.raises(ValueError, match="holds another sweep .*speed_kmh: \\[40.0\\] -> "):
        run_sweep(_spec(speed_kmh=[50], seed=[1], duration=0.01), out, client=threads)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "notes.txt").write_text("not a store")  # an empty folder is a new store
    with pytest.raises(ValueError, match="not a sweep store"):
        run_sweep(_spec(duration=0.01), tmp_path / "junk", client=threads)
    assert not (tmp_path / "junk" / ".contactsim-lock").exists(), "the lock is released"


def test_summary_table_and_figures(threads, tmp_path):
    spec = _spec(road=[ROAD, "texture:preset=sma-0-8,length=4m"], duration=0.03)
    ds = run_sweep(spec, client=threads)
    rows = summary_rows(ds)
    assert len(rows) == 4 and all(r["seeds_done"] == 2 for r in rows)
    lv = ds["force_level_dB"].values
    assert rows[0]["force_level_dB"] == pytest.approx(lv[0, 0, 0, 0].mean())
    assert math.isfinite(rows[0]["force_level_ci95_dB"])
    csv_path, md_path = write_summary(ds, tmp_path / "study")
    lines = csv_path.read_text().splitlines()
    assert lines[0].startswith("tyre,load_N,speed_kmh,road,seeds_done") and len(lines) == 5
    assert md_path.read_text().count("\n| builtin:ring-loaded") == 4
    fig = plot_levels(ds, tmp_path / "levels.png")
    assert len(fig.axes[0].lines) == 2 and len(fig.axes[0].collections) == 2  # CI bands
    fig = plot_spectra(ds, tmp_path / "spectra.png")
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) == 2
    assert (tmp_path / "levels.png").stat().st_size > 1000


def _listening(pids) -> list[str]:
    """``ip:port`` of every TCP socket the processes ``pids`` listen on."""
    import psutil

    out = []
    for pid in pids:
        for c in psutil.Process(pid).net_connections(kind="inet"):
            if c.status == psutil.CONN_LISTEN:
                out.append(f"{c.laddr.ip}:{c.laddr.port}")
    return out


def test_threads_cluster_listens_on_loopback_only(threads):
    import os

    socks = _listening({os.getpid()})
    assert socks and all(a.startswith("127.0.0.1:") for a in socks), socks


def test_unknown_tyre_fails_its_cases_only(threads):
    ds = run_sweep(
        _spec(tyre=["builtin:nope", "builtin:ring-loaded"], seed=[1], duration=0.01), client=threads
    )
    st = ds["status"].values[:, 0, :, 0, 0]
    assert st.tolist() == [[2, 2], [1, 1]]
    assert ds["error"].values[0, 0, 0, 0, 0].startswith("loading tyre builtin:nope: ")


@pytest.mark.slow
def test_process_cluster_on_loopback_matches_threads(threads):
    import os

    spec = _spec(speed_kmh=[60], duration=0.02)
    ref = run_sweep(spec, client=threads)
    with local_client(2, processes=True) as client:
        addrs = list(client.scheduler_info()["workers"]) + [client.scheduler.address]
        assert all(a.startswith("tcp://127.0.0.1:") for a in addrs), addrs
        pids = {os.getpid(), *client.run(os.getpid).values()}
        socks = _listening(pids)
        assert socks and all(a.startswith("127.0.0.1:") for a in socks), socks
        ds = run_sweep(spec, client=client)
    assert (ds["status"].values == STATUS["done"]).all()
    # the same numbers from worker processes as from threads; not bit for bit: a fresh CI
    # clone beside two busy processes differed in the last bits of the band levels (the
    # restart test, same layout both times, stays bit for bit)
    assert_same_store(ds, ref, rtol=1e-9)


def test_module_is_callable_and_a_module():
    import types

    import contactsim.sweep as sw

    assert isinstance(contactsim.sweep, types.ModuleType) and callable(contactsim.sweep)
    assert contactsim.sweep is sw and sw.run_sweep is run_sweep
    with pytest.raises(ValueError, match="workers must be a positive integer"):
        with local_client(0):
            pass


def test_spec_defaults_follow_simulate(tmp_path):
    """dt "auto" is simulate's default at the sweep's highest speed (one time axis for all
    cases); tread "auto" as simulate (no Winkler layer on top of a meshed FE tread)."""
    from contactsim.contact import auto_dt
    from contactsim.sweep import load_spec

    p = tmp_path / "s.toml"
    p.write_text(
        '[sweep]\ntyre = "builtin:ring-loaded"\nspeed_kmh = [40, 100]\nroad = "flat"\n'
        "duration = 0.01\n"
    )
    spec = load_spec(p)
    assert spec.options["dt"] == auto_dt(100 / 3.6) < auto_dt(40 / 3.6)
    assert spec.options["tread"] == "auto"
    p.write_text(p.read_text() + 'dt = "fine"\n')
    with pytest.raises(Exception, match="dt"):
        load_spec(p)
