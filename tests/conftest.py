"""Session-wide test set-up: headless plotting, a stable Numba cache."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault(
    "NUMBA_CACHE_DIR", os.path.join(os.path.dirname(__file__), "..", ".numba_cache")
)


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
