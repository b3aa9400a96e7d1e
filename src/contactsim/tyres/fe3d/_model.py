"""The felupe objects of one tyre: global displacement field, one nearly incompressible
solid per region, follower cavity pressure, rim constraint and the optional road.

Assembly returns the residual by item (N) and the tangent stiffness (N/m) in the global DOF
numbering (3 per point, the road's centre point last); :meth:`TyreModel.mass` the consistent
mass (kg). FElupe is imported when a model is created (the ``[fe]`` extra).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ...basis import node_angles
from ._extras import require_felupe
from ._geometry import REGIONS, TyreMesh
from ._materials import FibreNeoHooke, TyreMaterials
from ._road import RigidRoadPlane

__all__ = ["TyreModel"]


class TyreModel:
    """The felupe objects of one tyre (global field, solids, pressure, optional contact).

    Parameters
    ----------
    tm : TyreMesh
        The revolved hexahedral mesh (m).
    materials : TyreMaterials
        Materials of the regions (Pa, kg/m^3).
    pressure_Pa : float
        Inflation pressure, Pa (the follower load starts at this value; ramp it with
        ``pressure.update``).

    Raises
    ------
    MissingExtraError
        If FElupe is not installed.
    """

    def __init__(self, tm: TyreMesh, materials: TyreMaterials, pressure_Pa: float):
        fem = require_felupe()
        self.fem = fem
        self.tm = tm
        n = tm.n_points
        self.n = n
        # one extra point: the road's centre point (no cells)
        pts = np.vstack([tm.points, [[0.0, 0.0, tm.points[:, 2].min() - 0.02]]])
        self.centre = n
        self.mesh = fem.Mesh(pts, tm.cells, "hexahedron")
        self.region = fem.RegionHexahedron(self.mesh)
        if np.any(self.region.dV <= 0):
            raise RuntimeError("the revolved mesh has inverted hexahedra (negative volume)")
        self.field = fem.FieldContainer([fem.Field(self.region, dim=3)])
        theta_c = self._cell_angles()
        self.solids = []
        self.density = {}
        for k, name in enumerate(REGIONS):
            sel = tm.region == k
            if not np.any(sel):
                continue
            mat = materials[name]
            sub = fem.Mesh(pts, tm.cells[sel], "hexahedron")
            reg = fem.RegionHexahedron(sub)
            fld = fem.FieldContainer([fem.Field(reg, dim=3)])
            directions = None
            if mat.fibre_modulus:
                th = theta_c[sel]
                if name == "belt":  # circumferential: d x / d theta
                    directions = np.vstack([-np.cos(th), np.zeros_like(th), np.sin(th)])
                else:  # meridional, in the section plane
                    t2 = tm.section.meridian_tangent[tm.cell_section[sel]]
                    directions = np.vstack(
                        [-t2[:, 1] * np.sin(th), t2[:, 0], -t2[:, 1] * np.cos(th)]
                    )
            umat = FibreNeoHooke(
                mat.mu, mat.fibre_modulus, directions, compression_ratio=mat.compression_ratio
            )
            solid = fem.SolidBodyNearlyIncompressible(umat, fld, bulk=mat.bulk, density=mat.density)
            self.solids.append(solid)
            self.density[name] = mat.density
        # follower pressure on the cavity faces
        cavity = np.zeros(n + 1, dtype=bool)
        cavity[:n] = tm.section.point_t[tm.section_point] == 0
        self.region_p = fem.RegionHexahedronBoundary(self.mesh, mask=cavity, only_surface=True)
        self.field_p = fem.FieldContainer([fem.Field(self.region_p, dim=3)])
        self.pressure = fem.SolidBodyPressure(self.field_p, pressure=pressure_Pa)
        self.pressure_Pa = pressure_Pa
        self.contact = None
        # rim: both bead faces (first and last meridian station), all components
        s = tm.section.point_s[tm.section_point]
        rim = np.flatnonzero((s == 0) | (s == tm.section.n_s))
        self.rim_nodes = rim
        dof = np.arange(3 * (n + 1)).reshape(-1, 3)
        self.fixed = np.sort(np.concatenate([dof[rim].ravel(), dof[self.centre]]))
        self.free = np.setdiff1d(np.arange(3 * (n + 1)), self.fixed)

    def _cell_angles(self) -> np.ndarray:
        p = self.tm.points[self.tm.cells]  # (nc, 8, 3)
        th = node_angles(p)
        return np.angle(np.mean(np.exp(1j * th), axis=1))

    def add_contact(
        self, points: np.ndarray, multiplier: float, smoothing: float | None = 1e-5
    ) -> None:
        """A rigid, flat, frictionless road under ``points``, carried by the centre point.

        ``smoothing`` (m) > 0 selects :class:`RigidRoadPlane` (C1-regularised penalty);
        None selects felupe's ``ContactRigidPlane`` (plain penalty, whose active-set
        chatter stalled Newton at the last load step on the 0.8 deg mesh).
        """
        if smoothing is None:
            self.contact = self.fem.ContactRigidPlane(
                self.field,
                points=np.asarray(points),
                centerpoint=self.centre,
                normal=np.array([0.0, 0.0, 1.0]),
                friction=0.0,
                multiplier=float(multiplier),
            )
        else:
            self.contact = RigidRoadPlane(
                self.field, points, self.centre, float(multiplier), float(smoothing)
            )

    @property
    def items(self):
        """The assembled items: solids, pressure and (when added) the road."""
        out = [*self.solids, self.pressure]
        if self.contact is not None:
            out.append(self.contact)
        return out

    def assemble(self, matrix: bool = True, items=None):
        """Residual (by item) and tangent of the current state (global DOF numbering)."""
        items = self.items if items is None else items
        shape = (3 * (self.n + 1),)
        parts = []
        for item in items:
            item.field.link(self.field)
            r = item.assemble.vector(field=item.field)
            if item.assemble.multiplier is not None:
                r = r * item.assemble.multiplier
            parts.append(np.asarray(r.toarray()).ravel()[: shape[0]])
        K = None
        if matrix:
            K = sp.csr_matrix((shape[0], shape[0]))
            for item in items:
                Ki = item.assemble.matrix()
                if item.assemble.multiplier is not None:
                    Ki = Ki * item.assemble.multiplier
                K = K + Ki.tocsr()[: shape[0], : shape[0]]
        return parts, K

    def mass(self) -> sp.csr_matrix:
        """Consistent mass of the solids, kg (global DOF numbering)."""
        M = sp.csr_matrix((3 * (self.n + 1), 3 * (self.n + 1)))
        for solid in self.solids:
            solid.field.link(self.field)
            M = M + solid.assemble.mass().tocsr()
        return M

    @property
    def u(self) -> np.ndarray:
        """The displacement field's values, (n_points + 1, 3) m (a view: writable)."""
        return self.field[0].values
