"""Fine contact grid (issue 16): FFT layer, interpolation, matrix-free LCP and time run
against their dense counterparts."""

import numpy as np
import pytest

from contactsim.contact import prepare_run, simulate
from contactsim.contact._fft_layer import FFTLayer
from contactsim.contact._fine_grid import fine_grid, holdout_error, interpolation_matrix
from contactsim.contact._fine_lcp import FineOperator, pcg_lcp
from contactsim.contact._foh import foh_coefficients
from contactsim.contact._grid import ContactGrid
from contactsim.contact._lcp import solve_lcp
from contactsim.contact._synthetic import synthetic_system
from contactsim.contact._tread import halfspace_compliance, layer_compliance


class Egg:
    """A 2-D road: h = amp cos(2 pi xi / lx) cos(2 pi y / ly), unbounded."""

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


def _regular(nx, ny, dx, dy):
    x = np.arange(nx) * dx
    y = np.arange(ny) * dy
    X, Y = np.meshgrid(x, y, indexing="ij")
    return ContactGrid(xy=np.column_stack([X.ravel(), Y.ravel()]), z_static=np.zeros(X.size))


@pytest.mark.parametrize("thickness", [None, 3e-3])
@pytest.mark.parametrize("nx, ny", [(9, 7), (1, 5), (6, 1)])
def test_fft_layer_matches_dense_influence(thickness, nx, ny):
    """The pruned transforms (row FFTs over the data rows only) against the dense
    influence matrix, on grids with a single row or column too."""
    dx, dy = 1.1e-3, 0.8e-3
    lay = FFTLayer(nx, ny, dx, dy, 5e6, 0.45, thickness)
    if min(nx, ny) > 1:
        g = _regular(nx, ny, dx, dy)
        if thickness is None:
            D = halfspace_compliance(g, 5e6, 0.45)
        else:
            D = layer_compliance(g, 5e6, thickness, 0.45)
        assert np.max(np.abs(lay.dense() - D)) <= 1e-10 * np.max(np.abs(D))
    else:  # a contact grid needs two nodes per line: the kernel's own matrix (checked above)
        D = lay.dense()
    p = np.random.default_rng(1).uniform(-1, 1, (nx, ny))
    u = lay.apply(p).ravel()
    ref = D @ p.ravel()
    assert np.max(np.abs(u - ref)) <= 1e-10 * np.max(np.abs(ref))
    # a wrap-around would show at the far corner from a single loaded corner cell
    e = np.zeros((nx, ny))
    e[0, 0] = 1.0
    assert np.max(np.abs(lay.apply(e).ravel() - D[:, 0])) <= 1e-10 * D[0, 0]


def test_interpolation_exact_for_linear_field():
    rng = np.random.default_rng(2)
    nodes = np.vstack([[[0, 0], [1, 0], [0, 1], [1, 1]], rng.uniform(0, 1, (40, 2))]) * 0.05
    pts = rng.uniform(0.0, 0.05, (300, 2))
    W = interpolation_matrix(nodes, pts)
    lin = 3.0 * nodes[:, 0] - 2.0 * nodes[:, 1] + 0.1
    assert np.max(np.abs(W @ lin - (3.0 * pts[:, 0] - 2.0 * pts[:, 1] + 0.1))) < 1e-14
    assert np.allclose(np.asarray(W.sum(axis=1)).ravel(), 1.0)
    with pytest.raises(ValueError, match="outside"):
        interpolation_matrix(nodes, np.array([[0.2, 0.2]]))


def _system():
    return synthetic_system(nx=25, ny=7, n_modes=20, load=2000.0, spin=60.0, seed=3)


def _residual(nc, seed=4):
    A = np.random.default_rng(seed).normal(size=(nc, nc)) / nc
    return 2e-7 * (A @ A.T / nc + np.eye(nc))


def test_holdout_error_reports_linear_field_exact():
    s = _system()
    g = s.grid
    lin = 2.0 * g.xy[:, 0] + g.xy[:, 1]
    err = holdout_error(g, lin, every=4)
    assert err["n_held_out"] > 0 and err["max_abs"] < 1e-14


def test_matrix_free_lcp_matches_dense():
    s = _system()
    fg = fine_grid(s.grid, 4.0)
    assert 200 < fg.n <= 2000
    lay = FFTLayer(*fg.shape, fg.spacing, fg.spacing, 5e6, 0.5, 4e-3)
    _, _, c1 = foh_coefficients(s.poles, 1e-4)
    C_fe = 2.0 * np.real((s.L * c1) @ s.R) + _residual(s.grid.nc)
    op = FineOperator(fg, C_fe, lay)
    assert op.has_skew  # the spinning system is not symmetric: the fixed point is exercised
    C = op.dense()
    f = np.random.default_rng(5).uniform(0, 1, fg.n)
    assert np.max(np.abs(op(f) - C @ f)) <= 1e-12 * np.max(np.abs(C @ f))
    assert np.allclose(op.diag, np.diag(C), rtol=1e-12)
    q = 2e-4 * np.cos(fg.xy[:, 0] / 3e-3) * np.cos(fg.xy[:, 1] / 4e-3) - 5e-5
    d = solve_lcp(C, q, method="bpp", tol=1e-12)
    assert 0 < np.count_nonzero(d.f) < fg.n
    its = {}
    for pre in (True, False):
        r = pcg_lcp(op, q, tol=1e-12, precondition=pre)
        assert r.iterations > 0
        assert np.max(np.abs(r.f - d.f)) <= 1e-6 * np.max(d.f)
        its[pre] = r.iterations
    # the preconditioner is there to cut the iterations: it must (here 2x or more)
    assert its[True] < its[False]


@pytest.mark.parametrize("scale", [1.0, 100.0])
def test_preconditioner_is_symmetric_positive_definite(scale):
    s = _system()
    fg = fine_grid(s.grid, 4.0)
    lay = FFTLayer(*fg.shape, fg.spacing, fg.spacing, 5e6, 0.5, 4e-3)
    _, _, c1 = foh_coefficients(s.poles, 1e-4)
    # scale 100: a structure far softer than the layer, as builtin:fe3d's (~80x under a
    # smooth load); the Woodbury part handles it exactly
    C_fe = scale * (2.0 * np.real((s.L * c1) @ s.R) + _residual(s.grid.nc))
    op = FineOperator(fg, C_fe, lay)
    P = op.preconditioner()
    Pd = np.column_stack([P(e) for e in np.eye(fg.n)])
    # float32 FFTs inside: symmetric to single precision, not to round-off
    assert np.max(np.abs(Pd - Pd.T)) <= 1e-5 * np.max(np.abs(Pd))
    assert np.linalg.eigvalsh(0.5 * (Pd + Pd.T)).min() > 0
    C = op.dense()
    S = 0.5 * (C + C.T)
    lam = np.sort(np.linalg.eigvals(Pd @ S).real)
    ec = np.linalg.eigvalsh(S)
    # (here: 2.8 against 4.0 at scale 1, 1.2 against 7.8 at scale 100)
    assert lam[-1] / lam[0] < ec[-1] / ec[0] / (3.0 if scale > 1 else 1.0)


def test_shift_x_carries_a_linear_field_and_drops_what_leaves():
    s = _system()
    fg = fine_grid(s.grid, 4.0)
    v = 3.0 * fg.xy[:, 0] - 2.0 * fg.xy[:, 1] + 1.0
    np.testing.assert_array_equal(fg.shift_x(v, 0.0), v)
    for cells in (1.3, -2.6, 0.5):
        out = fg.to_grid(fg.shift_x(v, cells))
        g = fg.to_grid(v)
        nx = g.shape[0]
        for i in range(nx):
            src = i + cells
            i0 = int(np.floor(src))
            inside = 0 <= i0 and i0 + 1 < nx
            for j in range(g.shape[1]):
                if not fg.mask[i, j]:
                    continue
                if inside and fg.mask[i0, j] and fg.mask[i0 + 1, j]:
                    want = 3.0 * (fg.x[i] + cells * fg.spacing) - 2.0 * fg.y[j] + 1.0
                    assert abs(out[i, j] - want) <= 1e-12 * 10
                elif not (0 <= i0 <= nx - 1 or 0 <= i0 + 1 <= nx - 1):
                    assert out[i, j] == 0.0


@pytest.mark.slow
def test_time_run_fine_matches_dense():
    """The matrix-free projected CG and the dense pivoting solver step the same run: the
    same grid forces at every kept frame and the same totals (to the LCP tolerance)."""
    s = _system()
    kw = dict(
        duration=2e-3,
        dt=1e-4,
        grid_mm=4.0,
        residual=_residual(s.grid.nc),
        lcp_tol=1e-11,
        start="static",
        node_frames=21,
    )
    a = simulate(s, Egg(), solver="pcg", **kw)
    b = simulate(s, Egg(), solver="dense", **kw)
    assert a.run_params.n_contact == b.run_params.n_contact <= 2000
    assert a.run_params.grid == "regular" and a.run_params.lcp == "pcg"
    assert a.frame_index.tolist() == list(range(21))
    assert abs(a.total_force[0] - 2000.0) < 1e-6 * 2000.0
    assert np.ptp(a.total_force) > 1.0  # the road does load the tyre dynamically
    scale = np.max(b.node_force)
    assert np.max(np.abs(a.node_force - b.node_force)) <= 1e-6 * scale
    assert np.max(np.abs(a.total_force - b.total_force)) <= 1e-6 * np.max(b.total_force)
    np.testing.assert_array_equal(a.contact_area, b.contact_area)
    # the series are those of the grid's forces, frame by frame
    np.testing.assert_allclose(a.total_force, a.node_force.sum(axis=1), rtol=1e-12)
    h2 = (4e-3) ** 2
    np.testing.assert_allclose(a.contact_area, np.count_nonzero(a.node_force, axis=1) * h2)


@pytest.mark.slow
def test_fine_run_flat_road_stays_static():
    s = _system()
    r = simulate(
        s, Egg(amp=0.0), duration=1e-3, grid_mm=4.0, residual=_residual(s.grid.nc),
        start="static", lcp_tol=1e-10,
    )  # fmt: skip
    assert np.max(np.abs(r.total_force - r.total_force[0])) < 1e-6 * r.total_force[0]
    # the grid's surface does not move on a flat road: the static start's displacement
    # (to the LCP tolerance asked, 1e-10, as the total force above)
    np.testing.assert_allclose(r.node_disp, r.node_disp[:1] + 0 * r.node_disp, rtol=1e-6)


def test_regular_grid_refuses_what_it_does_not_run_in_one_line():
    """Every option works on both grids or is refused in one line that says why."""
    s = _system()
    kw = dict(duration=5e-4, grid_mm=4.0, residual=_residual(s.grid.nc))
    for extra, needle in (
        ({"engine": "table"}, "engine='table'"),
        ({"precision": "single"}, "precision='single'"),
        ({"start": "ramp", "axle": "fixed"}, "start='ramp'"),
        ({"tread": "winkler"}, "tread='winkler'"),
        ({"lcp": "pgs"}, "lcp='pgs'"),
    ):
        with pytest.raises(ValueError, match="a regular contact grid does not run") as e:
            simulate(s, Egg(), **kw, **extra)
        assert needle in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ValueError, match="no rim participation"):
        simulate(s, Egg(), **kw, axle="suspension")


def test_regular_grid_runs_the_rolling_start():
    """The rolling start steps the grid's own loop over the road upstream: its first row
    is the end of the run-in, not the static start on the road at t = 0."""
    s = _system()
    kw = dict(duration=5e-4, grid_mm=4.0, residual=_residual(s.grid.nc), dt=1e-4)
    st = simulate(s, Egg(), start="static", **kw)
    ro = simulate(s, Egg(), start="rolling", run_in=1e-3, **kw)
    assert ro.run_params.start == "rolling" and st.run_params.start == "static"
    assert (
        prepare_run(s, Egg(), start="rolling", run_in=1e-3, **kw).start_info["run_in_steps"] == 10
    )
    assert np.max(np.abs(ro.total_force - st.total_force)) > 1e-3 * st.total_force[0]
    assert np.all(np.isfinite(ro.total_force)) and ro.n_steps == st.n_steps == 5


@pytest.mark.parametrize(
    ("extra", "named"),
    [
        (["--engine", "table"], "--engine table runs on the FE contact nodes only"),
        (["--tread", "winkler"], "--tread winkler runs on the FE contact nodes only"),
        (["--start", "ramp", "--axle", "fixed"], "--start ramp runs on the FE contact nodes"),
        (["--precision", "single"], "--precision single runs on the FE contact nodes only"),
    ],
)
def test_cli_grid_mm_refuses_the_options_it_does_not_run(capsys, tmp_path, extra, named):
    """--grid-mm runs the one path: an option the regular grid does not run is refused in
    one line saying why, before any work (nothing written)."""
    from contactsim.cli import main

    out = tmp_path / "f.h5"
    rc = main(["simulate", "--grid-mm", "4", "--out", str(out), "--no-progress", *extra])
    err = capsys.readouterr().err
    assert rc == 2 and named in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()


def test_cli_grid_mm_on_a_single_line_tyre_is_one_clear_line(capsys, tmp_path):
    """The ring's contact nodes lie on one line: no 2D interpolation, so a one-line error
    naming the option (it was a Qhull traceback), and nothing written."""
    from contactsim.cli import main

    out = tmp_path / "f.h5"
    rc = main(["simulate", "--tyre", "builtin:ring-loaded", "--road", "flat", "--grid-mm", "4",
               "--duration", "0.001", "--out", str(out), "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "lie on one line" in lines[0] and "--grid nodes" in lines[0]
    assert not out.exists()


def test_frames_are_kept_saved_and_drawn(tmp_path):
    """A regular grid keeps node_frames evenly spaced frames of its forces (the first and
    the last among them) and every step's series; the file and the .rrd hold them."""
    import rerun as rr

    from _viz_fixtures import read_rrd
    from contactsim import SimulationResult

    s = _system()
    r = simulate(
        s, Egg(), duration=1.1e-3, dt=1e-4, grid_mm=4.0, residual=_residual(s.grid.nc),
        start="static", node_frames=4,
    )  # fmt: skip
    assert r.n_steps == 11 and not r.interrupted
    assert r.frame_index.tolist() == [0, 4, 7, 11]
    assert r.node_force.shape == (4, r.run_params.n_contact)
    np.testing.assert_allclose(r.node_force.sum(axis=1), r.total_force[r.frame_index])
    back = SimulationResult.load(r.save(tmp_path / "f.h5"))
    np.testing.assert_array_equal(back.frame_index, r.frame_index)
    np.testing.assert_array_equal(back.node_force, r.node_force)
    assert back.run_params == r.run_params and back.run_params.grid_mm == 4.0
    rr.set_strict_mode(True)
    stats = r.log_rerun(tmp_path / "f.rrd", frame_rate=None)
    d = read_rrd(tmp_path / "f.rrd")
    assert stats.n_frames == 4 and "/patch/points" in d
    np.testing.assert_array_equal(
        d["/patch/points"]["time"], np.rint(r.t[r.frame_index] * 1e9).astype(np.int64)
    )
    vals = np.array([row[1]["Scalars:scalars"][0] for row in d["/forces/total"]["rows"]])
    np.testing.assert_array_equal(vals, r.total_force)


def test_fine_kernels_match_their_numpy_twins():
    from contactsim.contact._fine_kernels import KERNELS, TWINS

    rng = np.random.default_rng(11)
    n = 257
    f = np.where(rng.uniform(size=n) < 0.4, 0.0, rng.uniform(size=n))
    g = rng.normal(size=n)
    d = rng.uniform(1.0, 2.0, n)
    z = rng.normal(size=n)
    t0 = rng.normal(size=n)
    r = rng.normal(size=n)
    assert KERNELS.natural(d, f, g) == TWINS.natural(d, f, g)
    a, b = np.empty(n), np.empty(n)
    KERNELS.masked(f, g, a)
    TWINS.masked(f, g, b)
    np.testing.assert_array_equal(a, b)
    for delta in (True, False):
        ta, tb = t0.copy(), t0.copy()
        Ga = KERNELS.search(f, z, g, ta, 0.7, delta)
        Gb = TWINS.search(f, z, g, tb, 0.7, delta)
        assert Ga == pytest.approx(Gb, rel=1e-12)
        np.testing.assert_allclose(ta, tb, rtol=1e-12, atol=0)
    np.testing.assert_allclose(KERNELS.dots(r, t0, g), TWINS.dots(r, t0, g), rtol=1e-12)
    for tau in (0.05, 3.0):  # 3.0 clips some forces
        fa, fb = f.copy(), f.copy()
        ca = KERNELS.step(fa, g, t0, tau)
        cb = TWINS.step(fb, g, t0, tau)
        assert ca == cb and ca[1] > 0
        # fastmath may fuse f - tau t into one rounding
        np.testing.assert_allclose(fa, fb, rtol=1e-14, atol=1e-15)
    assert KERNELS.step(f.copy(), g, t0, 3.0)[0] > 0


def test_pcg_lcp_with_the_twins_takes_the_same_path():
    from contactsim.contact._fine_kernels import TWINS

    s = _system()
    fg = fine_grid(s.grid, 4.0)
    lay = FFTLayer(*fg.shape, fg.spacing, fg.spacing, 5e6, 0.5, 4e-3)
    _, _, c1 = foh_coefficients(s.poles, 1e-4)
    op = FineOperator(fg, 2.0 * np.real((s.L * c1) @ s.R) + _residual(s.grid.nc), lay)
    q = 2e-4 * np.cos(fg.xy[:, 0] / 3e-3) * np.cos(fg.xy[:, 1] / 4e-3) - 5e-5
    a = pcg_lcp(op, q, tol=1e-12)
    b = pcg_lcp(op, q, tol=1e-12, _k=TWINS)
    assert a.iterations == b.iterations and a.outer == b.outer
    np.testing.assert_allclose(a.f, b.f, rtol=0, atol=1e-9 * np.max(a.f))


def test_regular_locate_is_the_brute_force_one():
    from scipy.spatial import Delaunay

    from contactsim.contact._fine_grid import _locate, _locate_regular

    s = _system()
    tri = Delaunay(s.grid.xy)
    lo, hi = s.grid.xy.min(axis=0), s.grid.xy.max(axis=0)
    # a rectangle reaching past the hull, with grid lines through the nodes' rows
    x = np.linspace(lo[0] - 3e-3, hi[0] + 3e-3, 53)
    y = np.linspace(lo[1] - 3e-3, hi[1] + 3e-3, 41)
    X, Y = np.meshgrid(x, y, indexing="ij")
    s1, b1 = _locate(tri, np.column_stack([X.ravel(), Y.ravel()]))
    s2, b2 = _locate_regular(tri, x, y)
    assert 0 < np.count_nonzero(s1 >= 0) < s1.size
    np.testing.assert_array_equal(s1, s2)
    np.testing.assert_array_equal(b1[s1 >= 0], b2[s2 >= 0])


def test_auto_dt_on_a_fine_grid_keeps_the_road_within_two_cells_and_2_mm():
    s = _system()  # 18 m/s
    kw = dict(duration=4e-4, start="static", residual=_residual(s.grid.nc))
    run = prepare_run(s, Egg(), grid_mm=0.5, **kw)  # two cells: 1 mm a step
    assert run.params.dt_s == pytest.approx(1e-3 / s.speed, rel=1e-12)
    run = prepare_run(s, Egg(), grid_mm=4.0, **kw)  # a coarse grid: the 1e-4 s cap (1.8 mm)
    assert run.params.dt_s == pytest.approx(1e-4, rel=1e-12)
    with pytest.raises(ValueError, match="allow_coarse_dt"):  # more than two cells
        prepare_run(s, Egg(), grid_mm=0.5, dt=1.05e-3 / s.speed, **kw)
    with pytest.raises(ValueError, match="allow_coarse_dt"):  # more than 2 mm
        prepare_run(s, Egg(), grid_mm=4.0, dt=2.1e-3 / s.speed, **kw)


def test_cli_grid_mm_names_its_phases(capsys, tmp_path):
    """The set-up prints each phase as it starts; the file keeps every step's series and
    the frames of the grid's forces."""
    import h5py

    from contactsim.cli import main

    out = tmp_path / "f.h5"
    rc = main(["simulate", "--grid-mm", "4", "--duration", "0.001", "--dt", "5e-5",
               "--start", "static", "--axle", "fixed", "--out", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 0, err
    for phase in ("eigen-solve", "4 mm grid over the patch", "tread layer on the",
                  "static contact on 1050 cells", "time-step check"):  # fmt: skip
        assert f"contactsim simulate: {phase}" in err
    with h5py.File(out, "r") as h:
        assert h["frame_index"][()].tolist() == list(range(21))
        assert h["total_force"].shape == (21,)
    assert out.with_suffix(".rrd").exists()


def test_a_grid_too_fine_for_the_memory_is_refused_before_allocating():
    s = _system()
    with pytest.raises(ValueError, match=r"GiB is free: use grid_mm >= "):
        fine_grid(s.grid, 1e-5)  # ~1e14 cells: refused from the cell count alone
    for bad in (0.0, -1.0, float("nan")):  # dt auto divides by grid_mm: checked first
        with pytest.raises(ValueError, match=r"spacing_mm \(grid_mm\) must be a finite number > 0"):
            prepare_run(s, Egg(), grid_mm=bad, duration=1e-4)


@pytest.mark.parametrize(
    "extra, needle",
    [(["--grid-mm", "0.001"], "use --grid-mm "), (["--grid-mm", "1", "--dt", "1e-4"], "use --dt ")],
)
def test_cli_grid_mm_hints_name_its_flags(capsys, tmp_path, extra, needle):
    """The fine grid's refusals (set-up memory, a step over one cell) end in one line that
    names the command's own flags, nothing written."""
    from contactsim.cli import main

    out = tmp_path / "f.h5"
    rc = main(["simulate", *extra, "--duration", "0.001", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and needle in lines[0], err
    assert "grid_mm" not in lines[0] and "allow_coarse_dt" not in lines[0]
    assert "Traceback" not in err and not out.exists()


def _near_case(near_window=(1.0, 2.5), **kw):
    """The synthetic 4 mm grid with a layer, its operator and a contact-like gap."""
    s = _system()
    fg = fine_grid(s.grid, 4.0)
    lay = FFTLayer(*fg.shape, fg.spacing, fg.spacing, 5e6, 0.5, 4e-3)
    _, _, c1 = foh_coefficients(s.poles, 1e-4)
    C_fe = 2.0 * np.real((s.L * c1) @ s.R) + _residual(s.grid.nc)
    op = FineOperator(fg, C_fe, lay, near_window=near_window, **kw)
    q = 2e-4 * np.cos(fg.xy[:, 0] / 3e-3) * np.cos(fg.xy[:, 1] / 4e-3) - 5e-5
    return fg, lay, op, q


def test_near_and_structure_kernels_match_their_numpy_twins():
    from contactsim.contact._fine_kernels import KERNELS, TWINS
    from contactsim.contact._fine_near import NearOperator, _near_apply_np, tail_matrix

    fg, lay, op, _ = _near_case()
    rng = np.random.default_rng(12)
    t = np.where(rng.uniform(size=fg.n) < 0.6, 0.0, rng.uniform(size=fg.n))
    T = tail_matrix(lay, op.W, fg.mask, 1.0, 2.5)
    for single, rtol in ((False, 1e-12), (True, 1e-6)):
        A = NearOperator(lay, op.W, fg.mask, op.C_fe, T, 1.0, 2.5, single=single)
        a, b = A(t), A(t, _fn=_near_apply_np)
        assert np.max(np.abs(a - b)) <= rtol * np.max(np.abs(b))
        sub = np.flatnonzero(rng.uniform(size=fg.n) < 0.5)  # a subset: the same rows
        full = A(np.where(np.isin(np.arange(fg.n), sub), t, 0.0))
        A.select(sub)
        np.testing.assert_allclose(A(t[sub]), full[sub], rtol=0, atol=rtol * np.max(np.abs(full)))
        A.select(None)
    MT = np.ascontiguousarray(op.C_fe.T)
    a, b = np.empty(fg.n), np.empty(fg.n)
    KERNELS.wmw(t, op._Wi, op._Wd, MT, np.zeros(MT.shape[0]), a)
    TWINS.wmw(t, op._Wi, op._Wd, MT, np.zeros(MT.shape[0]), b)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * np.max(np.abs(b)))
    ref = op.W @ (op.C_fe @ (op.W.T @ t))  # the sparse-dense-sparse product it replaces
    np.testing.assert_allclose(a, ref, rtol=0, atol=1e-13 * np.max(np.abs(ref)))


def test_near_operator_is_the_exact_one_without_a_tail_and_a_projection_with_one():
    """Self-consistency (1e-10): a window over the whole grid leaves no tail and gives
    ``C``; a short one gives ``K_near + W C_fe W^T + P K_tail P`` with ``P`` the projection
    onto the span of ``W``, formed densely here."""
    from contactsim.contact._fine_near import NearOperator, tail_matrix, window

    fg, lay, op, _ = _near_case()
    nx, ny = fg.shape
    C = op.dense()
    big = float(np.hypot(nx, ny)) + 1.0
    A = NearOperator(lay, op.W, fg.mask, op.C_fe, tail_matrix(lay, op.W, fg.mask, big, big),
                     big, big, single=False)  # fmt: skip
    Ad = np.column_stack([A(e) for e in np.eye(fg.n)])
    assert np.max(np.abs(Ad - C)) <= 1e-10 * np.max(np.abs(C))
    r1, r2 = 1.0, 2.5
    A = NearOperator(lay, op.W, fg.mask, op.C_fe, tail_matrix(lay, op.W, fg.mask, r1, r2),
                     r1, r2, single=False)  # fmt: skip
    Ad = np.column_stack([A(e) for e in np.eye(fg.n)])
    i, j = np.nonzero(fg.mask)
    r = np.hypot(i[:, None] - i[None, :], j[:, None] - j[None, :])
    K = lay.dense()[np.ix_(fg.mask.ravel(), fg.mask.ravel())]
    Kn = K * window(r, r1, r2)
    Wd = op.W.toarray()
    P = Wd @ np.linalg.pinv(Wd.T @ Wd) @ Wd.T
    want = Kn + Wd @ op.C_fe @ Wd.T + P @ (K - Kn) @ P
    assert np.max(np.abs(Ad - want)) <= 1e-10 * np.max(np.abs(want))
    # how far A is from C here (the defect correction's rate): stated, loosely bounded
    f = np.random.default_rng(3).uniform(0, 1, fg.n)
    assert np.max(np.abs(Ad @ f - C @ f)) <= 0.2 * np.max(np.abs(C @ f))


def test_pcg_lcp_by_defect_correction_matches_dense_and_falls_back():
    from contactsim.contact import _fine_lcp
    from contactsim.contact._fine_kernels import TWINS

    fg, lay, op, q = _near_case(near=True)
    d = solve_lcp(op.dense(), q, method="bpp", tol=1e-12)
    r = pcg_lcp(op, q, tol=1e-12)
    # passes of the defect correction, converged by themselves (the single-precision inner
    # passes refresh from the pass's start, so they resolve a tolerance far below 1e-7)
    assert 0 < r.iterations < 200 and r.outer > 1
    assert np.max(np.abs(r.f - d.f)) <= 1e-6 * np.max(d.f)
    assert r.residual <= 1e-12 * np.max(np.abs(q))
    b = pcg_lcp(op, q, tol=1e-12, _k=TWINS)
    assert b.outer == r.outer
    np.testing.assert_allclose(b.f, r.f, rtol=0, atol=1e-9 * np.max(r.f))
    # an inner operator that is no approximation at all: the exact path takes over
    bad = _near_case(near=True)[2]
    A = bad.near_operator()
    A.MT = -A.MT  # the structure's part negative: the inner CG stalls or cannot converge
    r2 = pcg_lcp(bad, q, tol=1e-12, max_outer=8)
    assert np.max(np.abs(r2.f - d.f)) <= 1e-6 * np.max(d.f)
    # "auto" leaves the small grids (here 650 cells) on the exact path
    assert _fine_lcp.NEAR_MIN_CELLS > fg.n and not _near_case()[2].use_near


def test_time_run_with_the_near_field_solver_matches_dense(monkeypatch):
    """The run of test_time_run_fine_matches_dense with the defect correction forced on
    (its grid is below NEAR_MIN_CELLS): the same forces as the dense solver."""
    from contactsim.contact import _fine_lcp

    monkeypatch.setattr(_fine_lcp, "NEAR_MIN_CELLS", 1)
    s = _system()
    kw = dict(duration=1e-3, dt=1e-4, grid_mm=4.0, residual=_residual(s.grid.nc),
              lcp_tol=1e-11, start="static", node_frames=11)  # fmt: skip
    a = simulate(s, Egg(), solver="pcg", **kw)
    b = simulate(s, Egg(), solver="dense", **kw)
    scale = np.max(b.node_force)
    assert np.max(np.abs(a.node_force - b.node_force)) <= 1e-6 * scale
    assert np.max(np.abs(a.total_force - b.total_force)) <= 1e-6 * np.max(b.total_force)


def test_near_sparse_product_and_projected_step_match_their_twins():
    from contactsim.contact._fine_near import (
        _near_apply_np,
        _near_apply_sparse,
        _step_e,
        _step_e_np,
    )

    fg, lay, op, _ = _near_case()
    A = op.near_operator()
    rng = np.random.default_rng(13)
    t = np.where(rng.uniform(size=fg.n) < 0.95, 0.0, rng.normal(size=fg.n))  # a few cells
    ci, cj, Wi, Wd = A._all
    args = (A._every, ci, cj, A.S, A.span, Wi, Wd, A.MT, A._tg, A._G, A._u, A._v)
    a, b = np.empty(fg.n), np.empty(fg.n)
    _near_apply_sparse(t, *args, a)
    _near_apply_np(t, *args, b)
    assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(b))  # single precision inside
    f = np.where(rng.uniform(size=fg.n) < 0.4, 0.0, rng.uniform(size=fg.n))
    g, t0 = rng.normal(size=fg.n), rng.normal(size=fg.n)
    t0[f == 0.0] = 0.0  # the search direction is zero out of contact
    for tau in (0.05, 3.0):
        fa, fb, ea, eb = f.copy(), f.copy(), np.empty(fg.n), np.empty(fg.n)
        assert _step_e(fa, g, t0, tau, ea) == _step_e_np(fb, g, t0, tau, eb)
        np.testing.assert_allclose(fa, fb, rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(ea, eb, rtol=1e-14, atol=1e-15)
        # the correction is what the projection added to the plain step
        np.testing.assert_allclose(fa - (f - tau * t0), ea, rtol=0, atol=1e-14)


def test_shift_columns_is_the_grid_shift_by_whole_cells_on_stacks():
    """The whole-cell gather the loop uses (dt auto, and shift_x for whole shifts) gives the
    values of the shift on the full grid rectangle exactly, on one field and on a stack of
    them (the viscoelastic layer's internal variables)."""
    s = _system()
    fg = fine_grid(s.grid, 1.0)
    rng = np.random.default_rng(3)
    v = rng.standard_normal((4, fg.n))
    nx = fg.shape[0]

    def on_grid(r, k):  # the reference: scatter to the rectangle, shift its rows, gather
        g, out = fg.to_grid(r), np.zeros(fg.shape)
        out[: max(nx - k, 0)] = g[k:]
        return out[fg.mask]

    for k in (0, 1, 2, 7, nx + 3):
        got = fg.shift_columns(v, k)
        want = np.stack([on_grid(r, k) for r in v])
        assert np.array_equal(fg.shift_x(v[1], float(k)), want[1])
        assert np.array_equal(got, want), k
        assert np.array_equal(fg.shift_columns(v[0], k), want[0])
    with pytest.raises(ValueError, match="k >= 0"):
        fg.column_source(-1)
