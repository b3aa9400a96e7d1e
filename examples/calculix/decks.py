"""CalculiX decks of tyre-like models, for the importer tests and docs/byo-tyre.md.

- :func:`annulus_decks`: a rubber annulus (a "tyre" without sidewalls) fixed at its inner
  radius (the rim), C3D8 hexahedra, SI units (m, kg, s), with an optional static step that
  presses the tread on a flat road (prescribed displacement of the bottom tread nodes);
- :func:`fe3d_deck`: the built-in FElupe tyre's own mesh and materials, inflated in an NLGEOM
  static step, modes from a perturbation ``*FREQUENCY`` step (needs ``contactsim[fe]`` for
  the mesh).

Each writes the modal deck (``.frd``/``.dat`` output) and, with ``matrices=True``, a second
deck with ``*FREQUENCY,SOLVER=MATRIXSTORAGE`` (``.sti``, ``.mas``, ``.dof``). Run
``ccx -i NAME`` in the deck's directory (CalculiX 2.20: ``apt-get install calculix-ccx``).

Run as a script to regenerate the committed example decks::

    python examples/calculix/decks.py examples/calculix
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

__all__ = ["annulus_mesh", "write_mesh", "annulus_decks", "fe3d_deck", "orient_hexes"]


def orient_hexes(xyz: np.ndarray, hexes: np.ndarray) -> np.ndarray:
    """Swap the two faces of every hexahedron whose Jacobian at node 1 is negative (C3D8
    needs 1-2-3-4 counter-clockwise seen from 5-6-7-8)."""
    p = xyz[hexes]
    J = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 3] - p[:, 0]), p[:, 4] - p[:, 0])
    out = hexes.copy()
    neg = J < 0
    out[neg] = np.hstack([hexes[neg, 4:], hexes[neg, :4]])
    return out


def annulus_mesh(
    n_theta: int = 48,
    n_r: int = 3,
    n_y: int = 2,
    r_in: float = 0.20,
    r_out: float = 0.30,
    width: float = 0.10,
) -> dict[str, np.ndarray]:
    """Hexahedral annulus about the y axis (contactsim's frame: x forward, z up), m.

    Returns
    -------
    dict
        ``xyz`` (n, 3), ``hexes`` (nc, 8) 0-based, ``rim`` (inner-surface node rows),
        ``tread`` (outer-surface node rows), ``theta`` (n,) rad.
    """
    th = np.arange(n_theta) * 2 * np.pi / n_theta
    r = np.linspace(r_in, r_out, n_r + 1)
    y = np.linspace(-width / 2, width / 2, n_y + 1)
    T, R, Y = np.meshgrid(th, r, y, indexing="ij")
    xyz = np.column_stack([(-R * np.sin(T)).ravel(), Y.ravel(), (-R * np.cos(T)).ravel()])
    idx = np.arange(xyz.shape[0]).reshape(n_theta, n_r + 1, n_y + 1)
    cells = []
    for i in range(n_theta):
        i1 = (i + 1) % n_theta
        for j in range(n_r):
            for k in range(n_y):
                cells.append(
                    [
                        idx[i, j, k],
                        idx[i1, j, k],
                        idx[i1, j + 1, k],
                        idx[i, j + 1, k],
                        idx[i, j, k + 1],
                        idx[i1, j, k + 1],
                        idx[i1, j + 1, k + 1],
                        idx[i, j + 1, k + 1],
                    ]
                )
    hexes = orient_hexes(xyz, np.array(cells, dtype=np.int64))
    return {
        "xyz": xyz,
        "hexes": hexes,
        "rim": idx[:, 0, :].ravel(),
        "tread": idx[:, -1, :].ravel(),
        "theta": T.ravel(),
    }


def _lines(vals, per_line: int = 8) -> str:
    vals = [str(v) for v in vals]
    return "\n".join(", ".join(vals[i : i + per_line]) for i in range(0, len(vals), per_line))


def write_mesh(xyz: np.ndarray, hexes: np.ndarray, elsets: dict[str, np.ndarray]) -> str:
    """``*NODE`` / ``*ELEMENT`` / ``*ELSET`` text (1-based ids = rows + 1); CalculiX reads
    at most 20 characters per number, so coordinates keep 13 digits."""
    out = ["*NODE, NSET=NALL"]
    out += [f"{i + 1}, {x:.12e}, {y:.12e}, {z:.12e}" for i, (x, y, z) in enumerate(xyz)]
    out.append("*ELEMENT, TYPE=C3D8, ELSET=EALL")
    out += [f"{e + 1}, " + ", ".join(str(v + 1) for v in c) for e, c in enumerate(hexes)]
    for name, ids in elsets.items():
        out.append(f"*ELSET, ELSET={name}")
        out.append(_lines(np.asarray(ids) + 1, 16))
    return "\n".join(out) + "\n"


def _nset(name: str, rows) -> str:
    return f"*NSET, NSET={name}\n" + _lines(np.asarray(rows) + 1, 16) + "\n"


def annulus_decks(
    directory: str | Path,
    name: str = "annulus",
    *,
    n_modes: int = 20,
    youngs_modulus: float = 6.0e6,
    poisson: float = 0.45,
    density: float = 1100.0,
    road_indent: float | None = None,
    matrices: bool = True,
    **mesh_kw,
) -> dict[str, Path]:
    """Write the annulus decks.

    Parameters
    ----------
    directory : path
        Where to write ``NAME.inp`` (and ``NAME_mat.inp``).
    n_modes : int
        Modes of the ``*FREQUENCY`` step.
    youngs_modulus, poisson, density : float
        Isotropic linear material, Pa, -, kg/m^3.
    road_indent : float, optional
        With a value (m), a static step first pushes the bottom tread nodes up by it (the
        flat road, prescribed displacement) and writes U and RF; the modes follow in a
        perturbation step with only the rim fixed.
    matrices : bool
        Also write the MATRIXSTORAGE deck.
    **mesh_kw
        Passed to :func:`annulus_mesh`.

    Returns
    -------
    dict
        ``modal`` and ``matrices`` deck paths, ``mesh`` the :func:`annulus_mesh` dict.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    m = annulus_mesh(**mesh_kw)
    head = (
        "** contactsim examples/calculix/decks.py: rubber annulus fixed at the rim, SI units\n"
        + write_mesh(m["xyz"], m["hexes"], {})
        + _nset("RIM", m["rim"])
        + "*MATERIAL, NAME=RUBBER\n*ELASTIC\n"
        + f"{youngs_modulus:.6e}, {poisson}\n*DENSITY\n{density}\n"
        + "*SOLID SECTION, ELSET=EALL, MATERIAL=RUBBER\n"
        + "*BOUNDARY\nRIM, 1, 3, 0.\n"
    )
    steps = ""
    if road_indent is not None:
        tread = m["tread"]
        bottom = tread[np.abs(np.angle(np.exp(1j * m["theta"][tread]))) < 1e-9]
        steps += (
            _nset("ROAD", bottom)
            + "*STEP\n*STATIC\n*BOUNDARY\n"
            + f"ROAD, 1, 1, 0.\nROAD, 3, 3, {road_indent:.6e}\n"
            + "*NODE FILE\nU, RF\n*END STEP\n"
            + "*STEP, PERTURBATION\n*BOUNDARY, OP=NEW\nRIM, 1, 3, 0.\n"
        )
    else:
        steps += "*STEP\n"
    steps += f"*FREQUENCY, STORAGE=YES\n{n_modes}\n*NODE FILE\nU\n*END STEP\n"
    out: dict[str, Path] = {"modal": d / f"{name}.inp"}
    out["modal"].write_text(head + steps)
    if matrices:
        out["matrices"] = d / f"{name}_mat.inp"
        out["matrices"].write_text(head + "*STEP\n*FREQUENCY, SOLVER=MATRIXSTORAGE\n*END STEP\n")
    out["mesh"] = m  # type: ignore[assignment]
    return out


# C3D8 faces (1-based local nodes) for *DLOAD P1..P6
_FACES = [(0, 1, 2, 3), (4, 7, 6, 5), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0)]


def fe3d_deck(
    directory: str | Path,
    name: str = "fe3d",
    *,
    n_modes: int = 30,
    pressure_Pa: float = 2.0e5,
    element: str = "C3D8",
    bulk_ratio: float | None = None,
    increments: int = 4,
    matrices: bool = False,
    **mesh_kw,
) -> dict[str, object]:
    """The built-in FE tyre (default 0.8/4 deg mesh) as a CalculiX deck, inflated.

    What could not be expressed in CalculiX and how it is approximated:

    - the smeared cord energy ``E_f/8 (a.C.a - 1)^2`` with 5 % stiffness in compression
      (FElupe): orthotropic St. Venant-Kirchhoff layers (``*ELASTIC, TYPE=ORTHO``) whose
      stiffness is the rubber's (Lame, linear) plus ``E_f`` along the cords, the same in
      tension and compression; the belt's cords circumferential (one cylindrical
      ``*ORIENTATION``), the carcass' along the meridian (one rectangular orientation per
      element: CalculiX rotates no cylindrical system);
    - FElupe's nearly incompressible three-field (u/p/J) hexahedra: ``element`` (C3D8, full
      integration) with the rubber's bulk modulus ``bulk_ratio`` x mu (default the model's
      500; lower it to ease volumetric locking of C3D8);
    - Neo-Hooke rubber: ``*HYPERELASTIC, NEO HOOKE`` (C10 = mu/2, D1 = 2/K): exact.
    - follower pressure: ``*DLOAD`` P on the cavity faces (a follower load with NLGEOM).

    Returns
    -------
    dict
        ``modal`` (and ``matrices``) deck paths, ``n_nodes``, ``rim`` node rows.
    """
    from contactsim.tyres.fe3d import (
        TyreMaterials,
        revolve_angles,
        revolve_section,
        section_mesh,
    )

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    sm = section_mesh(None, mesh_kw.pop("meridian_refinement", (10, 5)))
    angles = revolve_angles(
        mesh_kw.pop("contact_spacing_deg", 0.8),
        mesh_kw.pop("spacing_deg", 4.0),
        mesh_kw.pop("contact_half_angle_deg", 14.4),
    )
    tm = revolve_section(sm, angles)
    mats = TyreMaterials()
    xyz = tm.points
    hexes = orient_hexes(xyz, np.asarray(tm.cells, dtype=np.int64))
    regions = ("carcass", "belt", "tread", "sidewall")
    text = ["** contactsim examples/calculix/decks.py: built-in FE tyre, SI units (m, kg, s)"]
    mesh = write_mesh(xyz, hexes, {})
    text.append(mesh.replace("TYPE=C3D8,", f"TYPE={element},"))
    sections = []
    # rubber regions: Neo-Hooke
    for reg in ("tread", "sidewall"):
        lay = mats[reg]
        k = lay.mu * (bulk_ratio or lay.bulk_ratio)
        cells = np.flatnonzero(tm.region == regions.index(reg))
        text.append(f"*ELSET, ELSET=E_{reg.upper()}\n" + _lines(cells + 1, 16))
        text.append(
            f"*MATERIAL, NAME={reg.upper()}\n*HYPERELASTIC, NEO HOOKE\n"
            f"{lay.mu / 2:.8e}, {2.0 / k:.8e}\n*DENSITY\n{lay.density}"
        )
        sections.append(f"*SOLID SECTION, ELSET=E_{reg.upper()}, MATERIAL={reg.upper()}")
    # cord layers: orthotropic, one orientation per section cell (carcass) or one (belt)
    for reg in ("carcass", "belt"):
        lay = mats[reg]
        k = lay.mu * (bulk_ratio or lay.bulk_ratio)
        lam = k - 2.0 * lay.mu / 3.0
        c11 = lam + 2.0 * lay.mu
        cells = np.flatnonzero(tm.region == regions.index(reg))
        D = np.array([c11, lam, c11, lam, lam, c11, lay.mu, lay.mu, lay.mu])
        if reg == "belt":
            # cylindrical system about +y: local 1 radial, 2 circumferential, 3 axial
            D[2] += lay.fibre_modulus  # D2222
            orient = {"": "SYSTEM=CYLINDRICAL\n0., -1., 0., 0., 1., 0."}
            groups = {"": cells}
        else:
            # rectangular system per element: local 1 along the meridian (the cords), local
            # 2 circumferential (CalculiX allows no extra rotation of cylindrical systems)
            D[0] += lay.fibre_modulus  # D1111
            c_xyz = xyz[hexes[cells]].mean(axis=1)
            th = np.arctan2(-c_xyz[:, 0], -c_xyz[:, 2])
            t2 = sm.meridian_tangent[tm.cell_section[cells]]
            a = np.column_stack([-t2[:, 1] * np.sin(th), t2[:, 0], -t2[:, 1] * np.cos(th)])
            b = np.column_stack([-np.cos(th), np.zeros_like(th), np.sin(th)])
            orient = {}
            groups = {}
            for k, c in enumerate(cells):
                key = str(int(c) + 1)
                groups[key] = [c]
                orient[key] = "SYSTEM=RECTANGULAR\n" + ", ".join(
                    f"{v:.10f}" for v in (*a[k], *b[k])
                )
        text.append(
            f"*MATERIAL, NAME={reg.upper()}\n*ELASTIC, TYPE=ORTHO\n"
            + ", ".join(f"{v:.8e}" for v in D[:8])
            + f"\n{D[8]:.8e}, 0.\n*DENSITY\n{lay.density}"
        )
        for key, cl in groups.items():
            es = f"E_{reg.upper()}{('_' + key) if key else ''}"
            text.append(f"*ELSET, ELSET={es}\n" + _lines(np.asarray(cl) + 1, 16))
            text.append(f"*ORIENTATION, NAME=O_{es}, {orient[key]}")
            sections.append(
                f"*SOLID SECTION, ELSET={es}, MATERIAL={reg.upper()}, ORIENTATION=O_{es}"
            )
    text += sections
    # rim: both bead faces
    s_of = sm.point_s[tm.section_point]
    rim = np.flatnonzero((s_of == 0) | (s_of == sm.n_s))
    text.append(_nset("RIM", rim).rstrip())
    text.append("*BOUNDARY\nRIM, 1, 3, 0.")
    # cavity faces
    cav = sm.point_t[tm.section_point] == 0
    faces = {k: [] for k in range(6)}
    for e, c in enumerate(hexes):
        for k, f in enumerate(_FACES):
            if np.all(cav[c[list(f)]]):
                faces[k].append(e)
    head = "\n".join(text) + "\n"
    for k, el in faces.items():
        if el:
            head += f"*ELSET, ELSET=CAV{k + 1}\n" + _lines(np.asarray(el) + 1, 16) + "\n"
    dl = "".join(f"CAV{k + 1}, P{k + 1}, {pressure_Pa:.6e}\n" for k, el in faces.items() if el)
    inc = 1.0 / max(1, int(increments))
    steps = (
        f"*STEP, NLGEOM, INC=100\n*STATIC\n{inc}, 1.0, 1e-4, {inc}\n*DLOAD\n{dl}"
        "*NODE FILE\nU\n*END STEP\n"
        f"*STEP, PERTURBATION\n*FREQUENCY\n{n_modes}\n*NODE FILE\nU\n*END STEP\n"
    )
    out: dict[str, object] = {"modal": d / f"{name}.inp", "n_nodes": xyz.shape[0], "rim": rim}
    Path(out["modal"]).write_text(head + steps)
    if matrices:
        out["matrices"] = d / f"{name}_mat.inp"
        Path(out["matrices"]).write_text(
            head + "*STEP\n*FREQUENCY, SOLVER=MATRIXSTORAGE\n*END STEP\n"
        )
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    annulus_decks(target, "annulus")
    print(f"wrote {target / 'annulus.inp'} and {target / 'annulus_mat.inp'}")
