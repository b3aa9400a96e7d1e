"""The Numba kernels once more as plain Python (``NUMBA_DISABLE_JIT=1``), small systems only.

With the JIT off the kernels' own source runs line by line under the interpreter: the
kernel-vs-twin and engine-agreement tests then check the code that Numba compiles (not only
its compiled form), and coverage sees the kernel lines. A subprocess, because the flag is
read when Numba is imported.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the kernel tests: LCP kernels vs twins and enumeration, engine kernels vs twins, engines
#: against each other (small synthetic systems, seconds without the JIT)
NOJIT_TESTS = [
    "tests/test_contact_lcp.py",
    "tests/test_contact_engines.py::test_kernels_equal_numpy_twins",
    "tests/test_contact_engines.py::test_engines_agree_with_full_history",
    "tests/test_contact_run.py::test_kernel_driven_directly_with_the_groups",
    "tests/test_contact_run.py::test_load_kernel_runs_no_step_and_changes_nothing",
]


@pytest.mark.slow
def test_kernel_tests_pass_with_the_jit_disabled():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    p = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         "-o", "addopts=", *NOJIT_TESTS],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )  # fmt: skip
    tail = "\n".join(p.stdout.strip().splitlines()[-15:])
    assert p.returncode == 0, tail + p.stderr[-2000:]
    assert " passed" in tail and "failed" not in tail, tail
    # the JIT really was off in the child (a compiled kernel has .signatures)
    probe = subprocess.run(
        [sys.executable, "-c",
         "from contactsim.contact import _kernels as K; print(hasattr(K._lcp, 'signatures'))"],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert probe.stdout.strip() == "False", probe.stdout + probe.stderr
