"""The curated roads/ folder: every surface loads, is long enough, matches its summary and
the README table, and carries its provenance."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from contactsim.roads import (
    CURATED,
    DEFAULT_ROAD,
    TEXTURE_PRESETS,
    curated_names,
    road_from_spec,
    road_mpd,
    road_texture_spectrum,
)

ROADS = Path(__file__).resolve().parents[1] / "roads"


def _readme_table():
    rows = {}
    for line in (ROADS / "README.md").read_text().split("## Texture")[0].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 7 and cells[0].startswith("`") and cells[0].endswith("`"):
            rows[cells[0].strip("`")] = cells
    return rows


def test_every_curated_surface_is_listed_and_loads():
    assert set(curated_names()) == set(CURATED)
    assert DEFAULT_ROAD in CURATED and CURATED[DEFAULT_ROAD]["kind"] != "analytic"
    assert (ROADS / "captif-chipseal.LICENSE").read_text().startswith("MIT License")


@pytest.mark.parametrize("name", sorted(CURATED))
def test_curated_surface(name):
    r = road_from_spec(f"roads/{name}")
    assert_allclose(r.z, road_from_spec(name).z, err_msg="bare name and roads/<name> agree")
    f = ROADS / f"{name}.npz"
    assert f.stat().st_size <= 2.1e6, "compact data file"
    assert r.provenance.startswith(("measured", "synthesised"))
    assert r.periodic, "periodic, so a run of any length repeats it without a seam"
    r.check_covers(0.0, 11.2)  # 0.5 s at 80 km/h
    info = json.loads((ROADS / f"{name}.json").read_text())
    m = road_mpd(r)
    assert_allclose(m.mpd * 1e3, info["mpd_mm"], rtol=1e-6, err_msg="stored summary is current")
    ts = road_texture_spectrum(r)
    assert_allclose(ts.level_db, info["texture_level_db"], atol=0.006)
    row = _readme_table()[name]
    assert_allclose(float(row[3]), info["mpd_mm"], atol=0.0051, err_msg="README MPD column")
    spec = CURATED[name]
    if "preset" in spec:
        p = TEXTURE_PRESETS[spec["preset"]]
        lo, hi = (float(v) for v in p["mpd_range_mm"].split("-"))
        assert lo <= m.mpd * 1e3 <= hi, "MPD within the typical range of CONVENTIONS s. 6"
        assert_allclose(m.mpd, p["mpd"], rtol=0.01)
        assert "ILLUSTRATIVE" in r.provenance
    else:
        assert "CAPTIF" in r.provenance and 2.0 < m.mpd * 1e3 < 4.5


def test_readme_lists_every_surface_and_spectrum():
    from contactsim.roads._library import readme_tables

    text = (ROADS / "README.md").read_text()
    for key, table in readme_tables(ROADS).items():
        assert table in text, f"README {key} table is stale: rerun road make --library"
    assert set(_readme_table()) == set(CURATED)
    for name in CURATED:
        info = json.loads((ROADS / f"{name}.json").read_text())
        bands = dict(zip(info["texture_bands_mm"], info["texture_level_db"], strict=True))
        # the spectrum table quotes the 10 mm band of every surface
        m = re.search(rf"^\| `{re.escape(name)}` \|.*$", text.split("## Texture")[1], re.M)
        assert m, f"{name} missing from the spectrum table"
        assert f"{bands[10.0]:.1f}" in m.group(0)
    assert "illustrative" in text.lower() and "LICENSE" in text


def test_map_is_a_tread_wide_2d_field():
    r = road_from_spec("sma-0-11-map")
    assert r.is_2d and r.y_range[1] - r.y_range[0] >= 0.15
    h = r.height(np.full(5, 1.234), np.linspace(-0.07, 0.07, 5))
    assert np.ptp(h) > 0, "heights vary across the width"


@pytest.mark.parametrize("spec", ["sma-0-11-map", "sine:amp=0.5mm,wl=10mm"])
def test_plot_of_map_and_analytic_road(tmp_path, spec):
    from contactsim.roads._plot import plot_road

    out = plot_road(road_from_spec(spec), tmp_path / "r.png")
    assert out.stat().st_size > 10_000
