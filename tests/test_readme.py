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
    n_steps, nbytes = (int(v) for v in out[2].split())
    assert n_steps == 500 and nbytes == ns["run"].result_nbytes > 0
    np.testing.assert_array_equal(ns["again"].node_force, ns["result"].node_force)
    assert float(out[3]) == ns["result"].run_params.speed_m_s == 80.0 / 3.6


def _bash_blocks(text: str) -> list[str]:
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", text, re.S)]


def test_ci_runs_the_readme_test_command_verbatim():
    """The README starts with two commands (set-up + main job, then the tests); .ci/run
    runs the second one exactly as written."""
    blocks = _bash_blocks(README.read_text())
    setup, tests = blocks[0], blocks[1]
    assert setup.startswith("python3 -m venv .venv") and "contactsim simulate" in setup
    ci = (README.parent / ".ci" / "run").read_text().splitlines()
    assert tests in [line.strip() for line in ci], f"{tests!r} not a line of .ci/run"
