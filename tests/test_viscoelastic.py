"""The viscoelastic tread layer (issue 23, item 2; docs/tread.md): the Prony series' exact
step against closed forms, its fit to the compound's data, and the regular grid's run."""

import numpy as np
import pytest

from contactsim.contact._viscoelastic import (
    COMPOUNDS,
    SPREADS,
    PronySeries,
    compound_data,
    fit_prony,
    tread_prony,
)

NAME = COMPOUNDS[0]


def _steady_harmonic(p: PronySeries, omega: float, dt: float, periods: float = 3.0):
    """Step the complex force exp(i w t) through ``p`` from its exact steady state at t = 0;
    return e_n / f_n over the last period (the stepped complex compliance)."""
    st = p.step(dt)
    n = int(round(periods * 2 * np.pi / omega / dt))
    t = np.arange(n + 1) * dt
    f = np.exp(1j * omega * t)[:, None]  # one cell
    q = (p.J / (1 + 1j * omega * p.tau))[:, None] * f[0]
    ratio = np.empty(n + 1, complex)
    ratio[0] = st.strain(q, f[0])[0] / f[0, 0]
    for k in range(1, n + 1):
        e = st.J_eff * f[k] + st.history(q, f[k - 1])
        q = st.update(q, f[k - 1], f[k])
        assert np.allclose(e, st.strain(q, f[k]), rtol=1e-13, atol=0)
        ratio[k] = e[0] / f[k, 0]
    last = int(round(2 * np.pi / omega / dt))
    return ratio[-last:]


@pytest.mark.parametrize("freq", [100.0, 1000.0])
def test_harmonic_force_reproduces_the_complex_compliance(freq):
    """(a) A harmonic force on one cell, stepped: in steady state e/f = J*(w) in amplitude
    and phase, the error second order in dt (first-order hold of the force): within 1e-3 in
    amplitude and 1e-3 rad in phase at 64 steps a period."""
    p = tread_prony(NAME, "nominal")
    w = 2 * np.pi * freq
    Jx = p.compliance(w)
    errs = []
    for spp in (16, 32, 64):
        r = _steady_harmonic(p, w, 2 * np.pi / w / spp)
        amp = np.max(np.abs(np.abs(r) / abs(Jx) - 1))
        ph = np.max(np.abs(np.angle(r / Jx)))
        errs.append(max(amp, ph))
    assert errs[-1] < 1e-3, errs
    orders = np.log2(np.asarray(errs[:-1]) / np.asarray(errs[1:]))
    assert np.all((orders > 1.8) & (orders < 2.3)), (errs, orders)


def test_standard_linear_solid_creep_and_ramp_are_exact():
    """(b) One Prony term (a standard linear solid): a step load follows its closed-form
    creep curve, and a ramp its closed-form response, to 1e-12 relative at any dt (the
    exponential integrator is exact for a force linear over each step)."""
    J0, J1, tau = 1 / 20e6, 1 / 6e6, 3e-3
    p = PronySeries(J0=J0, J=[J1], tau=[tau])
    F, rate = 100.0, 4e4
    for dt in (1e-5, 4.95e-5, 2e-3, 0.05):
        st = p.step(dt)
        n = 60
        t = np.arange(n + 1) * dt
        # step at t = 0: loaded at once (unrelaxed), then held
        q, f = st.zero_state(1), np.array([F])
        e = [st.strain(q, f)[0]]
        for _ in range(n):
            e.append((st.J_eff * f + st.history(q, f))[0])
            q = st.update(q, f, f)
        exact = F * (J0 + J1 * (1 - np.exp(-t / tau)))
        np.testing.assert_allclose(e, exact, rtol=1e-12, atol=0)
        np.testing.assert_allclose(p.creep(t), exact / F, rtol=1e-14)
        # ramp from rest: e = rate (J0 t + J1 (t - tau (1 - exp(-t / tau))))
        q, fp = st.zero_state(1), np.array([0.0])
        e = [0.0]
        for k in range(1, n + 1):
            fk = np.array([rate * t[k]])
            e.append((st.J_eff * fk + st.history(q, fp))[0])
            q, fp = st.update(q, fp, fk), fk
        exact = rate * (J0 * t + J1 * (t + tau * np.expm1(-t / tau)))
        np.testing.assert_allclose(e[1:], exact[1:], rtol=1e-12, atol=0)


def test_relaxed_state_stays_and_limits():
    """The relaxed state under a constant force stays (e = J(inf) f every step); the step's
    weights tend to the trapezoidal rule for dt << tau and to an instant follower for
    dt >> tau; with every J_k = 0 the step is the elastic layer (J_eff = J0, no history)."""
    p = tread_prony(NAME, "high")
    st = p.step(4.95e-5)
    f = np.array([3.0, 0.0, 7.5])
    q = st.relaxed_state(f)
    for _ in range(5):
        e = st.J_eff * f + st.history(q, f)
        q = st.update(q, f, f)
        np.testing.assert_allclose(e, p.relaxed * f, rtol=1e-14)
    assert p.J0 < st.J_eff < p.relaxed
    x = 5e-8 / p.tau
    s2 = p.step(5e-8)
    assert np.max(x) < 0.01  # Taylor series to x^4 hold to 1e-9 here
    np.testing.assert_allclose(s2.b1, x / 2 - x**2 / 6 + x**3 / 24 - x**4 / 120, rtol=1e-9)
    np.testing.assert_allclose(s2.b0, x / 2 - x**2 / 3 + x**3 / 8 - x**4 / 30, rtol=1e-9)
    s3 = p.step(1e3)  # b1 = 1 - tau / dt when exp(-dt / tau) underflows
    np.testing.assert_allclose(s3.J_eff, p.relaxed - p.J @ p.tau / 1e3, rtol=1e-14)
    el = PronySeries(J0=2e-7, J=np.zeros(3), tau=[1e-4, 1e-3, 1e-2]).step(5e-5)
    assert el.J_eff == 2e-7
    np.testing.assert_array_equal(el.history(el.relaxed_state(f), f), 0.0)
    with pytest.raises(ValueError, match=">= 0"):
        PronySeries(J0=1e-7, J=[-1e-8], tau=[1e-3])


@pytest.mark.parametrize("spread", SPREADS)
def test_fit_reproduces_the_data(spread):
    """(c) The NNLS Prony fit against the compound's table over 10 Hz - 10 kHz: E' within
    0.5 % and tan delta within 1 % (measured 0.15-0.17 % and 0.17-0.27 %), the relaxed
    modulus the set's static modulus to 1e-9, every term non-negative."""
    d = compound_data(NAME)
    s = d["sets"][spread]
    f = np.asarray(d["table"]["f_Hz"])
    assert f[0] == 10.0 and f[-1] == 1e4
    Ed = np.asarray(s["E_storage_Pa"]) + 1j * np.asarray(s["E_loss_Pa"])
    p = tread_prony(NAME, spread)
    Ef = p.modulus(2 * np.pi * f)
    assert np.max(np.abs(Ef.real / Ed.real - 1)) < 5e-3
    assert np.max(np.abs((Ef.imag / Ef.real) / (Ed.imag / Ed.real) - 1)) < 1e-2
    assert abs(1 / p.relaxed / s["E_static_Pa"] - 1) < 1e-9
    assert p.J0 >= 0 and np.all(p.J >= 0)
    # the set spans what it says: several times stiffer at 1 kHz, tan delta 0.1-0.3
    E1k = p.modulus(2 * np.pi * 1e3)
    assert 2 * (1 - 5e-3) <= E1k.real / s["E_static_Pa"] <= 5 * (1 + 5e-3)
    assert 0.1 <= E1k.imag / E1k.real <= 0.3 * (1 + 1e-2)


def test_data_file_carries_its_source_and_conditions():
    d = compound_data(NAME)
    assert d["temperature_C"] == 20.0
    src = " ".join(d["sources"])
    assert "Gent" in src and "1958" in src and "s41598-021-97921-0" in src
    assert "equation" in d["model"] and "model, not measurement" in d["status"]
    for spread in SPREADS:
        s = d["sets"][spread]
        assert len(s["E_storage_Pa"]) == len(s["E_loss_Pa"]) == len(d["table"]["f_Hz"])
    with pytest.raises(ValueError, match="unknown tread compound"):
        compound_data("nope")
    with pytest.raises(ValueError, match="unknown tread spread"):
        tread_prony(NAME, "medium")


def test_fit_recovers_a_known_series():
    """The fit on the series' own modulus, on its own retardation times, gives it back."""
    tau = np.array([1e-5, 1e-4, 1e-3, 1e-2])
    p = PronySeries(J0=3e-8, J=[1e-8, 4e-8, 0.0, 6e-8], tau=tau)
    f = np.logspace(1, 4, 31)
    E = p.modulus(2 * np.pi * f)
    q = fit_prony(f, E.real, E.imag, static_modulus=1 / p.relaxed, taus=tau)
    np.testing.assert_allclose(q.J0, p.J0, rtol=1e-7)
    np.testing.assert_allclose(q.J, p.J, rtol=1e-6, atol=1e-14)


# --------------------------------------------------------------------------- the grid
def _grid_case():
    from test_fine_grid import Egg, _residual, _system

    s = _system()
    kw = dict(grid_mm=4.0, residual=_residual(s.grid.nc), start="static", lcp_tol=1e-12)
    return s, Egg, kw


def test_regular_grid_runs_the_viscoelastic_layer():
    """(d) A short run of the synthetic system over the egg-crate road with the nominal
    layer: it runs, stays finite, keeps the static start (fully relaxed: the elastic
    layer of the static modulus) and, stiffer at the texture's 2 kHz, loads the tyre more
    unevenly than the elastic 5 MPa layer."""
    from contactsim.contact import prepare_run, simulate

    s, Egg, kw = _grid_case()
    kw.update(duration=1e-3, dt=1e-4, node_frames=3)
    run = prepare_run(s, Egg(), tread="viscoelastic", **kw)
    assert run.params.options.tread.model == "viscoelastic"
    assert run.params.options.tread.spread == "nominal"
    p = tread_prony(NAME, "nominal")
    assert p.J0 < run.visco.step.J_eff < p.relaxed  # the step's LCP: the instantaneous layer
    assert any("history is read between grid columns" in n for n in run.notes)  # 0.45 cells
    v = run.execute()
    e = simulate(s, Egg(), **kw)
    for r in (v, e):
        assert np.all(np.isfinite(r.total_force)) and np.all(np.isfinite(r.node_disp))
    # the static start: the relaxed layer is the elastic one of the static modulus (5 MPa)
    assert 1 / p.relaxed == pytest.approx(5e6, rel=1e-14)
    np.testing.assert_allclose(
        v.node_force[0], e.node_force[0], rtol=0, atol=1e-9 * e.node_force.max()
    )
    assert np.std(v.total_force) > 1.5 * np.std(e.total_force)


def test_viscoelastic_layer_without_memory_is_the_elastic_layer(monkeypatch):
    """(d) With every J_k = 0 the viscoelastic run is the elastic run of modulus 1 / J0,
    to round-off (the same layer, a zero history)."""
    import contactsim.contact._regular as regular
    from contactsim.contact import simulate

    s, Egg, kw = _grid_case()
    kw.update(duration=1e-3, dt=1e-4, node_frames=11)
    e = simulate(s, Egg(), tread_modulus=5e6, **kw)
    bare = PronySeries(J0=1 / 5e6, J=np.zeros(4), tau=[1e-5, 1e-4, 1e-3, 1e-2])
    monkeypatch.setattr(regular, "tread_prony", lambda compound, spread: bare)
    v = simulate(s, Egg(), tread="viscoelastic", **kw)
    scale = np.max(e.node_force)
    np.testing.assert_allclose(v.node_force, e.node_force, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(v.total_force, e.total_force, rtol=1e-12)
    np.testing.assert_allclose(
        v.node_disp, e.node_disp, rtol=0, atol=1e-12 * np.abs(e.node_disp).max()
    )


def test_whole_cell_steps_carry_the_history_exactly():
    """Advection: a whole cell a step relabels the lattice (an exact shift); a fraction of
    a cell reads it by interpolation once, so the error does not grow with the steps."""
    from contactsim.contact._fine_grid import fine_grid
    from contactsim.contact._viscoelastic import GridLayer
    from test_fine_grid import _system

    fg = fine_grid(_system().grid, 2.0)
    p = PronySeries(J0=1e-7, J=[1e-7], tau=[1e9])
    gl = GridLayer(p.step(1e-4), None, fg)
    x, y = fg.xy[:, 0], fg.xy[:, 1]

    def field(dx):
        return np.cos(2 * np.pi * (x + dx) / 0.03) * np.cos(2 * np.pi * y / 0.02)

    inner = (x + 20 * fg.spacing < x.max()) & (x - 2 * fg.spacing > x.min())
    st = gl.relaxed_state(field(0.0))
    for n in range(1, 6):
        st = gl.advance(st, 1.0)
        assert st.phi == 0.0
        got = gl._to_grid(st.q[0], st.phi) / 1e-7
        np.testing.assert_allclose(got[inner], field(n * fg.spacing)[inner], rtol=0, atol=1e-14)
    st = gl.relaxed_state(field(0.0))
    errs = []
    for n in range(1, 41):
        st = gl.advance(st, 0.45)
        if n in (1, 40):
            got = gl._to_grid(st.q[0], st.phi) / 1e-7
            errs.append(np.max(np.abs(got - field(0.45 * n * fg.spacing))[inner]))
    # one linear interpolation of a 30 mm wave on 2 mm cells (phi (1 - phi) (k h)^2 / 2 =
    # 2.2 % at most): the same after 1 and after 40 steps
    assert errs[0] < 0.025 and errs[1] < 0.025, errs


def test_fe_node_grid_refuses_the_viscoelastic_layer_in_one_line():
    """(e) The viscoelastic layer is the regular grid's: the FE-node grid refuses it in one
    line naming grid_mm."""
    from contactsim.contact import simulate

    s, Egg, kw = _grid_case()
    with pytest.raises(ValueError, match="runs on a regular grid") as e:
        simulate(s, Egg(), tread="viscoelastic", duration=1e-3, residual=kw["residual"])
    assert "grid_mm" in str(e.value) and "\n" not in str(e.value)


def test_dt_auto_moves_the_viscoelastic_layer_a_whole_fraction_of_a_cell():
    """dt auto with the viscoelastic layer: h / (m V), the largest such dt within the
    elastic run's dt auto (two cells and 2 mm of road a step at most, 1e-4 s), so the
    history's interpolation weights cycle at the cell-passing frequency (no note); the
    elastic run's is the grid rule itself."""
    from contactsim.contact import prepare_run

    s, Egg, kw = _grid_case()
    kw.update(duration=2e-4)
    e = prepare_run(s, Egg(), **kw)
    v = prepare_run(s, Egg(), tread="viscoelastic", **kw)
    h, V = v.fine.spacing, v.params.speed_m_s
    assert e.params.dt_s == pytest.approx(min(1e-4, 2e-3 / V, 2 * h / V), rel=1e-12)
    m = V * v.params.dt_s / h
    assert 1 / m == pytest.approx(round(1 / m), abs=1e-9) and v.params.dt_s <= e.params.dt_s
    assert h / (V * (round(1 / m) - 1)) > e.params.dt_s  # the largest such dt
    assert not any("grid cells a step" in n for n in v.notes)
