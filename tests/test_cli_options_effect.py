"""Every CLI option takes effect or is refused (issue 27 item 2).

The parser of ``contactsim`` is walked (the same ``build_parser`` that ``main`` uses, its
subcommands and their actions found programmatically): every option of every command must
be in one of three tables, and each entry is checked.

(a) ``CHANGES``: the command run on tiny inputs without and with the option gives a
    different output (the written file's arrays, the JSON or the text printed; a refusal
    against a result counts, as for the guard flags ``--allow-*``). The slow commands
    (``build-tyre fe3d``, ``report``, ``sweep``) are checked at the level of what they
    hand to the engine: the FE build's parameters, the study's ``StudyConfig``, the
    sweep's report step (their runs take minutes).
(b) ``REFUSED``: a combination in which the option would do nothing is refused with one
    line on stderr that names it (docs/bad-input.md lists these cases).
(c) ``NOT_OUTPUT``: options that do not change the output by nature (help, progress,
    output formats and paths, where and how a job runs, the caches), each with its reason.

An option in none of them fails ``test_every_option_is_in_a_table``: a new option needs
its row here, with the check that it does something.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from contactsim.cli import build_parser, main

#: inputs built once per module (files of tiny tyres, roads, matrices, a recording)
INPUTS: dict[str, str] = {}


@pytest.fixture(scope="module", autouse=True)
def inputs(tmp_path_factory):
    from contactsim import resolve_model
    from contactsim.roads import Road, save_road

    d = tmp_path_factory.mktemp("options")
    resolve_model("builtin:ring-loaded").save(d / "ring-loaded.h5")
    INPUTS["ring"] = str(d / "ring-loaded.h5")
    resolve_model("builtin:ring").save(d / "ring.h5")
    INPUTS["unloaded"] = str(d / "ring.h5")
    # a profile in mm 5 mm above zero with spikes of 2 mm over one 0.5 mm sample (a slope
    # of 4: removed by the spike filter at alpha 3, kept at 6)
    x = np.arange(2001) * 0.5
    z = 5.0 + 0.3 * np.sin(2 * np.pi * x / 10.0) + 0.2 * np.sin(2 * np.pi * x / 37.0)
    z[::97] += 2.0
    np.savetxt(d / "road.csv", np.c_[x, z], delimiter=",", fmt="%.4f", header="x_mm,z_mm")
    INPUTS["csv"] = str(d / "road.csv")
    gap = (x > 300) & (x < 315)  # a 15 mm drop-out: over the default 10 mm
    (d / "gappy.csv").write_text(
        "".join(f"{a:.4f},{'' if g else f'{b:.4f}'}\n" for a, b, g in zip(x, z, gap, strict=True))
    )
    INPUTS["gappy"] = str(d / "gappy.csv")
    xs = np.arange(201) * 5e-4
    save_road(Road(2e-4 * np.sin(2 * np.pi * xs / 0.01), 5e-4, name="short"), d / "short.npz")
    INPUTS["npz"] = str(d / "short.npz")
    (d / "spectrum.csv").write_text(
        "wavelength_mm,level_db\n20,44\n16,45\n12.5,46\n10,46\n8,45\n6.3,43\n5,41\n"
    )
    INPUTS["spectrum"] = str(d / "spectrum.csv")
    _matrices(d)
    from _viz_fixtures import make_result
    from contactsim.viz import log_result

    log_result(make_result(nt=20), d / "run.rrd", blueprint=False)
    INPUTS["rrd"] = str(d / "run.rrd")
    (d / "sweep.toml").write_text(
        '[sweep]\ntyre = ["builtin:ring-loaded"]\nspeed_kmh = [40]\nroad = ["flat"]\n'
        "duration = 0.002\ndt = 1e-4\n"
    )
    INPUTS["sweep"] = str(d / "sweep.toml")
    return d


def _matrices(d: Path) -> None:
    """The importer tests' lattice (tests/test_importers.py) as MatrixMarket + CSV files,
    and its basis (for check-basis)."""
    import scipy.io

    from test_importers import lattice

    lat = lattice()
    scipy.io.mmwrite(d / "K.mtx", lat["K"], symmetry="symmetric")
    scipy.io.mmwrite(d / "M.mtx", lat["M"], symmetry="symmetric")
    np.savetxt(d / "dofs.csv", lat["dofs"], fmt="%d", delimiter=",", header="node,direction")
    np.savetxt(
        d / "nodes.csv",
        np.column_stack([lat["ids"], lat["xyz"]]),
        fmt=["%d", "%.16e", "%.16e", "%.16e"],
        delimiter=",",
        header="id,x,y,z (m)",
    )
    INPUTS["matrices"] = " ".join(str(d / f) for f in ("K.mtx", "M.mtx", "dofs.csv", "nodes.csv"))
    assert main(["import", "matrices", *INPUTS["matrices"].split(), "--n-modes", "8", "--units",
                 "m-kg-s", "--out", str(d / "lattice.h5")]) == 0  # fmt: skip
    INPUTS["basis"] = str(d / "lattice.h5")


# ----------------------------------------------------------------------------- running
@dataclass
class Ctx:
    """What a scenario runs with: a fresh folder and the captured output."""

    tmp: Path
    capsys: Any
    monkeypatch: Any

    def cli(self, *argv) -> tuple[int, str, str]:
        self.capsys.readouterr()
        rc = main([str(a) for a in argv])
        cap = self.capsys.readouterr()
        return rc, cap.out, cap.err


def refused(rc: int, err: str) -> tuple:
    """The answer of a refused command: its status and its error line."""
    lines = [ln for ln in err.splitlines() if ": error: " in ln]
    return ("refused", rc, lines[-1] if lines else err.strip()[-300:])


def _h5(path: Path, skip=("params", "run_params")) -> dict:
    """Every numeric dataset of an HDF5 file (not the parameters that record the options:
    an option must change what is computed, not only what is written down)."""
    import h5py

    out = {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and not any(name.startswith(s) for s in skip):
            if obj.dtype.kind in "fciub":
                out[name] = obj[()]

    with h5py.File(path, "r") as f:
        f.visititems(visit)
    return out


def _json(text: str, drop=()) -> Any:
    data = json.loads(text)

    def clean(v):
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items() if k not in drop}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    return clean(data)


def _same(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        nan = a.dtype.kind in "fc" and b.dtype.kind in "fc"
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=nan)
    return a == b


# ----------------------------------------------------------------------------- scenarios
#: timings, cache sources and paths: what differs between two identical runs
_VOLATILE = ("eigen_source", "cache_hits", "seconds", "runtime_s", "out", "plot")


def s_simulate(ctx: Ctx, extra: list[str]):
    out = ctx.tmp / "run.h5"
    rc, _, err = ctx.cli("simulate", "--tyre", INPUTS["ring"], "--road", "sine:amp=0.2mm,wl=30mm",
                         "--duration", "0.002", "--dt", "1e-4", "--no-rrd", "--no-progress",
                         "--out", out, *extra)  # fmt: skip
    return refused(rc, err) if rc else _h5(out)


def s_run_options(ctx: Ctx, extra: list[str]):
    """The RunOptions simulate hands to the engine (for what takes minutes to run: a
    regular grid, the viscoelastic tread on it, a dt past the stability limit)."""
    from contactsim.cli._simulate import run_options

    return run_options(build_parser().parse_args(["simulate", *extra])).to_dict()


def s_eigen(ctx: Ctx, extra: list[str]):
    rc, out, err = ctx.cli("eigen", INPUTS["unloaded"], "--speed-kmh", "0", "60", "--n", "5",
                           "--json", *extra)  # fmt: skip
    return refused(rc, err) if rc else _json(out, _VOLATILE)


def s_green(ctx: Ctx, extra: list[str]):
    out = ctx.tmp / "g.h5"
    rc, _, err = ctx.cli("green", INPUTS["unloaded"], "--duration", "0.002", "--out", out, *extra)
    if rc:
        return refused(rc, err)
    import h5py

    with h5py.File(out, "r") as f:
        return {k: f[k][()] for k in f}


def s_campbell(ctx: Ctx, extra: list[str]):
    rc, out, err = ctx.cli("campbell", INPUTS["unloaded"], "--speeds", "0,60", "--n", "5",
                           "--json", *extra)  # fmt: skip
    return refused(rc, err) if rc else _json(out, _VOLATILE)


def s_road_info(ctx: Ctx, extra: list[str], spec: str = "csv"):
    rc, out, err = ctx.cli("road", "info", INPUTS[spec], "--json", "--no-progress", *extra)
    return refused(rc, err) if rc else _json(out, _VOLATILE)


def s_road_info_gappy(ctx: Ctx, extra: list[str]):
    """``road info`` of a profile with a 15 mm drop-out."""
    return s_road_info(ctx, extra, "gappy")


def _road_file(path: Path) -> dict:
    with np.load(path) as z:
        return {k: z[k] for k in z.files if z[k].dtype.kind in "fciub"}


def s_road_make(ctx: Ctx, extra: list[str]):
    """``road make`` of whatever source ``extra`` gives (a SPEC, --spectrum, --library)."""
    import contactsim.roads

    calls = []

    def fake_library(folder, captif_folder=None):  # the library takes minutes
        calls.append((str(folder), captif_folder))
        return [{"file": "x.npz", "mpd_mm": 1.0, "length_m": 1.0}]

    ctx.monkeypatch.setattr(contactsim.roads, "build_library", fake_library)
    out = ctx.tmp / "r.npz"
    rc, _, err = ctx.cli("road", "make", *([] if "--library" in extra else ["--out", out]), *extra)
    if rc:
        return refused(rc, err)
    return {"library": calls} if calls else _road_file(out)


def s_import(ctx: Ctx, extra: list[str]):
    out = ctx.tmp / "b.h5"
    rc, _, err = ctx.cli("import", "matrices", *INPUTS["matrices"].split(), "--n-modes", "8",
                         "--units", "m-kg-s", "--out", out, *extra)  # fmt: skip
    if rc:
        return refused(rc, err)
    from contactsim.basis import ModalBasis

    b = ModalBasis.load(out)
    cn = b.contact_nodes
    return {"name": b.name, "nodes": b.nodes, "modes": b.modes, "f": b.frequencies_hz,
            "contact": None if cn is None else np.asarray(cn)}  # fmt: skip


def s_check_basis(ctx: Ctx, extra: list[str]):
    rc, out, err = ctx.cli("check-basis", INPUTS["basis"], "--json", *extra)
    if rc:
        return refused(rc, err)
    png = [a for a in extra if a.endswith(".png")]
    return Path(png[0]).read_bytes() if png else _json(out, _VOLATILE)


def s_view(ctx: Ctx, extra: list[str]):
    import contactsim.viz

    started = []
    ctx.monkeypatch.setattr(contactsim.viz, "display_available", lambda: False)
    ctx.monkeypatch.setattr(contactsim.viz, "run_viewer", lambda cmd: started.append(cmd) or 0)
    rc, out, err = ctx.cli("view", INPUTS["rrd"], *extra)
    return refused(rc, err) if rc else (out, started)


def s_build_tyre_fe3d(ctx: Ctx, extra: list[str]):
    """The FE build's parameters (the build takes minutes): what the handler passes to
    ``build_fe3d``."""
    from contactsim.cli._build_tyre import _check_args, fe3d_params

    args = build_parser().parse_args(["build-tyre", "fe3d", *extra])
    _check_args(args)
    return fe3d_params(args)


def s_build_tyre_ring(ctx: Ctx, extra: list[str]):
    """What the handler passes to the loaded ring's builder."""
    import contactsim.tyres.ring

    calls = []

    def fake(params, load, n_modes, return_info):
        calls.append((params, load, n_modes))
        raise SystemExit(0)  # the call is what is compared

    ctx.monkeypatch.setattr(contactsim.tyres.ring, "build_loaded_ring", fake)
    try:
        rc, _, err = ctx.cli("build-tyre", "ring", "--quiet", *extra)
    except SystemExit:
        return calls
    return refused(rc, err)


def s_report(ctx: Ctx, extra: list[str]):
    """The study's configuration (the study takes an hour): what the handler passes to
    ``run_paper_study``."""
    import dataclasses

    import contactsim.study

    calls = []

    def fake(out, cfg, progress=True):
        calls.append(cfg)
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "summary.md").write_text("# study\n")
        return {"files": [], "seconds": 0.0, "verdicts": [], "notes": []}

    ctx.monkeypatch.setattr(contactsim.study, "run_paper_study", fake)
    rc, _, err = ctx.cli("report", "--out", ctx.tmp / "study", *extra)
    return refused(rc, err) if rc else dataclasses.asdict(calls[0])


def s_sweep(ctx: Ctx, extra: list[str]):
    """The sweep's summary with ``run_sweep`` and the report stood in for (a Dask cluster
    takes seconds to start; tests/test_sweep_cli.py runs real sweeps)."""
    pytest.importorskip("distributed")
    pytest.importorskip("zarr")
    import contactsim.sweep
    from contactsim.cli import _sweep
    from contactsim.sweep import SweepStats

    class DS:
        sizes = {"case": 1}

    def fake_sweep(spec, out, stats, **kw):
        stats.append(SweepStats(cases=1, done=1, failed=0, skipped=0, computed=1, prepared=1,
                                wall_s=0.0))  # fmt: skip
        return DS()

    ctx.monkeypatch.setattr(contactsim.sweep, "run_sweep", fake_sweep)
    ctx.monkeypatch.setattr(_sweep, "_report", lambda ds, out: [Path(out).with_suffix(".md")])
    rc, out, err = ctx.cli("sweep", INPUTS["sweep"], "--out", ctx.tmp / "s.zarr", "--json", *extra)
    return refused(rc, err) if rc else _json(out, ("wall_s", "out"))


# ----------------------------------------------------------------------------- (a) changes
def P(name: str) -> str:
    """A file of this test's folder, filled in when the scenario runs (``@tmp/NAME``)."""
    return f"@tmp/{name}"


#: (command, option) -> (scenario, base arguments, the option's arguments): the command
#: run with base, and with base + the option, gives another output
CHANGES: dict[tuple[str, str], tuple] = {
    # -- simulate: the result file's arrays (loaded ring, 20 steps on a sine road)
    ("simulate", "--tyre"): (s_simulate, [], ["--tyre", "@unloaded"]),
    ("simulate", "--road"): (s_simulate, [], ["--road", "sine:amp=0.3mm,wl=30mm"]),
    ("simulate", "--speed-kmh"): (s_simulate, [], ["--speed-kmh", "60"]),
    ("simulate", "--duration"): (s_simulate, [], ["--duration", "0.003"]),
    ("simulate", "--dt"): (s_simulate, [], ["--dt", "5e-5"]),
    ("simulate", "--engine"): (s_simulate, [], ["--engine", "direct"]),
    ("simulate", "--precision"): (s_simulate, [], ["--precision", "single"]),
    ("simulate", "--history"): (s_simulate, ["--engine", "direct"], ["--history", "5"]),
    ("simulate", "--tread"): (s_simulate, [], ["--tread", "halfspace"]),
    ("simulate", "--tread-modulus-mpa"): (s_simulate, [], ["--tread-modulus-mpa", "10"]),
    ("simulate", "--tread-thickness-mm"): (s_simulate, [], ["--tread-thickness-mm", "4"]),
    ("simulate", "--load-n"): (s_simulate, [], ["--load-n", "3000"]),
    ("simulate", "--axle"): (s_simulate, [], ["--axle", "fixed"]),
    ("simulate", "--unsprung-mass-kg"): (s_simulate, [], ["--unsprung-mass-kg", "50"]),
    ("simulate", "--suspension-stiffness-n-m"): (
        s_simulate, [], ["--suspension-stiffness-n-m", "5e4"]),
    ("simulate", "--suspension-damping-n-s-m"): (
        s_simulate, [], ["--suspension-damping-n-s-m", "3e3"]),
    ("simulate", "--deflection-mm"): (
        s_simulate, ["--tyre", "@unloaded", "--axle", "fixed"], ["--deflection-mm", "10"]),
    # auto picks Gauss-Seidel on the diagonally dominant compliance of a softer tread
    ("simulate", "--lcp"): (s_simulate, ["--tread-modulus-mpa", "1"], ["--lcp", "bpp"]),
    ("simulate", "--residual"): (s_simulate, [], ["--residual", "off"]),
    ("simulate", "--start"): (s_simulate, [], ["--start", "static"]),
    ("simulate", "--run-in"): (s_simulate, [], ["--run-in", "0.001"]),
    ("simulate", "--steady-convective"): (s_simulate, [], ["--steady-convective"]),
    ("simulate", "--alpha"): (s_simulate, [], ["--alpha", "60"]),
    ("simulate", "--beta"): (s_simulate, [], ["--beta", "2e-4"]),
    ("simulate", "--rolling-radius"): (s_simulate, [], ["--rolling-radius", "0.31"]),
    ("simulate", "--damping-form"): (s_simulate, [], ["--damping-form", "relative"]),
    # the guards: refused without the flag, run with it
    ("simulate", "--allow-coarse-dt"): (s_simulate, ["--dt", "4e-4"], ["--allow-coarse-dt"]),
    ("simulate", "--allow-implausible"): (
        s_simulate, ["--load-n", "50"], ["--allow-implausible"]),
    # a regular grid and its viscoelastic tread take minutes to set up even on a tiny tyre
    # (tests/test_fine_grid.py, tests/test_viscoelastic.py run them), and a dt past the
    # stability limit needs a stiff tyre (tests/test_stability.py): the RunOptions
    ("simulate", "--grid-mm"): (s_run_options, [], ["--grid-mm", "2"]),
    ("simulate", "--tread-spread"): (
        s_run_options, ["--tread", "viscoelastic", "--grid-mm", "2"], ["--tread-spread", "high"]),
    ("simulate", "--allow-unstable-dt"): (s_run_options, [], ["--allow-unstable-dt"]),
    ("simulate", "--grid"): (s_run_options, [], ["--grid", "nodes"]),
    # -- eigen, green, campbell: their JSON or file (the unloaded ring)
    ("eigen", "--speed-kmh"): (s_eigen, [], ["--speed-kmh", "30"]),
    ("eigen", "--n"): (s_eigen, [], ["--n", "3"]),
    ("eigen", "--alpha"): (s_eigen, [], ["--alpha", "60"]),
    ("eigen", "--beta"): (s_eigen, [], ["--beta", "2e-4"]),
    ("eigen", "--rolling-radius"): (s_eigen, [], ["--rolling-radius", "0.31"]),
    ("eigen", "--damping-form"): (s_eigen, [], ["--damping-form", "relative"]),
    ("green", "--speed-kmh"): (s_green, [], ["--speed-kmh", "60"]),
    ("green", "--response"): (s_green, [], ["--response", "c:x"]),
    ("green", "--excitation"): (s_green, [], ["--excitation", "c:x"]),
    ("green", "--dt"): (s_green, [], ["--dt", "5e-5"]),
    ("green", "--duration"): (s_green, [], ["--duration", "0.003"]),
    ("green", "--alpha"): (s_green, [], ["--alpha", "60"]),
    ("green", "--beta"): (s_green, [], ["--beta", "2e-4"]),
    ("green", "--rolling-radius"): (s_green, [], ["--rolling-radius", "0.31"]),
    ("green", "--damping-form"): (s_green, [], ["--damping-form", "relative"]),
    ("campbell", "--speeds"): (s_campbell, [], ["--speeds", "0,30"]),
    ("campbell", "--n"): (s_campbell, [], ["--n", "3"]),
    ("campbell", "--alpha"): (s_campbell, [], ["--alpha", "60"]),
    ("campbell", "--beta"): (s_campbell, [], ["--beta", "2e-4"]),
    ("campbell", "--rolling-radius"): (s_campbell, [], ["--rolling-radius", "0.31"]),
    ("campbell", "--damping-form"): (s_campbell, [], ["--damping-form", "relative"]),
    # -- road info: the JSON of a measured-like profile (spikes, a 5 mm datum)
    ("road info", "--spike-alpha"): (s_road_info, [], ["--spike-alpha", "6"]),
    ("road info", "--mode"): (s_road_info, [], ["--mode", "continuous"]),
    ("road info", "--units"): (s_road_info, ["--max-height-mm", "1e6"], ["--units", "m"]),
    ("road info", "--datum"): (s_road_info, [], ["--datum", "keep"]),
    ("road info", "--max-height-mm"): (s_road_info, [], ["--max-height-mm", "0.1"]),
    ("road info", "--max-gap-mm"): (s_road_info_gappy, [], ["--max-gap-mm", "20"]),
    # -- road make: the written road's arrays
    ("road make", "--spectrum"): (s_road_make, ["--length-m", "0.2"], ["--spectrum", "@spectrum"]),
    ("road make", "--length-m"): (
        s_road_make, ["sine:amp=0.5mm,wl=10mm", "--length-m", "0.1"], ["--length-m", "0.2"]),
    ("road make", "--dx-mm"): (
        s_road_make, ["sine:amp=0.5mm,wl=10mm", "--length-m", "0.1"], ["--dx-mm", "1"]),
    ("road make", "--seed"): (
        s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2"], ["--seed", "3"]),
    ("road make", "--mpd-mm"): (
        s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2"], ["--mpd-mm", "0.5"]),
    ("road make", "--skew"): (
        s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2"], ["--skew", "-0.5"]),
    ("road make", "--width-mm"): (
        s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2"], ["--width-mm", "10"]),
    ("road make", "--dy-mm"): (
        s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2", "--width-mm", "10"],
        ["--dy-mm", "2"]),
    ("road make", "--lc-mm"): (
        s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2", "--width-mm", "10"],
        ["--lc-mm", "3"]),
    ("road make", "--repeat"): (s_road_make, ["@npz", "--length-m", "0.3"], ["--repeat"]),
    ("road make", "--mirror"): (s_road_make, ["@npz", "--length-m", "0.3"], ["--mirror"]),
    ("road make", "--library"): (s_road_make, [], ["--library", P("lib")]),
    ("road make", "--captif"): (s_road_make, ["--library", P("lib")], ["--captif", P("captif")]),
    ("road make", "--units"): (s_road_make, ["@csv"], ["--units", "um"]),
    ("road make", "--datum"): (s_road_make, ["@csv"], ["--datum", "keep"]),
    ("road make", "--max-height-mm"): (s_road_make, ["@csv"], ["--max-height-mm", "0.1"]),
    ("road make", "--max-gap-mm"): (s_road_make, ["@gappy"], ["--max-gap-mm", "20"]),
    # -- import (the lattice as matrices) and check-basis
    ("import", "--units"): (s_import, [], ["--units", "mm-t-s"]),
    ("import", "--axis"): (s_import, [], ["--axis", "x"]),
    ("import", "--centre"): (s_import, [], ["--centre", "0.01,0,0"]),
    ("import", "--down"): (s_import, [], ["--down", "x"]),
    ("import", "--n-modes"): (s_import, [], ["--n-modes", "6"]),
    ("import", "--contact-half-angle"): (s_import, [], ["--contact-half-angle", "40"]),
    ("import", "--rim-nodes"): (s_import, [], ["--rim-nodes", "216"]),  # a free node held
    ("import", "--name"): (s_import, [], ["--name", "lattice"]),
    ("check-basis", "--n-plot"): (s_check_basis, ["--plot", P("b.png")], ["--n-plot", "2"]),
    # -- view: --check lists the recording's entities instead of opening a viewer (here
    # there is no display: without it the command says so)
    ("view", "--check"): (s_view, [], ["--check"]),
    # -- build-tyre: the FE build's parameters; the ring builder's call
    ("build-tyre", "--load"): (s_build_tyre_fe3d, [], ["--load", "4350"]),
    ("build-tyre", "--pressure"): (s_build_tyre_fe3d, [], ["--pressure", "2.5e5"]),
    ("build-tyre", "--modes"): (s_build_tyre_fe3d, [], ["--modes", "100"]),
    ("build-tyre", "--max-freq"): (s_build_tyre_fe3d, ["--modes", "all"], ["--max-freq", "500"]),
    ("build-tyre", "--contact-spacing"): (s_build_tyre_fe3d, [], ["--contact-spacing", "1.2"]),
    ("build-tyre", "--spacing"): (s_build_tyre_fe3d, [], ["--spacing", "6"]),
    ("build-tyre", "--contact-half-angle"): (
        s_build_tyre_fe3d, [], ["--contact-half-angle", "10"]),
    ("build-tyre", "--meridian"): (s_build_tyre_fe3d, [], ["--meridian", "8", "4"]),
    ("build-tyre", "--load-steps"): (s_build_tyre_fe3d, [], ["--load-steps", "6"]),
    # -- report: the study's configuration
    ("report", "--unloaded"): (s_report, [], ["--unloaded", "builtin:ring"]),
    ("report", "--loaded"): (s_report, [], ["--loaded", "builtin:ring-loaded"]),
    ("report", "--heavy"): (s_report, [], ["--heavy", "builtin:ring-loaded"]),
    ("report", "--heavy-load"): (s_report, [], ["--heavy-load", "5000"]),
    ("report", "--quick"): (s_report, [], ["--quick"]),
    ("report", "--road"): (s_report, [], ["--road", "texture:preset=dac-0-11,length=40m"]),
    ("report", "--seeds"): (s_report, [], ["--seeds", "7", "8"]),
    ("report", "--load"): (s_report, [], ["--load", "3000"]),
    ("report", "--contact-speeds-kmh"): (s_report, [], ["--contact-speeds-kmh", "60"]),
    ("report", "--steady-speeds-kmh"): (s_report, [], ["--steady-speeds-kmh", "80"]),
    ("report", "--contact-duration"): (s_report, [], ["--contact-duration", "0.5"]),
    ("report", "--contact-dt"): (s_report, [], ["--contact-dt", "4e-5"]),
    # -- sweep: the report beside the store
    ("sweep", "--no-report"): (s_sweep, [], ["--no-report"]),
}  # fmt: skip

#: the ring builder's options, checked through its call too (besides fe3d's parameters)
RING_CHANGES = {
    "--load": ["--load", "2000"],
    "--pressure": ["--pressure", "2.5e5"],
    "--modes": ["--modes", "20"],
}

# ----------------------------------------------------------------------------- (b) refused
#: (command, option) -> list of (arguments, words of the one-line error): a combination
#: where the option would do nothing, refused (docs/bad-input.md, "Options that would do
#: nothing"); the option's own name is always among the words
REFUSED: dict[tuple[str, str], list[tuple[list[str], list[str]]]] = {
    ("simulate", "--rrd"): [(["simulate", "--no-rrd", "--rrd", P("x.rrd")], ["--no-rrd"])],
    ("simulate", "--history"): [(["simulate", "--grid", "nodes", "--history", "5"],
                                 ["--engine direct"])],
    ("simulate", "--precision"): [
        (["simulate", "--grid", "nodes", "--engine", "direct", "--precision", "single"],
         ["--engine recursive"])],
    ("simulate", "--unsprung-mass-kg"): [
        (["simulate", "--axle", "fixed", "--unsprung-mass-kg", "50"], ["--axle fixed"]),
        (["simulate", "--grid", "nodes", "--start", "ramp", "--unsprung-mass-kg", "50"],
         ["--start ramp"])],
    ("simulate", "--suspension-stiffness-n-m"): [
        (["simulate", "--axle", "fixed", "--suspension-stiffness-n-m", "5e4"], ["--axle fixed"])],
    ("simulate", "--suspension-damping-n-s-m"): [
        (["simulate", "--axle", "fixed", "--suspension-damping-n-s-m", "3e3"], ["--axle fixed"])],
    ("simulate", "--tread-modulus-mpa"): [
        (["simulate", "--grid", "nodes", "--tread", "none", "--tread-modulus-mpa", "10"],
         ["--tread none"]),
        (["simulate", "--tread", "viscoelastic", "--grid-mm", "2", "--tread-modulus-mpa", "10"],
         ["--tread-spread"])],
    ("simulate", "--tread-thickness-mm"): [
        (["simulate", "--grid", "nodes", "--tread", "halfspace", "--tread-thickness-mm", "4"],
         ["--tread halfspace"]),
        (["simulate", "--grid-mm", "2", "--tread-thickness-mm", "4"], ["regular grid"])],
    ("simulate", "--lcp"): [(["simulate", "--grid-mm", "2", "--lcp", "bpp"], ["regular grid"])],
    ("simulate", "--tread-spread"): [
        (["simulate", "--grid", "nodes", "--tread-spread", "high"], ["--tread viscoelastic"])],
    ("simulate", "--converged"): [
        (["simulate", "--grid", "nodes", "--converged"], ["--grid nodes"])],
    ("simulate", "--grid"): [
        (["simulate", "--grid", "nodes", "--grid-mm", "2"], ["--grid-mm"])],
    ("simulate", "--run-in"): [(["simulate", "--start", "static", "--run-in", "0.01"],
                                ["start='rolling' only"])],
    ("simulate", "--deflection-mm"): [
        (["simulate", "--tyre", "@ring", "--road", "flat", "--deflection-mm", "10",
          "--no-progress", "--out", P("r.h5")], ["loaded basis", "--load-n"])],
    ("road make", "--seed"): [(["road", "make", "sine:amp=0.5mm,wl=10mm", "--length-m", "0.1",
                                "--seed", "3", "--out", P("r.npz")], ["seed=", "--spectrum"])],
    ("road make", "--mpd-mm"): [(["road", "make", "texture:preset=sma-0-11,length=1m",
                                  "--mpd-mm", "1", "--out", P("r.npz")], ["mpd="])],
    ("road make", "--skew"): [(["road", "make", "@npz", "--skew", "1", "--out", P("r.npz")],
                               ["--spectrum FILE"])],
    ("road make", "--width-mm"): [(["road", "make", "@npz", "--width-mm", "10", "--out",
                                    P("r.npz")], ["width="])],
    ("road make", "--dy-mm"): [(["road", "make", "--spectrum", "@spectrum", "--dy-mm", "2",
                                 "--out", P("r.npz")], ["--width-mm"])],
    ("road make", "--lc-mm"): [(["road", "make", "--spectrum", "@spectrum", "--lc-mm", "2",
                                 "--out", P("r.npz")], ["--width-mm"])],
    ("road make", "--dx-mm"): [(["road", "make", "@npz", "--dx-mm", "1", "--out", P("r.npz")],
                                ["already sampled", "dx="])],
    ("road make", "--length-m"): [(["road", "make", "@npz", "--length-m", "1", "--out",
                                    P("r.npz")], ["--repeat or --mirror"])],
    ("road make", "--repeat"): [
        (["road", "make", "sine:amp=0.5mm,wl=10mm", "--length-m", "0.1", "--repeat", "--out",
          P("r.npz")], ["analytic"]),
        (["road", "make", "--spectrum", "@spectrum", "--repeat", "--out", P("r.npz")],
         ["--spectrum"])],
    ("road make", "--mirror"): [(["road", "make", "sine:amp=0.5mm,wl=10mm", "--length-m", "0.1",
                                  "--mirror", "--out", P("r.npz")], ["analytic"])],
    ("road make", "--out"): [(["road", "make", "--library", P("lib"), "--out", P("r.npz")],
                              ["--library DIR"])],
    ("road make", "--captif"): [(["road", "make", "flat", "--captif", P("c"), "--out",
                                  P("r.npz")], ["--library DIR"])],
    ("road make", "--units"): [(["road", "make", "sine:amp=0.5mm,wl=10mm", "--length-m", "0.1",
                                 "--units", "m", "--out", P("r.npz")], ["FILE:units=m"])],
    ("road make", "--datum"): [(["road", "make", "flat", "--length-m", "0.1", "--datum", "keep",
                                 "--out", P("r.npz")], ["read from a file"])],
    ("road make", "--max-gap-mm"): [(["road", "make", "@npz", "--max-gap-mm", "20", "--out",
                                      P("r.npz")], ["short.npz"])],
    ("road make", "--max-height-mm"): [(["road", "make", "@npz", "--max-height-mm", "20",
                                         "--out", P("r.npz")], ["short.npz"])],
    ("road info", "--spike-alpha"): [(["road", "info", "sine:amp=0.5mm,wl=10mm",
                                       "--spike-alpha", "6"], ["analytic", "road make"])],
    ("road info", "--mode"): [(["road", "info", "flat", "--mode", "continuous"], ["analytic"])],
    ("road info", "--max-gap-mm"): [(["road", "info", "@npz", "--max-gap-mm", "20"],
                                     ["short.npz"])],
    ("road info", "--units"): [(["road", "info", "flat", "--units", "m"], ["read from a file"])],
    ("view", "--port"): [(["view", "--port", "9091", "@rrd"], ["--web"])],
    ("view", "--web"): [(["view", "--check", "--web", "@rrd"], ["--check"])],
    ("view", "--bind"): [(["view", "--check", "--bind", "0.0.0.0", "@rrd"], ["--check"])],
    ("view", "--grpc-port"): [(["view", "--check", "--grpc-port", "9877", "@rrd"],
                               ["--check"])],
    ("check-basis", "--n-plot"): [(["check-basis", "@basis", "--n-plot", "2"], ["--plot FILE"])],
    ("build-tyre", "--max-freq"): [(["build-tyre", "fe3d", "--max-freq", "500"], ["--modes all"]),
                                   (["build-tyre", "ring", "--max-freq", "500"], ["fe3d"])],
    ("build-tyre", "--meridian"): [(["build-tyre", "ring", "--meridian", "8", "4"], ["fe3d"])],
    ("build-tyre", "--load-steps"): [(["build-tyre", "fe3d", "--load", "0", "--load-steps", "6"],
                                      ["--load 0"])],
    ("build-tyre", "--rebuild"): [(["build-tyre", "fe3d", "--no-cache", "--rebuild"],
                                   ["--no-cache"]),
                                  (["build-tyre", "ring", "--rebuild"], ["fe3d"])],
    ("build-tyre", "--no-cache"): [(["build-tyre", "ring", "--no-cache"], ["fe3d"])],
    ("report", "--unloaded"): [(["report", "--quick", "--unloaded", "builtin:ring"],
                                ["--quick"])],
    ("report", "--heavy-load"): [(["report", "--heavy", "builtin:ring", "--heavy-load", "5000"],
                                  ["--heavy"])],
    ("report", "--seeds"): [(["report", "--contact-speeds-kmh", "--seeds", "3"],
                             ["--contact-speeds-kmh"])],
    ("report", "--contact-dt"): [(["report", "--contact-speeds-kmh", "--steady-speeds-kmh",
                                   "--contact-dt", "4e-5"], ["--steady-speeds-kmh"])],
    ("sweep", "--threads"): [(["sweep", "@sweep", "--out", P("s.zarr"), "--scheduler",
                               "tcp://127.0.0.1:1", "--threads"], ["--scheduler"])],
    ("import", "--loaded"): [(["import", "matrices", "@matrices", "--loaded", "--out",
                               P("b.h5")], ["calculix"])],
    ("import", "--sectors"): [(["import", "matrices", "@matrices", "--sectors", "4", "--out",
                                P("b.h5")], ["calculix"])],
    ("import", "--rim-nset"): [(["import", "matrices", "@matrices", "--rim-nset", "RIM",
                                 "--out", P("b.h5")], ["abaqus"])],
    ("import", "--ndof-per-node"): [(["import", "matrices", "@matrices", "--ndof-per-node", "3",
                                      "--out", P("b.h5")], ["abaqus"])],
    ("import", "--matrix-names"): [(["import", "matrices", "@matrices", "--matrix-names",
                                     "K,M", "--out", P("b.h5")], ["nastran"])],
    ("import", "--dofs"): [(["import", "matrices", "@matrices", "--dofs", "@csv", "--out",
                             P("b.h5")], ["nastran"])],
    ("import", "--mass-dmig"): [(["import", "matrices", "@matrices", "--mass-dmig", "@csv",
                                  "--out", P("b.h5")], ["nastran"])],
    ("import", "--mass-normalised"): [(["import", "matrices", "@matrices", "--mass-normalised",
                                        "--out", P("b.h5")], ["nastran"])],
    ("import", "--n-modes"): [(["import", "calculix", "@csv", "--n-modes", "6", "--out",
                                P("b.h5")], ["hold their modes"])],
}  # fmt: skip

# ----------------------------------------------------------------------------- (c) by nature
_HELP = "prints the help and exits"
_PROGRESS = "a progress bar or phase lines on stderr only"
_JSON = "the same results as one JSON object on stdout instead of text"
_OUT = "where the output is written (tests/test_bad_input.py checks every output path)"
_FIGURE = "also writes a figure file; the printed results and data files are unchanged"
_CACHE = "reads or writes a cache of results that are the same computed or read back"

#: (command, option) -> why the option does not change the output
NOT_OUTPUT: dict[tuple[str, str], str] = {
    ("", "--help"): _HELP,
    ("", "--version"): "prints the version and exits",
    ("simulate", "--out"): _OUT,
    ("simulate", "--rrd"): _OUT + " (with --no-rrd it is refused, REFUSED)",
    ("simulate", "--no-rrd"): "leaves the .rrd recording out; the result file is unchanged",
    ("simulate", "--spawn"): "opens a Rerun viewer on the recording (needs a display)",
    ("simulate", "--plot"): _FIGURE,
    ("simulate", "--json"): _JSON,
    ("simulate", "--no-progress"): _PROGRESS,
    ("simulate", "--no-cache"): _CACHE + " (the eigen cache)",
    ("eigen", "--no-cache"): _CACHE + " (the eigen cache)",
    ("eigen", "--json"): _JSON,
    ("green", "--out"): _OUT,
    ("green", "--plot"): _FIGURE,
    ("green", "--json"): _JSON,
    ("campbell", "--plot"): _FIGURE,
    ("campbell", "--no-cache"): _CACHE + " (the eigen cache)",
    ("campbell", "--json"): _JSON,
    ("road info", "--json"): _JSON,
    ("road info", "--plot"): _FIGURE,
    ("road info", "--no-progress"): _PROGRESS,
    ("road make", "--out"): _OUT + " (with --library it is refused, REFUSED)",
    ("road make", "--json"): "prints the written road's info; the file is unchanged",
    ("road list", "--json"): _JSON,
    ("build-tyre", "--out"): _OUT,
    ("build-tyre", "--model-out"): _OUT,
    ("build-tyre", "--json"): _JSON,
    ("build-tyre", "--no-cache"): _CACHE + " (the FE tyre cache; with ring, refused)",
    ("build-tyre", "--rebuild"): _CACHE + " (the FE tyre cache; with ring, refused)",
    ("build-tyre", "--quiet"): _PROGRESS,
    ("view", "--web"): "serves the viewer in a browser instead of a window: the same "
    "recording (tests/test_cli_view.py checks the viewer command)",
    ("view", "--bind"): "the address the viewer listens on (tests/test_cli_view.py)",
    ("view", "--port"): "the web viewer's HTTP port, with --web (without it, refused)",
    ("view", "--grpc-port"): "the port the viewer streams the recording from",
    ("report", "--out"): _OUT,
    ("report", "--force"): "lets --out be inside contactsim's own folders (a guard of the "
    "output path, tests/test_bad_input.py)",
    ("report", "--cache-dir"): _CACHE + " (the study's contact runs)",
    ("report", "--json"): _JSON,
    ("sweep", "--out"): _OUT,
    ("sweep", "--scheduler"): "where the cases run (a running Dask scheduler): the same results",
    ("sweep", "--workers"): "how many local workers run the cases: the same results",
    ("sweep", "--threads"): "local workers as threads instead of processes: the same results",
    ("sweep", "--json"): _JSON,
    ("sweep", "--no-progress"): _PROGRESS,
    ("import", "--out"): _OUT,
    ("import", "--json"): _JSON,
    ("export", "--csv"): _OUT + " (the CSV tables; tests/test_cli_export.py checks them)",
    ("export", "--uff58"): _OUT + " (the UFF58 file; tests/test_cli_export.py checks it)",
    ("plot", "--out"): _OUT + " (the figure's format follows its suffix)",
    ("check-basis", "--plot"): _FIGURE,
    ("check-basis", "--json"): _JSON,
}


# ----------------------------------------------------------------------------- the walk
def walk(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(command, option) of every option of every (sub)command; ``command`` is ``""`` for
    the top level, ``"road make"`` for a nested one; ``option`` its first long name."""
    seen = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                if id(sub) in seen:  # an alias of a command already walked
                    continue
                seen.add(id(sub))
                yield from walk(sub, (*path, name))
        elif action.option_strings:
            longs = [s for s in action.option_strings if s.startswith("--")]
            yield " ".join(path), (longs or action.option_strings)[0]


def _options() -> list[tuple[str, str]]:
    return list(walk(build_parser()))


def test_every_option_is_in_a_table():
    """The walk: each option of each command changes the output (CHANGES), is refused in
    a combination where it would do nothing (REFUSED) or does not change the output by
    nature (NOT_OUTPUT); the tables name no option the parser does not have."""
    found = _options()
    commands = {c for c, _ in found}
    for cmd, opt in found:
        if opt == "--help":
            continue  # every parser's -h: the NOT_OUTPUT row of the top level says why
        assert (cmd, opt) in CHANGES or (cmd, opt) in REFUSED or (cmd, opt) in NOT_OUTPUT, (
            f"`contactsim {cmd} {opt}` is in no table of tests/test_cli_options_effect.py: "
            "add a check that it changes the output (CHANGES) or is refused where it does "
            "nothing (REFUSED), or say why it cannot change the output (NOT_OUTPUT)"
        )
    names = set(found)
    for table in (CHANGES, REFUSED, NOT_OUTPUT):
        stale = [k for k in table if k not in names]
        assert not stale, f"the table names options the parser does not have: {stale}"
    assert {"simulate", "road make", "build-tyre", "report", "sweep"} <= commands
    assert all(reason.strip() for reason in NOT_OUTPUT.values())


def _fill(args: list[str], tmp: Path) -> list[str]:
    """``@NAME`` -> the module's input NAME (several words for ``@matrices``), ``@tmp/X`` ->
    a file of the case's folder."""
    out = []
    for a in args:
        if a.startswith("@tmp/"):
            out.append(str(tmp / a[5:]))
        elif a.startswith("@"):
            out.extend(INPUTS[a[1:]].split())
        else:
            out.append(a)
    return out


@pytest.mark.usefixtures("contact_kernels")
@pytest.mark.parametrize("key", list(CHANGES), ids=[" ".join(k).strip() for k in CHANGES])
def test_option_changes_the_output(key, tmp_path, capsys, monkeypatch):
    """The command without and with the option, in the same folder (so that no path in
    the output differs but the option's effect)."""
    import shutil

    scenario, base, extra = CHANGES[key]
    work = tmp_path / "work"
    outputs = []
    for args in (base, [*base, *extra]):
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        outputs.append(scenario(Ctx(work, capsys, monkeypatch), _fill(args, work)))
    assert not _same(*outputs), f"{key}: the same output with {extra} as without"


@pytest.mark.parametrize("key", list(RING_CHANGES))
def test_ring_builder_options_change_its_call(key, tmp_path, capsys, monkeypatch):
    ctx = Ctx(tmp_path, capsys, monkeypatch)
    assert not _same(s_build_tyre_ring(ctx, []), s_build_tyre_ring(ctx, RING_CHANGES[key]))


_REFUSALS = [(k, i) for k, cases in REFUSED.items() for i in range(len(cases))]


@pytest.mark.usefixtures("contact_kernels")
@pytest.mark.parametrize("key,i", _REFUSALS, ids=[f"{' '.join(k)}-{i}" for k, i in _REFUSALS])
def test_option_is_refused_where_it_does_nothing(key, i, tmp_path, capsys, monkeypatch):
    argv, words = REFUSED[key][i]
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    rc = main(_fill(argv, tmp_path))
    err = [ln for ln in capsys.readouterr().err.splitlines() if ": warning: " not in ln]
    assert rc == 2 and len(err) == 1, err
    assert ": error: " in err[0] and "Traceback" not in err[0], err
    for w in (key[1], *words):
        assert w in err[0], (w, err[0])
    assert not [p for p in tmp_path.iterdir() if p.is_file()], "refused before writing"


def test_options_resolved_by_the_set_up_are_refused(capsys):
    """The mixes known once the set-up has resolved the tyre: suspension options on a
    tyre without rim participation (a fixed axle), --tread-modulus-mpa when --tread auto
    adds no layer (an FE tyre that meshes its tread), --residual off on a tyre that
    carries none."""
    from types import SimpleNamespace

    from contactsim.cli import _simulate
    from contactsim.cli._errors import CLIError
    from contactsim.options import AxleOptions, RunOptions, TreadOptions

    def run(axle="suspension", tread="winkler", residual=0.0):
        options = RunOptions(axle=AxleOptions(model=axle), tread=TreadOptions(model=tread))
        return SimpleNamespace(
            params=SimpleNamespace(options=options), system=SimpleNamespace(residual=residual)
        )

    parse = build_parser().parse_args
    for argv, fake, words in (
        (["simulate", "--unsprung-mass-kg", "50"], run(axle="fixed"), ["rim participation"]),
        (["simulate", "--tread-modulus-mpa", "9"], run(tread="none"), ["--tread winkler"]),
        (["simulate", "--residual", "off"], run(residual=None), ["no residual flexibility"]),
    ):
        with pytest.raises(CLIError) as exc:
            _simulate._refuse_unused_resolved(parse(argv), fake)
        assert argv[1] in str(exc.value) and all(w in str(exc.value) for w in words)
        _simulate._refuse_unused_resolved(parse(argv[:1]), fake)  # not given: runs
        _simulate._refuse_unused_resolved(parse(argv), run())  # used: runs


#: a base of each scenario that runs, run twice: the comparison sees no difference that
#: the option did not make (no timing, cache source or path in what is compared)
_BASES = [
    (s_simulate, []),
    (s_run_options, []),
    (s_eigen, []),
    (s_green, []),
    (s_campbell, []),
    (s_road_info, []),
    (s_road_info_gappy, ["--max-gap-mm", "20"]),
    (s_road_make, ["sine:amp=0.5mm,wl=10mm", "--length-m", "0.1"]),
    (s_road_make, ["--spectrum", "@spectrum", "--length-m", "0.2"]),
    (s_road_make, ["@csv"]),
    (s_road_make, ["--library", P("lib")]),
    (s_import, []),
    (s_check_basis, ["--plot", P("b.png")]),
    (s_view, ["--check"]),
    (s_build_tyre_fe3d, []),
    (s_report, []),
    (s_sweep, []),
]


def test_every_scenario_has_a_base_run_twice():
    assert {s for s, _, _ in CHANGES.values()} <= {s for s, _ in _BASES}


@pytest.mark.usefixtures("contact_kernels")
@pytest.mark.parametrize(
    "scenario,base", _BASES, ids=[f"{s.__name__}-{i}" for i, (s, _) in enumerate(_BASES)]
)
def test_a_scenario_run_twice_gives_the_same_output(scenario, base, tmp_path, capsys, monkeypatch):
    import shutil

    work = tmp_path / "work"
    outputs = []
    for _ in range(2):
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir()
        outputs.append(scenario(Ctx(work, capsys, monkeypatch), _fill(base, work)))
    assert _same(*outputs)
    assert not (isinstance(outputs[0], tuple) and outputs[0][:1] == ("refused",)), outputs[0]


def test_given_tells_an_option_given_from_its_default():
    """``given`` sees the options on the command line (abbreviated, ``--opt=value``, the
    default's value given), in nested subcommands, never a default."""
    from contactsim.cli._options import given

    parse = build_parser().parse_args
    args = parse(["road", "make", "flat", "--see", "0", "--dx-mm=0.5", "--out", "r.npz"])
    assert given(args, "seed", "dx_mm", "out", "length_m", "spec") == ["seed", "dx_mm", "out"]
    assert given(parse(["simulate"]), "out", "dt", "road") == []
    assert given(argparse.Namespace(seed=3), "seed") == []  # not parsed by the CLI


def test_road_reader_options_are_those_of_the_readers():
    """The table of ``road``'s reader options per file kind is the readers' own."""
    from contactsim.cli._road import _READER, _READER_TAKES
    from contactsim.roads._read_registry import READERS

    for kind, fmt in READERS.items():
        takes = tuple(k for k in _READER.values() if k in fmt.options)
        assert _READER_TAKES.get(kind, tuple(_READER.values())) == takes, kind
