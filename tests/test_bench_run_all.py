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
