"""Which 1/3-octave bands are converged (issue 23, item 3): the rules of contactsim._bands
on synthetic facts, the summary's keys, the result file and the CLI's table."""

import dataclasses
import json

import h5py
import numpy as np
import pytest

from contactsim import _bands
from contactsim._bands import band_convergence, band_limited_peak, criterion_limits
from contactsim.contact import simulate
from contactsim.contact._synthetic import synthetic_system
from contactsim.results import SimulationResult, read_band_convergence

HALF = 10.0 ** (1.0 / 20.0)  # upper edge / centre

#: facts of a run on the FE nodes: 4 mm nodes at 20 m/s, dt 5e-5 s (1 mm of road a step)
NODES = dict(grid="nodes", spacing_m=4e-3, speed_m_s=20.0, dt_s=5e-5, top_mode_hz=1000.0,
             tread="none")  # fmt: skip


def _around(limit_hz):
    """Two band centres whose upper edges lie 1 % below and 1 % above ``limit_hz``."""
    return [limit_hz / HALF * 0.99, limit_hz / HALF * 1.01]


def _flip(criterion, limit_hz, **facts):
    c = band_convergence(_around(limit_hz), **facts)
    assert [f[criterion] for f in c.flags] == [True, False], (criterion, c.limit_hz)
    return c


def test_each_rule_flips_at_its_threshold():
    V, s, dt = 20.0, 4e-3, 5e-5
    # grid: FE nodes V / (11 s), a regular grid V / (4 h)
    _flip("grid", V / (_bands.GRID_NODES_DIVISOR * s), **NODES)
    reg = dict(NODES, grid="regular", spacing_m=1e-3, fe_spacing_m=s)
    _flip("grid", V / (_bands.GRID_REGULAR_DIVISOR * 1e-3), **reg)
    # time step: 1 / (16 dt) on the nodes, 1 / (4.5 dt) on a regular grid
    _flip("dt", 1 / (_bands.DT_NODES_DIVISOR * dt), **NODES)
    _flip("dt", 1 / (_bands.DT_REGULAR_DIVISOR * dt), **reg)
    # modes: 0.5 x the highest mode
    _flip("modes", _bands.MODES_FRACTION * 1000.0, **NODES)
    _flip("modes", _bands.MODES_FRACTION * 300.0, **dict(NODES, top_mode_hz=300.0))
    # tread: the meshed tread on the nodes to 400 Hz, the grid's layer to 500 Hz
    _flip("tread", 400.0, **NODES)
    _flip("tread", 500.0, **dict(reg, tread="auto"))


def test_thresholds_are_the_documented_ones():
    """The numbers the docs and the docstring quote (a change must change them too)."""
    assert _bands.GRID_NODES_DIVISOR == 11 and _bands.GRID_REGULAR_DIVISOR == 4
    assert _bands.DT_NODES_DIVISOR == 16 and _bands.DT_REGULAR_DIVISOR == 4.5
    assert _bands.ROAD_PER_STEP_MAX_M == 1.1e-3 and _bands.MODES_FRACTION == 0.4
    assert _bands.TREAD_LIMIT_HZ == {"nodes:none": 400.0, "nodes:*": 0.0, "regular:*": 500.0,
                                     "regular:viscoelastic": 630.0,
                                     "nodes:viscoelastic": 630.0}  # fmt: skip
    # builtin:fe3d at 80 km/h on its nodes, dt auto: 513 Hz grid, 1263 Hz dt, 391 Hz modes
    lim, _ = criterion_limits(grid="nodes", spacing_m=3.9389e-3, speed_m_s=80 / 3.6,
                              dt_s=4.95e-5, top_mode_hz=978.6, tread="none")  # fmt: skip
    assert round(lim["grid"]) == 513 and round(lim["dt"]) == 1263 and round(lim["modes"]) == 391


def test_too_much_road_per_step_converges_no_band_in_dt():
    V = 20.0
    few = band_convergence([10.0], **dict(NODES, dt_s=1.1e-3 / V * 1.01))
    assert not few.flags[0]["dt"] and "mm a step" in few.reasons["dt"]
    assert band_convergence([10.0], **dict(NODES, dt_s=1.1e-3 / V * 0.99)).flags[0]["dt"]
    # a regular grid: no more than two cells a step (0.5 mm: 1 mm) ...
    reg = dict(NODES, grid="regular", spacing_m=0.5e-3, fe_spacing_m=4e-3)
    assert not band_convergence([10.0], **dict(reg, dt_s=1e-3 / V * 1.01)).flags[0]["dt"]
    assert band_convergence([10.0], **dict(reg, dt_s=1e-3 / V * 0.99)).flags[0]["dt"]
    # ... and no more than 2 mm (a 1.5 mm grid: 2 mm, not its two cells' 3 mm)
    reg = dict(reg, spacing_m=1.5e-3)
    assert not band_convergence([10.0], **dict(reg, dt_s=2e-3 / V * 1.01)).flags[0]["dt"]
    assert band_convergence([10.0], **dict(reg, dt_s=2e-3 / V * 0.99)).flags[0]["dt"]


def test_tread_is_converged_only_when_viscoelastic():
    centres = [100.0, 1000.0, 5000.0]
    for grid in ("nodes", "regular"):
        for tread in ("none", "winkler", "layer", "halfspace", "auto"):
            facts = dict(NODES, grid=grid, tread=tread, fe_spacing_m=4e-3)
            lim = _bands.TREAD_LIMIT_HZ.get(f"{grid}:{tread}", _bands.TREAD_LIMIT_HZ[f"{grid}:*"])
            c = band_convergence(centres, **facts)
            assert [f["tread"] for f in c.flags] == [x * HALF <= lim for x in centres]
            assert "viscoelastic" in c.reasons["tread"]
        # the viscoelastic compound: converged up to its published spread's 1 dB limit
        c = band_convergence(centres, **dict(NODES, grid=grid, tread="viscoelastic"))
        lim = _bands.TREAD_LIMIT_HZ[f"{grid}:viscoelastic"]
        assert [f["tread"] for f in c.flags] == [x * HALF <= lim for x in centres]
        assert c.limit_hz["tread"] == lim and "--tread-spread" in c.reasons["tread"]


def test_trusted_range_reasons_and_marks():
    # grid 455 Hz, dt 1250 Hz, modes 400 Hz, tread 630 Hz
    facts = dict(NODES, tread="viscoelastic")
    centres = [100.0, 200.0, 398.1, 501.2, 1000.0, 1585.0]
    c = band_convergence(centres, **facts)
    assert c.trusted_band_hz == (100.0, 200.0)
    assert c.marks() == ["ok", "ok", "m", "gm", "gmr", "gtmr"]
    assert set(c.reasons) == {"grid", "dt", "modes", "tread"}  # one line each that fails
    assert all("\n" not in r and r.startswith(k) for k, r in c.reasons.items())
    d = c.to_dict()
    assert d["trusted_band_hz"] == [100.0, 200.0] and d["limit_hz"]["tread"] == 630.0
    json.dumps(d)  # JSON-safe
    assert band_convergence([2000.0], **facts).trusted_band_hz is None
    # facts not recorded (an older file): not converged in those criteria
    old = band_convergence([100.0], **dict(NODES, top_mode_hz=None, spacing_m=float("nan")))
    assert not old.flags[0]["modes"] and not old.flags[0]["grid"]
    assert "not recorded" in old.reasons["modes"]


def test_band_limited_peak_drops_what_lies_above_the_cut():
    dt = 1e-4
    t = np.arange(4000) * dt
    x = 1000.0 + 50.0 * np.sin(2 * np.pi * 100 * t) + 200.0 * np.sin(2 * np.pi * 2000 * t)
    # the 200 N at 2 kHz gone to within 1.5 % (the cut-off's ringing at the ends)
    assert abs(band_limited_peak(x, dt, 500.0) - 1050.0) < 3.0
    assert abs(band_limited_peak(x, dt, 4000.0) - x.max()) < 1.0


# ------------------------------------------------------------------ runs
class Egg:
    """A 2-D road: h = amp cos(2 pi xi / lx) cos(2 pi y / ly) (as tests/test_fine_grid.py)."""

    xi_range = (-np.inf, np.inf)
    name = "egg"

    def __init__(self, amp=2e-4, lx=9e-3, ly=7e-3):
        self.amp, self.lx, self.ly = amp, lx, ly

    def height(self, xi, y):
        return (
            self.amp
            * np.cos(2 * np.pi * np.asarray(xi) / self.lx)
            * np.cos(2 * np.pi * np.asarray(y) / self.ly)
        )


def _system():
    # 4 mm nodes at 18 m/s: their grid rule stops at 409 Hz, a 3 mm grid's at 1.5 kHz
    return synthetic_system(nx=25, ny=7, n_modes=20, load=2000.0, spin=60.0, seed=3)


def _residual(nc, seed=4):
    A = np.random.default_rng(seed).normal(size=(nc, nc)) / nc
    return 2e-7 * (A @ A.T / nc + np.eye(nc))


#: 400 steps of 5e-5 s: bands 1-8 kHz (the residual keeps the FE nodes' step stable)
RUN = dict(duration=0.02, dt=5e-5, start="static", residual=_residual(175))


@pytest.fixture(scope="module")
def node_run():
    return simulate(_system(), Egg(), **RUN)


def test_summary_has_the_flags_and_the_band_limited_peak(node_run):
    r = node_run
    rp = r.run_params
    assert rp.top_mode_hz == pytest.approx(np.max(np.abs(_system().poles.imag)) / (2 * np.pi))
    assert rp.fe_spacing_m == pytest.approx(4e-3)
    s = r.summary()
    assert s["std_force_N"] == pytest.approx(np.std(r.total_force))
    b = s["third_octave"]
    assert len(b["converged"]) == len(b["centre_hz"]) > 0
    assert all(set(f) == {"grid", "dt", "modes", "tread"} for f in b["converged"])
    assert set(b["limit_hz"]) == {"grid", "dt", "modes", "tread"}
    # the static elastic tread converges no band: no trusted band, no band-limited peak
    assert b["trusted_band_hz"] is None and s["peak_force_band_limited_N"] is None
    assert s["band_limit_hz"] is None and set(b["reasons"]) >= {"grid", "tread"}
    json.dumps(s)


def test_a_trusted_band_gives_the_band_limited_peak():
    """With a viscoelastic tread (keyed on run_params.tread) the bands below the other
    limits are trusted, and the peak is that of the force low-passed at their upper edge."""
    r = simulate(_system(), Egg(), **dict(RUN, duration=0.1))  # bands from 200 Hz
    rp = r.run_params
    opts = rp.options
    tread = dataclasses.replace(opts.tread, model="viscoelastic")
    r.run_params = dataclasses.replace(rp, options=dataclasses.replace(opts, tread=tread))
    s = r.summary()
    b = s["third_octave"]
    assert b["limit_hz"]["tread"] == _bands.TREAD_LIMIT_HZ["nodes:viscoelastic"]
    lo, hi = b["trusted_band_hz"]
    limit = min(b["limit_hz"][k] for k in ("grid", "dt", "modes", "tread"))
    ok = [c for c in b["centre_hz"] if c * HALF <= limit]
    assert (lo, hi) == (ok[0], ok[-1]) and hi * HALF <= limit < hi * HALF**3
    assert s["band_limit_hz"] == pytest.approx(hi * HALF)
    peak = s["peak_force_band_limited_N"]
    assert peak == pytest.approx(band_limited_peak(r.total_force, r.dt, hi * HALF))
    assert np.mean(r.total_force) < peak < s["peak_force_N"]


def test_flags_round_trip_through_the_file(node_run, tmp_path):
    path = node_run.save(tmp_path / "r.h5")
    s = node_run.summary()["third_octave"]
    stored = read_band_convergence(path)
    for k in ("centre_hz", "converged", "trusted_band_hz", "limit_hz", "reasons"):
        assert stored[k] == s[k], k
    back = SimulationResult.load(path)
    assert back.run_params.top_mode_hz == node_run.run_params.top_mode_hz
    assert back.run_params.fe_spacing_m == node_run.run_params.fe_spacing_m
    assert back.summary()["third_octave"]["converged"] == s["converged"]
    with h5py.File(path, "r") as f:
        assert f["bands/converged"].shape == (len(s["centre_hz"]), 4)
        assert json.loads(f["bands"].attrs["criteria"]) == ["grid", "dt", "modes", "tread"]
    # a file without the new fields (written before issue 23) still loads: modes unknown
    with h5py.File(path, "a") as f:
        for k in ("top_mode_hz", "fe_spacing_m"):
            del f["run_params"].attrs[k]
        del f["bands"]
    old = SimulationResult.load(path)
    assert old.run_params.top_mode_hz is None and read_band_convergence(path) is None
    o = old.summary()["third_octave"]
    assert not any(f["modes"] or f["grid"] for f in o["converged"])


@pytest.mark.slow
def test_a_regular_grid_fails_fewer_bands_in_grid_than_the_fe_nodes(node_run):
    reg = simulate(_system(), Egg(), grid_mm=3.0, **RUN)
    a = node_run.summary()["third_octave"]
    b = reg.summary()["third_octave"]
    assert a["centre_hz"] == b["centre_hz"]
    fails = [sum(not f["grid"] for f in x["converged"]) for x in (a, b)]
    assert fails[1] < fails[0] == len(a["centre_hz"])
    assert reg.run_params.fe_spacing_m == pytest.approx(4e-3)
    assert b["limit_hz"]["grid"] == pytest.approx(18.0 / (4 * 3e-3))


# ------------------------------------------------------------------ CLI
@pytest.mark.usefixtures("contact_kernels")
def test_cli_marks_every_band_and_names_the_trusted_range(tmp_path, capsys):
    from contactsim.cli import main

    out = tmp_path / "run.h5"
    args = ["simulate", "--tyre", "builtin:ring-loaded", "--duration", "0.02", "--out",
            str(out), "--no-rrd", "--no-progress"]  # fmt: skip
    assert main(args) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    hz = [line.split()[1:] for line in lines if line.startswith("    Hz ")]
    conv = [line.split()[1:] for line in lines if line.startswith("  conv ")]
    assert len(hz) == len(conv) >= 1 and [len(r) for r in hz] == [len(r) for r in conv]
    s = SimulationResult.load(out).summary()["third_octave"]
    marks = [m for row in conv for m in row]
    crit, letters = _bands.CRITERIA, _bands.LETTERS
    want = ["".join(letters[c] for c in crit if not f[c]) or "ok" for f in s["converged"]]
    assert marks == want
    assert all(set(m) <= set("gtmr") or m == "ok" for m in marks)
    assert any(line.startswith("  conv: ok = converged") for line in lines)
    caveat = next(line for line in lines if "trusted (converged in all four)" in line)
    assert "grid" in caveat and "time step" in caveat and "modes" in caveat and "tread" in caveat
    assert "band-limited peak" in text and "std" in text and "mean contact area" in text
    # --json carries the same flags
    assert main([*args, "--json"]) == 0
    j = json.loads(capsys.readouterr().out)
    assert j["third_octave"]["converged"] == s["converged"]
    assert "trusted_band_hz" in j["third_octave"] and "peak_force_band_limited_N" in j
