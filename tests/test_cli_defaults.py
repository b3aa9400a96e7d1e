"""The main job's defaults: the loaded FE tyre over the library's default road."""

from contactsim.cli import build_parser
from contactsim.cli._simulate import DEFAULT_ROAD
from contactsim.roads import DEFAULT_ROAD as LIBRARY_DEFAULT
from contactsim.roads import road_from_spec
from contactsim.tyres import builtin_names


def test_simulate_defaults_are_bundled():
    args = build_parser().parse_args(["simulate"])
    assert args.tyre == "builtin:fe3d" and args.tyre in builtin_names()
    assert args.road == DEFAULT_ROAD == LIBRARY_DEFAULT
    road = road_from_spec(args.road)
    assert road.spacing > 0 and not road.is_2d
