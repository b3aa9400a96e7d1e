"""Bad command-line values end in one line naming the option and the fix (exit 2), and
every fix hint a command prints names options that command has.

In-process through ``contactsim.cli.main`` (no subprocess start-up); each case is refused
before any model is loaded except where the message comes from the library (then on the
cheap ring tyre).
"""

import re

import numpy as np
import pytest

from contactsim.cli import main
from contactsim.cli._hints import cli_message, command_flags
from contactsim.cli._main import build_parser

RING = "builtin:ring-loaded"


def _run(capsys, *argv):
    try:
        rc = main(list(argv))
    except SystemExit as exc:  # argparse
        rc = exc.code
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def named_flags(text: str) -> set[str]:
    """The --flags a message names outside quoted command lines of another command."""
    text = re.sub(r"'contactsim [^']*'", "", text)
    return set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", text))


def assert_one_line_error(rc, err, argv, *needles):
    # set-up phase lines ("contactsim eigen: loading tyre ... ...") are progress, not errors
    lines = [ln for ln in err.strip().splitlines() if not ln.rstrip().endswith(" ...")]
    assert rc == 2, err
    assert len(lines) == 1 and ": error: " in lines[0], err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    flags = command_flags(build_parser(), list(argv))
    assert named_flags(lines[0]) <= flags, (named_flags(lines[0]) - flags, lines[0])
    return lines[0]


@pytest.mark.parametrize("command", ["eigen", "green", "campbell"])
@pytest.mark.parametrize("value", ["0", "-0.3", "nan", "inf", "abc"])
def test_rolling_radius_refused_by_every_command(capsys, tmp_path, command, value):
    argv = [command, RING, "--rolling-radius", value]
    if command == "green":
        argv += ["--out", str(tmp_path / "g.h5")]
    rc, out, err = _run(capsys, *argv)
    assert_one_line_error(rc, err, argv, "--rolling-radius", "> 0 (m)", "e.g. 0.3")
    assert out == ""


@pytest.mark.parametrize("value", ["0", "-0.3", "nan"])
def test_simulate_rolling_radius_refused(capsys, tmp_path, value):
    argv = ["simulate", "--tyre", RING, "--rolling-radius", value, "--out", str(tmp_path / "r.h5")]
    rc, out, err = _run(capsys, *argv)
    assert_one_line_error(rc, err, argv, "--rolling-radius")
    assert not list(tmp_path.iterdir())


def test_rolling_radius_is_used_when_given(capsys):
    """A valid radius changes the spin (0 used to be silently the model's radius)."""
    rows = []
    for r in ("0.25", "0.5"):
        rc, out, _ = _run(capsys, "eigen", RING, "--speed-kmh", "100", "--rolling-radius", r,
                          "--json")  # fmt: skip
        assert rc == 0
        import json

        rows.append(json.loads(out))
    assert rows[0]["rolling_radius_m"] == 0.25
    spin = [r["speeds"][0]["spin_rad_s"] for r in rows]
    assert spin[0] == pytest.approx(2 * spin[1], rel=1e-12)


@pytest.mark.parametrize(
    "option, value, needle",
    [
        ("--dt", "-1e-4", "> 0 (s)"),
        ("--dt", "0", "> 0 (s)"),
        ("--dt", "1e-4s", "got '1e-4s'"),
        ("--duration", "-1", "> 0 (s)"),
        ("--duration", "nan", "> 0 (s)"),
        ("--speed-kmh", "-80", ">= 0 (km/h)"),
        ("--speed-kmh", "eighty", "km/h"),
        ("--tread-thickness-mm", "0", "> 0 (mm)"),
        ("--tread-thickness-mm", "-8", "> 0 (mm)"),
        ("--tread-modulus-mpa", "0", "> 0 (MPa)"),
        ("--tread-modulus-mpa", "-inf", "> 0 (MPa)"),
        ("--load-n", "-2750", "> 0 (N)"),
        ("--deflection-mm", "0", "> 0 (mm)"),
        ("--history", "0", "whole number > 0"),
        ("--history", "1.5", "whole number"),
        ("--alpha", "-1", ">= 0 (1/s)"),
        ("--beta", "-1e-4", ">= 0 (s)"),
    ],
)
def test_simulate_bad_numbers(capsys, tmp_path, option, value, needle):
    argv = ["simulate", "--tyre", RING, "--road", "flat", option, value,
            "--out", str(tmp_path / "r.h5")]  # fmt: skip
    rc, out, err = _run(capsys, *argv)
    line = assert_one_line_error(rc, err, argv, f"argument {option}", needle, "e.g.")
    assert "simulate --help" in line
    assert out == "" and not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    "text, needle",
    [
        ("abc", "START:STOP:STEP"),
        ("0:100", "START:STOP:STEP"),
        ("0:100:0", "STEP > 0"),
        ("100:0:10", "STOP >= START"),
        ("0,nan", "finite"),
        ("0:1e9:1e-3", "larger STEP"),
    ],
)
def test_campbell_bad_speeds(capsys, text, needle):
    argv = ["campbell", RING, "--speeds", text]
    rc, _, err = _run(capsys, *argv)
    assert_one_line_error(rc, err, argv, "--speeds", needle)


def test_campbell_speed_forms(capsys):
    import json

    rc, out, _ = _run(capsys, "campbell", RING, "--speeds", "0:20:10", "--json", "--n", "3")
    assert rc == 0 and json.loads(out)["speeds_kmh"] == [0.0, 10.0, 20.0]
    rc, out, _ = _run(capsys, "campbell", RING, "--speeds", "-20,5", "--json", "--n", "3")
    assert rc == 0 and json.loads(out)["speeds_kmh"] == [-20.0, 5.0], "negative speeds parse"


def test_unknown_option_points_at_the_subcommand(capsys):
    argv = ["simulate", "--max-gap-mm", "5"]
    rc, _, err = _run(capsys, *argv)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1, err  # it echoes the user's option: no flag check
    assert lines[0] == (
        "contactsim simulate: error: unrecognized arguments: --max-gap-mm 5 "
        "(see contactsim simulate --help)"
    )


def test_coarse_dt_hint_names_the_flags(capsys, tmp_path):
    argv = ["simulate", "--tyre", RING, "--road", "flat", "--dt", "1e-3", "--duration", "0.01",
            "--no-rrd", "--no-progress", "--out", str(tmp_path / "r.h5")]  # fmt: skip
    rc, _, err = _run(capsys, *argv)
    line = assert_one_line_error(rc, err, argv, "--allow-coarse-dt", "use --dt ")
    assert "allow_coarse_dt" not in line


def test_unstable_pole_hint_names_flags(capsys):
    for argv in (
        ["eigen", RING, "--speed-kmh", "3000", "--alpha", "0", "--beta", "0"],
        ["campbell", RING, "--speeds", "2000,3000", "--alpha", "0", "--beta", "0", "--json"],
    ):
        rc, _, err = _run(capsys, *argv)
        line = assert_one_line_error(rc, err, argv, "unstable pole", "--alpha, --beta")
        assert "skew_symmetrize" not in line and "allow_unstable" not in line


def test_short_road_hint_names_road_make(capsys, tmp_path):
    road = tmp_path / "short.csv"
    x = np.arange(0, 101)
    road.write_text("x,z\n" + "".join(f"{a},{0.1 * np.sin(a):.4f}\n" for a in x))
    argv = ["simulate", "--tyre", RING, "--road", str(road), "--duration", "0.05",
            "--no-rrd", "--no-progress", "--out", str(tmp_path / "r.h5")]  # fmt: skip
    rc, _, err = _run(capsys, *argv)
    line = assert_one_line_error(rc, err, argv, "too short", "'contactsim road make ")
    assert "road.extended" not in line and "CLI:" not in line


def test_green_node_not_kept_is_one_line(capsys, tmp_path):
    argv = ["green", "builtin:fe3d", "--response", "c:z", "12:z", "--out", str(tmp_path / "g.h5")]
    rc, _, err = _run(capsys, *argv)
    line = assert_one_line_error(rc, err, argv, "node 12", "use c:z")
    assert "from_basis" not in line
    assert not (tmp_path / "g.h5").exists()


@pytest.mark.parametrize(
    "message, flags, expected, absent",
    [
        # the road commands have the reader flags; simulate gets the road-spec options
        ("a gap. Raise max_gap (CLI: --max-gap-mm) or crop the profile",
         {"--max-gap-mm"}, "Raise --max-gap-mm 50", "max_gap"),
        ("a gap. Raise max_gap (CLI: --max-gap-mm) or crop the profile",
         {"--road"}, "--road FILE:max_gap=50mm", "--max-gap-mm"),
        ("is it in um? pass units='um', CLI --units um), or", {"--road"},
         "--road FILE:units=um", "--units"),
        ("is it in um? pass units='um', CLI --units um), or", {"--units"},
         "pass --units um", "units="),
        ("For a long profile raise max_abs_height (CLI --max-height-mm)", {"--road"},
         "FILE:max_height=", "--max-height-mm"),
        ("Read it with datum='mean' (spec option datum=mean, CLI --datum mean) to", {"--road"},
         "--road FILE:datum=mean", "--datum"),
        ("the table engine would store 3 GiB: pass history= (steps) or use the recursive "
         "engine", {"--history", "--engine"}, "--history STEPS or use --engine recursive",
         "history="),
        ("failed. Try lcp='bpp', a larger lcp_max_iter or a looser lcp_tol", {"--lcp"},
         "Try --lcp bpp", "lcp_tol"),
        ("lcp='pgs' needs a dominant matrix; use lcp='bpp' or 'auto'", {"--lcp"},
         "--lcp pgs needs a dominant matrix; use --lcp bpp or --lcp auto", "lcp="),
        ("steady_convective=True needs the ModalBasis", {"--steady-convective"},
         "--steady-convective needs", "=True"),
    ],
)  # fmt: skip
def test_hint_rewrites(message, flags, expected, absent):
    text = cli_message(message, flags)
    assert expected in text and absent not in text, text


# ------------------------------------------------------------------ the Python API
@pytest.mark.parametrize(
    "kw, exc, needles",
    [
        ({"speed_kmh": "80"}, TypeError, ("speed_kmh", "km/h", "str")),
        ({"speed_kmh": float("nan")}, ValueError, ("speed_kmh", "km/h")),
        ({"duration": "0.01"}, TypeError, ("duration", "in s")),
        ({"dt": True}, TypeError, ("dt", "in s", "bool")),
        ({"tread_thickness": 0.0}, ValueError, ("tread_thickness", "> 0 in m")),
        ({"tread_modulus": -5e6}, ValueError, ("tread_modulus", "in Pa")),
        ({"k_winkler": 0}, ValueError, ("k_winkler", "N/m^3")),
        ({"nu": 0.6}, ValueError, ("nu", "Poisson")),
        ({"history": 2.5}, TypeError, ("history", "whole number")),
        ({"load": float("inf")}, ValueError, ("load", "in N")),
    ],
)
def test_prepare_run_checks_numbers_before_any_work(kw, exc, needles):
    from contactsim.contact import prepare_run

    args = {"speed_kmh": 80.0, "duration": 0.01, "dt": 1e-4} | kw
    # an object that is no tyre: the checks must come before it is looked at
    with pytest.raises(exc) as info:
        prepare_run(object(), "flat", **args)
    msg = str(info.value)
    for n in needles:
        assert n in msg, msg


@pytest.mark.parametrize("r", [0, 0.0, -0.3, float("nan"), float("inf")])
def test_from_speed_refuses_a_bad_rolling_radius(r):
    import contactsim
    from contactsim.rolling import RollingTyre

    model = contactsim.resolve_model("builtin:ring")
    with pytest.raises(ValueError, match="rolling radius must be a finite number > 0 m"):
        RollingTyre.from_speed(model, 60.0, r)
    with pytest.raises(TypeError, match="speed_kmh must be a real number in km/h"):
        RollingTyre.from_speed(model, "60")


def test_library_warnings_are_one_line_in_the_commands_words(capsys, tmp_path):
    """A RoadWarning met by `simulate` is one line naming the road-spec option (simulate has
    no --datum flag), not Python's two-line warning with a source line."""
    road = tmp_path / "offset.csv"
    x = np.arange(0, 3000, 0.5)  # mm
    road.write_text("x,z\n" + "".join(f"{a:.1f},{1.0 + 0.05 * np.sin(a / 7):.4f}\n" for a in x))
    argv = ["simulate", "--tyre", RING, "--road", f"{road}:datum=keep", "--duration", "0.001",
            "--no-rrd", "--no-progress", "--out", str(tmp_path / "r.h5")]  # fmt: skip
    rc, _, err = _run(capsys, *argv)
    assert rc == 0, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("contactsim simulate: RoadWarning: "), err
    assert "--road FILE:datum=mean" in lines[0] and "--datum" not in lines[0].replace(
        "--road FILE:datum", ""
    )
    assert named_flags(lines[0]) <= command_flags(build_parser(), argv)


def test_a_reader_that_goes_away_ends_the_command_quietly():
    """`contactsim ... | head`: the pipe closes before the command prints; it ends as
    SIGPIPE would (exit 141) without an error line or a traceback (it printed
    "error: [Errno 32] Broken pipe" with exit 2)."""
    import subprocess
    import sys

    p = subprocess.Popen(
        [sys.executable, "-m", "contactsim", "road", "list"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    p.stdout.close()  # the reader is gone before the first line
    err = p.stderr.read().decode()
    p.stderr.close()
    assert p.wait(timeout=120) == 141 and err == "", err
