"""Add the residual flexibility and the convective loads to the shipped FE models in place
(issue 10, items 1 and 3; docs/residual.md). A maintenance script, run once per release of
the shipped data; new builds write both themselves.

Nothing of the shipped model changes: the script adds the datasets
``residual_flexibility`` (float32, nc x nc, m/N) and ``convective_loads`` (3 x N) and the
attribute ``tread_thickness_m``, then checks that every other dataset and attribute is
bit-identical to the file before.

Where the numbers come from (``--work DIR`` holds the inputs):

- ``K^-1`` at the contact nodes' vertical DOFs (``<name>.compliance.npz``, key ``S``): the
  static state rebuilt with the shipped parameters (deterministic: positions equal the
  shipped ones to 6e-17 m) and one factorisation of the tangent the modal solve uses
  (solids + pressure stiffness, rim fixed, symmetrised). The residual is
  ``S - Phi_c diag(1/omega^2) Phi_c^T`` with the *shipped* omega and Phi_c, so it belongs
  to the shipped modes exactly.
- the convective loads need the full modes: a rebuilt basis (``<name>.basis.h5``, same
  parameters, its own eigen-solve). Its modes equal the shipped ones up to sign and
  rotations within (near-)degenerate clusters, ``Phi_shipped = Phi_rebuilt Q``; Q is fitted
  on the kept node rows, checked orthogonal and checked to map the rebuilt G1/S2/E onto the
  shipped ones, and the loads are rotated with it. An unloaded basis has no static
  deformation (positions == positions_ref): its loads are zero.

Usage::

    python benchmarks/patch_shipped_models.py --work .build fe3d_2750N.h5 fe3d_unloaded.h5
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
from pathlib import Path

import numpy as np


def _fingerprint(path: Path) -> dict[str, str]:
    """SHA-256 of every dataset's bytes and every attribute of an HDF5 file."""
    import h5py

    out = {}
    with h5py.File(path, "r") as f:
        for k, v in f.attrs.items():
            out[f"@{k}"] = hashlib.sha256(repr(v).encode()).hexdigest()

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                a = obj[()]
                out[name] = hashlib.sha256(
                    str(a.dtype).encode()
                    + str(a.shape).encode()
                    + np.ascontiguousarray(a).tobytes()
                ).hexdigest()

        f.visititems(visit)
    return out


def add_to_file(path: Path, datasets: dict[str, np.ndarray], attrs: dict) -> dict[str, int]:
    """Add datasets/attributes to an HDF5 file in place; every other entry bit-identical.

    Returns the file size before and after, bytes.
    """
    import h5py

    before = _fingerprint(path)
    size0 = path.stat().st_size
    tmp = path.with_name(path.name + ".patch.tmp")
    shutil.copy2(path, tmp)
    with h5py.File(tmp, "a") as f:
        for k, v in datasets.items():
            if k in f:
                del f[k]
            f.create_dataset(k, data=v, compression="gzip", compression_opts=4, shuffle=True)
        for k, v in attrs.items():
            f.attrs[k] = v
    after = _fingerprint(tmp)
    new = {k for k in datasets} | {f"@{k}" for k in attrs}
    changed = [k for k in before if k not in new and after.get(k) != before[k]]
    if changed:
        tmp.unlink()
        raise RuntimeError(f"patching {path} would change {changed}")
    tmp.replace(path)
    return {"bytes_before": size0, "bytes_after": path.stat().st_size}


def align_modes(phi_rebuilt: np.ndarray, phi_shipped: np.ndarray, omega: np.ndarray):
    """Q with ``phi_shipped ~= phi_rebuilt Q``, fitted per cluster of close frequencies.

    Parameters
    ----------
    phi_rebuilt, phi_shipped : (r, N) arrays
        Mode rows of the same DOFs (kg^-1/2).
    omega : (N,) array
        Frequencies (rad/s) that define the clusters (relative gap 1e-4).

    Returns
    -------
    Q : (N, N) array
        Block-orthogonal (a sign for a single mode).
    """
    N = omega.size
    Q = np.zeros((N, N))
    start = 0
    for j in range(1, N + 1):
        if j == N or omega[j] - omega[j - 1] > 1e-4 * omega[j]:
            sl = slice(start, j)
            A, B = phi_rebuilt[:, sl], phi_shipped[:, sl]
            # orthogonal Procrustes: the rotation closest to the least-squares fit
            U, _, Vt = np.linalg.svd(A.T @ B)
            Q[sl, sl] = U @ Vt
            start = j
    return Q


def _rel(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def main() -> None:
    from contactsim.basis import ModalBasis
    from contactsim.rolling import RollingModel, rolling_operators
    from contactsim.rolling._model import convective_loads
    from contactsim.tyres._residual import residual_flexibility, residual_summary
    from contactsim.tyres.fe3d import TyreSection, data_path

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="+")
    ap.add_argument("--work", default=".build", help="folder of the rebuilt inputs")
    args = ap.parse_args()
    work = Path(args.work)
    report = {}
    for name in args.names:
        path = data_path(name)
        model = RollingModel.load(path)
        ci = model.contact_index
        phi_c = model.phi[ci, 2]
        rep: dict = {}
        basis = None
        if (work / f"{name}.basis.h5").exists():
            basis = ModalBasis.load(work / f"{name}.basis.h5")
        if (work / f"{name}.compliance.npz").exists():
            S = np.load(work / f"{name}.compliance.npz")["S"]
        else:  # from the rebuilt basis: its residual plus its own modal part
            cn = basis.contact_nodes
            pr = basis.modes[cn, 2, :]
            S = basis.residual_flexibility + (pr / basis.omega**2) @ pr.T
        R = residual_flexibility(S, phi_c, model.omega)
        rep["residual"] = residual_summary(R, S)
        R32 = R.astype(np.float32)
        rep["float32_max_rel_error"] = float(np.abs(R32 - R).max() / np.abs(R).max())
        if model.static_force is not None:
            act = np.flatnonzero(model.static_force[ci, 2] > 0)
            Sa = S[np.ix_(act, act)]
            rep["vertical_stiffness_linear_N_per_mm"] = float(
                np.sum(np.linalg.solve(Sa, np.ones(act.size))) / 1e3
            )
        U0 = model.positions - model.positions_ref
        new = {"residual_flexibility": R32}
        if basis is None:
            if np.any(U0):
                print(f"{name}: static deformation and no rebuilt basis: residual only")
            else:
                new["convective_loads"] = np.zeros((3, model.n_modes))
        else:
            ids = model.node_ids
            rep["max_position_difference_m"] = float(
                np.abs(basis.nodes[ids] - model.positions).max()
            )
            rep["max_omega_rel_difference"] = float(
                np.max(np.abs(basis.omega - model.omega) / model.omega)
            )
            A = basis.modes[ids].reshape(-1, basis.n_modes)
            B = model.phi.reshape(-1, model.n_modes)
            Q = align_modes(A, B, model.omega)
            rep["mode_fit_rel_error"] = _rel(A @ Q, B)
            ops = rolling_operators(basis, stencil=7)
            for key in ("G1", "S2", "E"):
                rep[f"{key}_rel_error_after_alignment"] = _rel(
                    Q.T @ ops[key] @ Q, getattr(model, key)
                )
            new["convective_loads"] = convective_loads(basis, 7) @ Q
        rep.update(
            add_to_file(
                path,
                new,
                {"tread_thickness_m": float(TyreSection().tread_thickness)},
            )
        )
        report[name] = rep
        print(name, json.dumps(rep, indent=1), flush=True)


if __name__ == "__main__":
    main()
