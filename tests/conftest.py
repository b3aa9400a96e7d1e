"""Session-wide test set-up: headless plotting, a stable Numba cache."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault(
    "NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba_cache")
)
# the eigen cache of the test session lives in a fresh folder (not the user's ~/.cache), so
# every run starts cold and no test reads an entry another run left behind
if "CONTACTSIM_CACHE_DIR" not in os.environ:
    import tempfile

    os.environ["CONTACTSIM_CACHE_DIR"] = tempfile.mkdtemp(prefix="contactsim-test-cache-")


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def contact_kernels():
    """Compile (or load from the cache) the contact engine kernels once per session."""
    import numpy as np

    from contactsim.contact import simulate
    from contactsim.contact._synthetic import synthetic_system

    class _Flat:
        xi_range = (-np.inf, np.inf)
        name = "flat"

        def height(self, xi, y):
            return np.zeros(np.broadcast(xi, y).shape)

    system = synthetic_system(nx=4, ny=1, n_modes=3, load=100.0)
    for engine in ("recursive", "direct", "table"):
        for lcp in ("bpp", "pgs", "auto"):
            simulate(system, _Flat(), duration=3e-4, dt=1e-4, engine=engine, lcp=lcp)
    return True
