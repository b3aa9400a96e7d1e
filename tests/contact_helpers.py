"""Small roads and oracles shared by the contact tests (independent of the engine code)."""

import numpy as np
import scipy.linalg as sla


class Flat:
    """Flat road, unbounded."""

    xi_range = (-np.inf, np.inf)
    name = "flat"

    def height(self, xi, y):
        return np.zeros(np.broadcast(xi, y).shape)


class Cosine:
    """h = amp cos(2 pi xi / wavelength), bounded to ``xi_range`` if given."""

    def __init__(self, amp, wavelength, xi_range=(-np.inf, np.inf)):
        self.amp, self.wavelength, self.xi_range = amp, wavelength, xi_range
        self.name = f"cos{amp:g}"

    def height(self, xi, y):
        xi = np.asarray(xi, dtype=float)
        return self.amp * np.cos(2 * np.pi * xi / self.wavelength) + 0 * np.asarray(y)


class Table:
    """Sampled 1-D profile with linear interpolation, finite extent."""

    def __init__(self, x, z):
        self.x, self.z = np.asarray(x, float), np.asarray(z, float)
        self.xi_range = (float(self.x[0]), float(self.x[-1]))
        self.name = "table"

    def height(self, xi, y):
        return np.interp(np.asarray(xi, float), self.x, self.z) + 0 * np.asarray(y)


def foh_response(modal, df, dt):
    """Displacements u_n (nt, nc) of the modal ODE started at rest, driven by the force
    df (nt, nc) linear within each step: exact discretisation by an augmented matrix
    exponential (Van Loan), independent of the pole factorisation."""
    M, Nf = modal.state_matrices()
    ns, nc = M.shape[0], Nf.shape[1]
    big = np.zeros((ns + 2 * nc, ns + 2 * nc))
    big[:ns, :ns] = M * dt
    big[:ns, ns : ns + nc] = Nf * dt
    big[ns : ns + nc, ns + nc :] = np.eye(nc)
    ex = sla.expm(big)
    Phi, G0, G1 = ex[:ns, :ns], ex[:ns, ns : ns + nc], ex[:ns, ns + nc :]
    # y_{n+1} = Phi y_n + G0 f_n + G1 (f_{n+1} - f_n)
    y = np.zeros(ns)
    n_modes = modal.Kt.shape[0]
    out = np.zeros((df.shape[0], nc))
    for n in range(df.shape[0] - 1):
        y = Phi @ y + G0 @ df[n] + G1 @ (df[n + 1] - df[n])
        out[n + 1] = modal.phi @ y[n_modes:]
    return out
