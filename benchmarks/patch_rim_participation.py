"""Patch the rim participation into the shipped FE models (a one-off maintenance step).

The shipped ``contactsim/data/fe3d_*.h5`` reduced models were written before the moving
axle (docs/axle.md) and lack ``Phi^T M 1_z`` (dataset ``rim_participation``, sqrt(kg)) and
``1_z^T M 1_z`` (attribute ``tyre_mass``, kg). They need the full mode shapes and mass, so
this script rebuilds each tyre with its shipped parameters (through the build cache: 5-15
min each), computes both numbers and writes them into the shipped file in place, nothing
else changed. ARPACK's modes carry arbitrary signs and, for the degenerate pairs of an
axisymmetric tyre, arbitrary rotations within a pair: the rebuilt participation is mapped
onto the shipped modes cluster by cluster (least squares on the kept node rows,
``phi_shipped = phi_rebuilt Q``, so ``p_shipped = Q^T p_rebuilt``), and the script refuses
to write when the rebuilt modes do not reproduce the shipped ones.

Usage: python benchmarks/patch_rim_participation.py [--values DIR] [fe3d_2750N.h5 ...]

Each patch also writes ``rim_participation_<name>.npz`` (``p``, ``tyre_mass``) next to the
build cache; ``--values DIR`` patches from such files without rebuilding (e.g. after
another change rewrote the shipped file).
"""

from __future__ import annotations

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from contactsim.rolling import RollingModel  # noqa: E402
from contactsim.rolling._model import rim_participation  # noqa: E402

#: largest relative misfit of the shipped modes by the rebuilt ones accepted
MAX_MISFIT = 1e-4


def mapped_participation(shipped: RollingModel, basis, rtol: float = 1e-6) -> np.ndarray:
    """``Phi^T M 1_z`` of the rebuilt ``basis`` expressed on the modes of ``shipped``."""
    p_new, _ = rim_participation(basis)
    w_s, w_n = shipped.omega, basis.omega
    if w_s.shape != w_n.shape or np.max(np.abs(w_s - w_n) / w_s) > 1e-6:
        raise RuntimeError("the rebuilt eigenfrequencies differ from the shipped ones")
    rows_s = shipped.phi.reshape(-1, w_s.size)
    rows_n = basis.modes[shipped.node_ids].reshape(-1, w_n.size)
    p = np.empty_like(p_new)
    i = 0
    while i < w_s.size:
        j = i + 1
        while j < w_s.size and w_s[j] - w_s[j - 1] <= rtol * w_s[j]:
            j += 1
        Q, *_ = np.linalg.lstsq(rows_n[:, i:j], rows_s[:, i:j], rcond=None)
        misfit = np.linalg.norm(rows_n[:, i:j] @ Q - rows_s[:, i:j]) / np.linalg.norm(
            rows_s[:, i:j]
        )
        if misfit > MAX_MISFIT:
            raise RuntimeError(f"modes {i}..{j - 1}: shipped rows misfit {misfit:.2e}")
        p[i:j] = Q.T @ p_new[i:j]
        i = j
    return p


def patch(name: str, values: str | None = None) -> None:
    """Rebuild ``name`` (or read its numbers from ``values``) and write its participation
    and tyre mass into the shipped file."""
    from pathlib import Path

    import h5py

    from contactsim.tyres.fe3d import DEFAULT_BUILDS, cache_dir, cached_build_fe3d, data_path

    path = data_path(name)
    shipped = RollingModel.load(path)
    if values is not None:
        d = np.load(Path(values) / f"rim_participation_{name}.npz")
        p, tyre_mass = d["p"], float(d["tyre_mass"])
        if p.shape != shipped.omega.shape:
            raise RuntimeError(f"{values}: {p.shape} participations for {shipped.n_modes} modes")
    else:
        basis, _ = cached_build_fe3d(progress=True, **DEFAULT_BUILDS[name])
        p = mapped_participation(shipped, basis)
        _, tyre_mass = rim_participation(basis)
        np.savez(cache_dir() / f"rim_participation_{name}.npz", p=p, tyre_mass=tyre_mass)
    with h5py.File(path, "a") as f:
        if "rim_participation" in f:
            del f["rim_participation"]
        f.create_dataset("rim_participation", data=p)
        f.attrs["tyre_mass"] = tyre_mass
    print(f"{name}: tyre mass {tyre_mass:.4g} kg, |p|^2 = {p @ p:.4g} kg")


if __name__ == "__main__":
    args = sys.argv[1:]
    vals = None
    if args[:1] == ["--values"]:
        vals, args = args[1], args[2:]
    for n in args or ["fe3d_2750N.h5", "fe3d_unloaded.h5"]:
        patch(n, vals)
