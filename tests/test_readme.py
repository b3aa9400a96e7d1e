"""The README's Python example runs and gives sane numbers."""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_block(capsys):
    text = README.read_text()
    block = re.search(r"## Python\n\n```python\n(.*?)```", text, re.S).group(1)
    ns: dict = {}
    exec(compile(block, str(README), "exec"), ns)
    out = capsys.readouterr().out.split("\n")
    g = np.array(out[0].strip("[]").split(), dtype=float)
    assert abs(g[0]) < 1e-12 * g[1] and g[1] > 0, "g(0) = 0, positive point response at 1 ms"
    mean_force = float(out[1])
    assert 2000 < mean_force < 4000, "the loaded ring carries about its 2750 N load"
    assert ns["result"].t.size == 501
