"""The converged configuration (issue 23): ``RunOptions.converged`` and the road's 2D map."""

from __future__ import annotations

import pytest

from contactsim.options import CONVERGED_GRID_MM, RunOptions, StepOptions, TreadOptions
from contactsim.roads import ROAD_MAPS, find_curated, map_of, road_from_spec


def test_converged_sets_grid_and_tread_and_keeps_the_rest():
    base = RunOptions(steps=StepOptions(duration_s=0.05), tread=TreadOptions(spread="high"))
    c = base.converged()
    assert c.grid.is_regular and c.grid.spacing_mm == CONVERGED_GRID_MM
    assert c.tread.model == "viscoelastic" and c.tread.spread == "high"
    assert c.steps == base.steps and c.axle == base.axle and c.start == base.start
    assert c.converged(0.5).grid.spacing_mm == 0.5
    # the record round-trips through its dict as any other options
    assert RunOptions.from_dict(c.to_dict()) == c


def test_every_map_is_curated_two_dimensional_and_wider_than_the_patch():
    # builtin:fe3d's static patch is 128 mm wide; the regular grid adds a 5 mm margin
    for line, name in ROAD_MAPS.items():
        assert find_curated(line) is not None and find_curated(name) is not None
        road = road_from_spec(name)
        assert road.is_2d, name
        y0, y1 = road.y_range
        assert y1 - y0 >= 0.128 + 2 * 5e-3, (name, y1 - y0)


@pytest.mark.parametrize(
    ("spec", "expected"),
    [("sma-0-11", "sma-0-11-map"), (" SMA-0-11 ", "sma-0-11-map"), ("sma-0-11-map", None),
     ("flat", None), ("dac-0-11", None)],
)  # fmt: skip
def test_map_of(spec, expected):
    assert map_of(spec) == expected


def _options(argv):
    from contactsim.cli import build_parser
    from contactsim.cli._simulate import run_options

    args = build_parser().parse_args(["simulate", *argv])
    return args, run_options(args)


def test_cli_default_is_the_converged_configuration():
    for argv in ([], ["--converged"], ["--grid", "converged"]):
        args, o = _options(argv)
        assert o.grid.is_regular and o.grid.spacing_mm == CONVERGED_GRID_MM
        assert o.tread.model == "viscoelastic" and args.road == "sma-0-11-map"
        assert o == RunOptions(steps=o.steps, tyre=o.tyre, checks=o.checks).converged()
    # --grid nodes: the FE nodes, the static-layer tread and the 1D profile
    args, o = _options(["--grid", "nodes"])
    assert not o.grid.is_regular and o.tread.model == "auto" and args.road == "sma-0-11"


def test_line_builtins_are_the_built_in_rings():
    """The CLI's default grid runs LINE_BUILTINS on their nodes without loading them: the
    list is exactly the built-in tyres whose contact nodes lie on one line."""
    from contactsim._models import builtin_loaders, resolve_model
    from contactsim.cli._simulate import LINE_BUILTINS
    from contactsim.contact import contact_nodes_span_area

    lines = {n for n in builtin_loaders() if not contact_nodes_span_area(resolve_model(n))}
    assert lines == set(LINE_BUILTINS)


def test_cli_default_runs_a_ring_file_on_its_nodes(tmp_path, capsys):
    """A tyre file whose contact nodes lie on one line, on the default grid: the FE nodes
    (a note and a summary line say so), and node-only options apply; with --grid-mm it is
    the one-line error of the regular grid."""
    from contactsim import SimulationResult
    from contactsim._models import resolve_model
    from contactsim.cli import main

    ring = tmp_path / "ring.h5"
    resolve_model("builtin:ring-loaded").save(ring)
    out = tmp_path / "r.h5"
    rc = main(["simulate", "--tyre", str(ring), "--road", "sine:amp=0.2mm,wl=30mm",
               "--duration", "0.002", "--engine", "direct", "--no-rrd",
               "--out", str(out)])  # fmt: skip
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "lie on one line" in cap.err and "FE contact nodes on one line" in cap.out
    r = SimulationResult.load(out)
    assert r.run_params.grid == "nodes" and r.run_params.engine == "direct"


def test_cli_converged_takes_given_options_as_given():
    args, o = _options(["--converged", "--grid-mm", "2", "--tread", "auto", "--road", "sma-0-11"])
    assert CONVERGED_GRID_MM != 2.0
    assert o.grid.spacing_mm == 2.0 and o.tread.model == "auto" and args.road == "sma-0-11"
    args, o = _options(["--converged", "--road", "dac-0-11"])
    assert args.road == "dac-0-11" and o.grid.is_regular
    # what the converged tread has no use for is still refused
    from contactsim.cli._errors import CLIError

    with pytest.raises(CLIError, match="--tread-modulus-mpa"):
        _options(["--converged", "--tread-modulus-mpa", "8"])


def test_variance_above_splits_two_tones_exactly():
    # 100 Hz and 5 kHz tones on whole periods: the share above 1 kHz is A2^2 / (A1^2 + A2^2)
    from types import SimpleNamespace

    import numpy as np

    from contactsim.cli._simulate import _variance_above

    t = np.arange(20000) * 5e-5
    F = 2750 + 30 * np.sin(2 * np.pi * 100 * t) + 40 * np.sin(2 * np.pi * 5000 * t)
    share = _variance_above(SimpleNamespace(t=t, total_force=F), 1000.0)
    assert share == pytest.approx(40**2 / (30**2 + 40**2), rel=1e-8)
    assert _variance_above(SimpleNamespace(t=t, total_force=F), 6000.0) < 1e-20


def test_converged_config_benchmark_tables_a_short_run(tmp_path):
    # benchmarks/converged_config.py on its cheapest run (the FE nodes, 3 ms): the JSON row
    # holds the summary's numbers and the band table lists every band the run resolves
    import importlib.util
    import json
    from pathlib import Path

    bench = Path(__file__).resolve().parents[1] / "benchmarks" / "converged_config.py"
    spec = importlib.util.spec_from_file_location("converged_config_bench", bench)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.main(["--out", str(tmp_path), "--runs", str(tmp_path), "--only", "nodes",
                     "--duration", "0.003"]) == 0  # fmt: skip
    rows = json.loads((tmp_path / "converged.json").read_text())
    from contactsim import SimulationResult

    s = SimulationResult.load(tmp_path / "nodes.h5").summary()
    assert rows["nodes"]["std_N"] == pytest.approx(s["std_force_N"], rel=1e-12)
    table = (tmp_path / "converged-tables.md").read_text()
    for c in rows["nodes"]["centre_hz"]:
        assert f"| {round(c)} |" in table
