"""The default time step dt="auto" = min(1e-4 s, 1.1 mm / V) (docs/convergence)."""

from __future__ import annotations

import argparse

import pytest

from contactsim.cli._options import number
from contactsim.contact import auto_dt, prepare_run, resolve_dt
from contactsim.contact._timestep import AUTO_DT_MAX, AUTO_ROAD_STEP


def test_auto_dt_caps_the_road_step_and_the_time_step():
    v80 = 80 / 3.6
    assert auto_dt(v80) == pytest.approx(AUTO_ROAD_STEP / v80, rel=1e-15)
    assert v80 * auto_dt(v80) == pytest.approx(1.1e-3, rel=1e-12)
    assert auto_dt(20 / 3.6) == AUTO_DT_MAX == 1e-4  # 0.56 mm per step: the cap
    assert auto_dt(0.0) == AUTO_DT_MAX
    assert auto_dt(AUTO_ROAD_STEP / AUTO_DT_MAX) == AUTO_DT_MAX  # the two meet
    with pytest.raises(ValueError, match="speed"):
        auto_dt(-1.0)
    assert resolve_dt(2e-5, v80) == 2e-5
    assert resolve_dt("auto", v80) == auto_dt(v80)
    with pytest.raises(ValueError, match="'auto'"):
        resolve_dt("fast", v80)


def test_prepare_run_resolves_auto_from_the_speed_and_records_it():
    run = prepare_run("builtin:ring", "flat", speed_kmh=80.0, duration=0.002, load=2500.0)
    assert run.params.dt_s == pytest.approx(1.1e-3 / (80 / 3.6), rel=1e-12)
    assert run.n_steps == round(0.002 / run.params.dt_s)
    slow = prepare_run("builtin:ring", "flat", speed_kmh=20.0, duration=0.002, load=2500.0)
    assert slow.params.dt_s == 1e-4
    with pytest.raises(ValueError, match="'auto'"):
        prepare_run("builtin:ring", "flat", speed_kmh=20.0, duration=0.002, dt="fine")


def test_cli_number_accepts_auto_only_where_asked():
    assert number("s", low=0, auto=True)("auto") == "auto"
    assert number("s", low=0, auto=True)("5e-5") == 5e-5
    with pytest.raises(argparse.ArgumentTypeError, match="or auto"):
        number("s", low=0, auto=True)("fast")
    with pytest.raises(argparse.ArgumentTypeError):
        number("s", low=0)("auto")


def test_grid_auto_dt_two_cells_and_two_mm_a_step_whole_cells():
    from contactsim.contact import grid_auto_dt

    V = 80 / 3.6
    # 1 mm at 80 km/h: two cells (2 mm) a step, 9e-5 s
    assert grid_auto_dt(V, 1e-3) == pytest.approx(2e-3 / V, rel=1e-12)
    # 0.5 mm: two cells (1 mm)
    assert grid_auto_dt(V, 0.5e-3) == pytest.approx(1e-3 / V, rel=1e-12)
    # 2 mm: 2 mm a step caps it to one cell
    assert grid_auto_dt(V, 2e-3) == pytest.approx(2e-3 / V, rel=1e-12)
    # 1.5 mm: 2 mm / V is 1.33 cells; whole cells round it down to one, without to 2 mm
    assert grid_auto_dt(V, 1.5e-3) == pytest.approx(1.5e-3 / V, rel=1e-12)
    assert grid_auto_dt(V, 1.5e-3, whole_cells=False) == pytest.approx(2e-3 / V, rel=1e-12)
    # slow: the 1e-4 s cap, then a whole fraction of a cell (3 km/h on 0.5 mm: 0.083 cells
    # -> 1/12 of a cell)
    v = 3 / 3.6
    dt = grid_auto_dt(v, 0.5e-3)
    assert dt <= 1e-4 and (0.5e-3 / (v * dt)) == pytest.approx(round(0.5e-3 / (v * dt)))
    assert grid_auto_dt(0.0, 1e-3) == 1e-4
    with pytest.raises(ValueError, match="grid spacing"):
        grid_auto_dt(V, 0.0)
