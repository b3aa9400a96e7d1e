"""The main job's defaults: the loaded FE tyre over the library's default road."""

from contactsim import builtin_names
from contactsim.cli import build_parser
from contactsim.cli._simulate import DEFAULT_ROAD
from contactsim.roads import DEFAULT_ROAD as LIBRARY_DEFAULT
from contactsim.roads import road_from_spec


def test_simulate_defaults_are_bundled():
    args = build_parser().parse_args(["simulate"])
    assert args.tyre == "builtin:fe3d" and args.tyre in builtin_names()
    assert args.road == DEFAULT_ROAD == LIBRARY_DEFAULT
    road = road_from_spec(args.road)
    assert road.spacing > 0 and not road.is_2d


def test_simulate_spawn_without_display_keeps_the_result(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[1] / "src")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = src
    out = tmp_path / "run.h5"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "contactsim",
            "simulate",
            "--tyre",
            "builtin:ring-loaded",
            "--duration",
            "0.01",
            "--out",
            str(out),
            "--spawn",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert p.returncode == 2, p.stderr
    assert "no display" in p.stderr and "saved to" in p.stderr
    assert out.exists() and out.with_suffix(".rrd").exists()
