"""benchmarks/run_all.py: JSON shapes it accepts, the table it prints, failures it reports."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "run_all.py"


def _module():
    spec = importlib.util.spec_from_file_location("run_all", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_rows_and_table():
    m = _module()
    assert m.rows_of([{"a": 1}]) == [{"a": 1}]
    assert m.rows_of({"rows": [{"a": 1}, {"b": 2}]}) == [{"a": 1}, {"b": 2}]
    assert m.rows_of({"x": 3}) == [{"x": 3}]
    table = m.format_table(
        {
            "demo": {
                "rows": [{"engine": "table", "modes": 100, "ratio_rec_table": 3.25, "time_s": 0.5}],
                "seconds": 1.0,
                "returncode": 0,
            },
            "broken": {"rows": [], "seconds": 0.2, "returncode": 1, "error": "boom"},
        }
    )
    assert "== demo (ok" in table and "modes=100" in table and "ratio_rec_table=3.25" in table
    assert "== broken (FAILED" in table and "error: boom" in table


def test_run_one_on_scripts(tmp_path):
    m = _module()
    good = tmp_path / "good.py"
    good.write_text(
        "import json\nprint('banner')\nprint(json.dumps({'rows': [{'n': 2, 'speedup': 1.5}]}))\n"
    )
    bad = tmp_path / "bad.py"
    bad.write_text("import sys\nsys.stderr.write('no luck\\n')\nsys.exit(3)\n")
    r = m.run_one(good, timeout=60)
    assert r["returncode"] == 0 and r["rows"] == [{"n": 2, "speedup": 1.5}]
    r = m.run_one(bad, timeout=60)
    assert r["returncode"] == 3 and r["error"] == "no luck"
    assert json.loads(json.dumps(r))["error"] == "no luck"


def test_nested_shapes_keep_their_numbers():
    """The real --json shapes of green_functions, contact_loop and build_tyre."""
    m = _module()
    green = {
        "benchmark": "green_functions",
        "submatrix": {"tyre": "builtin:fe3d", "n_nodes": 64, "ratio_ifft_over_closed": 7.5},
        "eigen": [{"n_modes": 100, "eigen_s": 0.1}, {"n_modes": 200, "eigen_s": 0.5}],
        "eigen_time_exponent": 2.3,
    }
    rows = m.rows_of(green)
    assert {"benchmark": "green_functions", "eigen_time_exponent": 2.3} in rows
    assert {"part": "submatrix", **green["submatrix"]} in rows
    assert [r for r in rows if r.get("part") == "eigen"] == [
        {"part": "eigen", **r} for r in green["eigen"]
    ]
    contact = {
        "grid": [{"modes": 50, "contact_nodes": 10, "realtime_factor_recursive": 3.0}],
        "target_600x600": {
            "modes": 600,
            "table_over_recursive_K200": 4.0,
            "lcp_comparison": [{"lcp": "bpp", "us_per_step": 12.0}],
        },
        "truncated_table": {"modes": 100, "max_total_force_error_rel_ptp": 1e-3},
        "blas_threads": None,
        "note": "synthetic",
    }
    rows = m.rows_of(contact)
    assert {"part": "grid", **contact["grid"][0]} in rows
    assert {"part": "target_600x600", "modes": 600, "table_over_recursive_K200": 4.0} in rows
    assert {"part": "target_600x600.lcp_comparison", "lcp": "bpp", "us_per_step": 12.0} in rows
    assert {"part": "truncated_table", **contact["truncated_table"]} in rows
    build = {
        "rows": [{"n_modes": 20, "n_dof": 900, "seconds": 1.0, "stage_seconds": {"eigen": 0.5}}],
        "ratios": {"eigen_time_100_vs_20_modes_coarse": 3.0, "dof_medium_vs_coarse": 2.0},
    }
    rows = m.rows_of(build)
    assert rows[0] == build["rows"][0]
    assert {"part": "ratios", **build["ratios"]} in rows
    table = m.format_table(
        {
            "green_functions": {"rows": m.rows_of(green), "seconds": 1.0, "returncode": 0},
            "contact_loop": {"rows": m.rows_of(contact), "seconds": 1.0, "returncode": 0},
            "build_tyre": {"rows": rows, "seconds": 1.0, "returncode": 0},
        }
    )
    for text in (
        "ratio_ifft_over_closed=7.5",
        "eigen_time_exponent=2.3",
        "part=eigen",
        "table_over_recursive_K200=4",
        "realtime_factor_recursive=3",
        "eigen_time_100_vs_20_modes_coarse=3",
        "part=target_600x600.lcp_comparison",
    ):
        assert text in table, text
