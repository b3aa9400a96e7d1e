"""A viscoelastic tread layer: a Prony series in creep-compliance form, its fit to a
compound's complex modulus and its exact time stepping (docs/tread.md).

Model
-----
Creep compliance of the rubber (uniaxial, 1/Pa), a spring in series with ``K`` Kelvin-Voigt
elements (retardation times ``tau_k``)::

    J(t) = J0 + sum_k J_k (1 - exp(-t / tau_k)),     J0, J_k >= 0

``J0`` is the instantaneous (glassy side) compliance and ``J(inf) = J0 + sum_k J_k`` the
relaxed (static) one. Its complex compliance and modulus (time factor ``exp(i w t)``,
``E* = E' + i E''``, ``tan delta = E'' / E'``)::

    J*(w) = J0 + sum_k J_k / (1 + i w tau_k),        E*(w) = 1 / J*(w)

Layer
-----
The grid's tread layer (:class:`._fft_layer.FFTLayer`) is an elastic layer whose influence
on a fixed Poisson's ratio scales as ``1 / E``: ``C_layer = C_unit / E`` with ``C_unit`` the
layer of unit modulus. By the correspondence principle (a constant nu, here nu = 0.5, the
incompressible rubber; the cells fixed in the material) the viscoelastic layer's
displacement is the hereditary integral of each cell's force ``f(t)`` (N)::

    u(t) = C_unit e(t),     e(t) = int_{-inf}^{t} J(t - s) df(s)

with ``e`` (N/Pa = m^2) the cell's "compliance-weighted force". Written with the internal
variables of the Kelvin elements, ``e = J0 f + sum_k q_k`` and::

    tau_k dq_k/dt + q_k = J_k f(t)

Exact step (exponential integrator, first-order hold of the force)
------------------------------------------------------------------
Over a step ``[t_n, t_n + dt]`` take the force linear, ``f(t_n + s) = f_n + (f_{n+1} -
f_n) s / dt``. The ODE of each element then integrates exactly (variation of constants,
``x_k = dt / tau_k``, ``a_k = exp(-x_k)``)::

    q_k(n+1) = a_k q_k(n) + J_k (b0_k f_n + b1_k f_{n+1})

    b1_k = 1 - (1 - a_k) / x_k,      b0_k = (1 - a_k) / x_k - a_k

(``b0_k + b1_k = 1 - a_k``: a constant force relaxes each element towards ``J_k f``; both
tend to ``x_k / 2`` for ``dt << tau_k``, the trapezoidal rule, and ``b1_k -> 1``,
``b0_k -> 0`` for ``dt >> tau_k``, an element that follows the force at once). So::

    e_{n+1} = J_eff f_{n+1} + h_n,     J_eff = J0 + sum_k J_k b1_k,
                                       h_n   = sum_k (a_k q_k(n) + J_k b0_k f_n)

``J_eff`` is the layer's instantaneous compliance over the step and ``h_n`` its history,
known before the step. Per step the layer's displacement is ``C_unit (J_eff f_{n+1} + h_n)``:
the step's LCP sees the elastic layer of modulus ``1 / J_eff`` (``FFTLayer(E = 1 /
J_eff)``) and the history enters the gap predictor as ``C_unit h_n`` (one layer product
outside the LCP). After the LCP the internal variables update with the step's forces.
The recursion is exact (to round-off) for a force that is linear over each step, so a
step load gives the creep curve exactly and a harmonic force the complex compliance to
``O((w dt)^2)`` (tests/test_viscoelastic.py).

Static start and advection
--------------------------
A run started from static equilibrium has rubber that was at rest under its load long
enough to be fully relaxed: the static contact uses ``J(inf)`` and the internal
variables start at their equilibrium ``q_k = J_k f_static`` (then ``e = J(inf) f``, and a
constant force stays there: ``h = (J(inf) - J_eff) f``). On the rolling tyre the rubber
moves through the vehicle-fixed grid with the road (``V dt`` towards -x per step, as the
LCP's warm start), so the internal variables and the last forces are carried with it, on a
material lattice that the grid reads by interpolation (:class:`GridLayer`); rubber entering
the grid ahead of the patch carries no history (the previous revolution's load on terms
slower than a revolution, about 80 ms at 80 km/h with a 7 % contact duty, is neglected).
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..options import TREAD_COMPOUNDS, TREAD_SPREADS

__all__ = [
    "COMPOUNDS",
    "GridLayer",
    "LayerState",
    "SPREADS",
    "PronySeries",
    "PronyStep",
    "compound_data",
    "fit_prony",
    "tread_prony",
]

#: the compounds shipped as package data (``contactsim/data/tread/<name>.json``)
COMPOUNDS = TREAD_COMPOUNDS
#: the parameter sets of a compound: the spread of the published ranges
SPREADS = TREAD_SPREADS


@dataclass(frozen=True, eq=False)
class PronySeries:
    """Creep compliance ``J(t) = J0 + sum_k J_k (1 - exp(-t / tau_k))`` (1/Pa, s).

    Parameters
    ----------
    J0 : float
        Instantaneous compliance, 1/Pa (>= 0).
    J : (K,) array
        Retardation strengths, 1/Pa (>= 0).
    tau : (K,) array
        Retardation times, s (> 0).
    """

    J0: float
    J: np.ndarray
    tau: np.ndarray

    def __post_init__(self) -> None:
        J = np.atleast_1d(np.asarray(self.J, dtype=float))
        tau = np.atleast_1d(np.asarray(self.tau, dtype=float))
        if J.shape != tau.shape or J.ndim != 1:
            raise ValueError(
                f"J and tau must be (K,) arrays of one length, got {J.shape}, {tau.shape}"
            )
        if not (np.all(np.isfinite(J)) and np.all(J >= 0)):
            raise ValueError("the retardation strengths J_k must be finite and >= 0 (1/Pa)")
        if not (np.all(np.isfinite(tau)) and np.all(tau > 0)):
            raise ValueError("the retardation times tau_k must be finite and > 0 (s)")
        J0 = float(self.J0)
        if not (np.isfinite(J0) and J0 >= 0):
            raise ValueError(f"the instantaneous compliance J0 must be finite and >= 0, got {J0}")
        if J0 + float(J.sum()) <= 0:
            raise ValueError("the relaxed compliance J0 + sum J_k must be > 0 (1/Pa)")
        object.__setattr__(self, "J0", J0)
        object.__setattr__(self, "J", J)
        object.__setattr__(self, "tau", tau)

    @property
    def relaxed(self) -> float:
        """The relaxed (long-time, static) compliance ``J(inf) = J0 + sum_k J_k``, 1/Pa."""
        return self.J0 + float(self.J.sum())

    def creep(self, t: ArrayLike) -> np.ndarray:
        """The creep compliance ``J(t)`` (1/Pa) at the times ``t >= 0`` (s)."""
        t = np.asarray(t, dtype=float)
        return self.J0 + (self.J * -np.expm1(-t[..., None] / self.tau)).sum(axis=-1)

    def compliance(self, omega: ArrayLike) -> np.ndarray:
        """The complex compliance ``J*(w) = J0 + sum_k J_k / (1 + i w tau_k)`` (1/Pa) at the
        angular frequencies ``omega`` (rad/s); ``J* = J' - i J''``."""
        w = np.asarray(omega, dtype=float)
        return self.J0 + (self.J / (1.0 + 1j * w[..., None] * self.tau)).sum(axis=-1)

    def modulus(self, omega: ArrayLike) -> np.ndarray:
        """The complex modulus ``E*(w) = 1 / J*(w) = E' + i E''`` (Pa)."""
        return 1.0 / self.compliance(omega)

    def step(self, dt: float) -> PronyStep:
        """The exact first-order-hold step of length ``dt`` (s) (module docstring)."""
        return PronyStep(self, dt)

    def to_dict(self) -> dict[str, Any]:
        """``{"J0_1_Pa", "J_1_Pa", "tau_s"}``, JSON-safe."""
        return {"J0_1_Pa": self.J0, "J_1_Pa": self.J.tolist(), "tau_s": self.tau.tolist()}


def _hold_weights(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``a = exp(-x)``, ``b0 = (1 - a) / x - a`` and ``b1 = 1 - (1 - a) / x`` for ``x > 0``,
    by their Taylor series below x = 0.1 (no cancellation: ``b0, b1 ~ x / 2``):
    ``b1 = sum_{n>=1} (-1)^(n+1) x^n / (n+1)!``, ``b0 = sum_{n>=1} (-1)^(n+1) n x^n /
    (n+1)!`` (twelve terms: the rest below 13 x^13 / 14!, 1e-23 relative to x / 2)."""
    x = np.asarray(x, dtype=float)
    a = np.exp(-x)
    p = np.empty_like(x)
    big = x >= 0.1
    p[big] = -np.expm1(-x[big]) / x[big]  # (1 - a) / x
    b1 = 1.0 - p
    b0 = p - a
    xs = x[~big]
    s0 = np.zeros_like(xs)
    s1 = np.zeros_like(xs)
    term = np.ones_like(xs)
    for n in range(1, 13):
        term = term * xs / (n + 1)  # x^n / (n+1)!
        sign = 1.0 if n % 2 else -1.0
        s1 += sign * term
        s0 += sign * n * term
    b1[~big], b0[~big] = s1, s0
    return a, b0, b1


class PronyStep:
    """The exact step of a :class:`PronySeries` over ``dt`` with the force held linear.

    Per cell (any array shape ``(n,)``) the state is the internal variables ``q`` (K, n)
    (units of compliance x force, m^2) and the last force ``f`` (N). Per step:
    ``e_{n+1} = J_eff f_{n+1} + history(q, f_n)``, then :meth:`update`.

    Attributes
    ----------
    a, b0, b1 : (K,) arrays
        ``exp(-dt / tau_k)`` and the hold weights (module docstring).
    J_eff : float
        Instantaneous compliance of the step, 1/Pa.
    """

    def __init__(self, series: PronySeries, dt: float) -> None:
        dt = float(dt)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"the time step must be finite and > 0 (s), got {dt}")
        self.series, self.dt = series, dt
        self.a, self.b0, self.b1 = _hold_weights(dt / series.tau)
        self.J_eff = series.J0 + float(series.J @ self.b1)
        self._Jb0 = series.J * self.b0
        self._Jb1 = series.J * self.b1
        self._jb0_sum = float(self._Jb0.sum())

    def relaxed_state(self, f: ArrayLike) -> np.ndarray:
        """The internal variables in equilibrium under the constant force ``f``:
        ``q_k = J_k f`` (K, n)."""
        f = np.asarray(f)
        return self.series.J[:, None] * f[None, :]

    def zero_state(self, n: int) -> np.ndarray:
        """Internal variables of unloaded, relaxed rubber (K, n)."""
        return np.zeros((self.series.J.size, int(n)))

    def history(self, q: np.ndarray, f_prev: np.ndarray) -> np.ndarray:
        """``h_n = sum_k (a_k q_k + J_k b0_k f_n)`` (n,): the step's displacement minus
        ``J_eff f_{n+1}``, in units of compliance x force."""
        return self.a @ q + self._jb0_sum * f_prev

    def update(self, q: np.ndarray, f_prev: np.ndarray, f: np.ndarray) -> np.ndarray:
        """The internal variables after the step, ``a_k q_k + J_k (b0_k f_n + b1_k
        f_{n+1})`` (a new (K, n) array)."""
        return (self.a[:, None] * q + self._Jb0[:, None] * f_prev[None, :]
                + self._Jb1[:, None] * f[None, :])  # fmt: skip

    def strain(self, q: np.ndarray, f: np.ndarray) -> np.ndarray:
        """``e = J0 f + sum_k q_k`` (n,) of the state after a step (equals ``J_eff f +
        h`` of that step)."""
        return self.series.J0 * f + q.sum(axis=0)


# --------------------------------------------------------------------------- the fit
#: the default retardation times: two per decade, 1 / (2 pi f) for f = 30 kHz .. 0.3 Hz
DEFAULT_TAUS = 1.0 / (2.0 * np.pi * 3.0e4 * 10.0 ** (-0.5 * np.arange(11)))


def fit_prony(
    freq_hz: ArrayLike,
    E_storage: ArrayLike,
    E_loss: ArrayLike,
    *,
    static_modulus: float,
    taus: ArrayLike | None = None,
    static_weight: float = 1e3,
) -> PronySeries:
    """Fit a :class:`PronySeries` to a complex modulus by non-negative least squares.

    The unknowns are ``J0`` and the ``J_k`` on fixed retardation times (the model is linear
    in them). Each data point gives two rows, the real and imaginary parts of the
    compliance ``J* = 1 / E*`` relative to the data's own (``(J'_fit - J') / J'`` and
    ``(J''_fit - J'') / J''``, so the storage modulus and the loss factor are fitted to
    relative accuracy); one heavily weighted row pins the relaxed compliance
    ``J0 + sum J_k = 1 / static_modulus``.

    Parameters
    ----------
    freq_hz, E_storage, E_loss : (m,) arrays
        Frequencies (Hz) and the storage and loss moduli there (Pa).
    static_modulus : float
        The static modulus the relaxed compliance is pinned to, Pa.
    taus : (K,) array, optional
        Retardation times, s (default :data:`DEFAULT_TAUS`, two per decade from
        1 / (2 pi 30 kHz) to 1 / (2 pi 0.3 Hz)).
    static_weight : float
        Weight of the static row against the data rows (default 1e3).
    """
    from scipy.optimize import nnls

    f = np.asarray(freq_hz, dtype=float)
    Es = np.asarray(E_storage, dtype=float)
    El = np.asarray(E_loss, dtype=float)
    if not (f.shape == Es.shape == El.shape and f.ndim == 1 and f.size >= 2):
        raise ValueError("freq_hz, E_storage and E_loss must be (m,) arrays, m >= 2")
    if not (np.all(f > 0) and np.all(Es > 0) and np.all(El > 0)):
        raise ValueError("frequencies and moduli must be > 0")
    if not (np.isfinite(static_modulus) and static_modulus > 0):
        raise ValueError(f"static_modulus must be > 0 (Pa), got {static_modulus}")
    tau = DEFAULT_TAUS if taus is None else np.asarray(taus, dtype=float)
    w = 2.0 * np.pi * f
    Jd = 1.0 / (Es + 1j * El)
    Jr, Ji = Jd.real, -Jd.imag
    wt = w[:, None] * tau[None, :]
    A_re = np.column_stack([np.ones_like(w), 1.0 / (1.0 + wt**2)])
    A_im = np.column_stack([np.zeros_like(w), wt / (1.0 + wt**2)])
    scale = 1.0 / float(static_modulus)  # unknowns in units of the static compliance
    A = np.vstack(
        [
            A_re * scale / Jr[:, None],
            A_im * scale / Ji[:, None],
            np.full((1, tau.size + 1), static_weight),
        ]
    )
    b = np.concatenate([np.ones(w.size), np.ones(w.size), [static_weight]])
    x, _ = nnls(A, b, maxiter=50 * A.shape[1])
    # the static row holds the relaxed compliance to about 1e-13: make it exact (to
    # round-off), so a set's static start is that of the elastic layer of its modulus
    x = x * (1.0 / x.sum())
    x = x * scale
    return PronySeries(J0=float(x[0]), J=x[1:], tau=tau)


# --------------------------------------------------------------------------- the grid
@dataclass(eq=False)
class LayerState:
    """The viscoelastic layer's state on a material lattice: the internal variables ``q``
    (K, n) and the last forces ``f`` (n,) of the rubber points that sit ``phi`` grid
    spacings (0 <= phi < 1) towards +x of the grid's candidates (:class:`GridLayer`)."""

    q: np.ndarray
    f: np.ndarray
    phi: float = 0.0

    def copy(self) -> LayerState:
        return LayerState(self.q.copy(), self.f.copy(), self.phi)


class GridLayer:
    """The viscoelastic layer on a regular grid: a :class:`PronyStep` and the elastic
    :class:`._fft_layer.FFTLayer` of the step's instantaneous modulus ``1 / J_eff`` (the
    one the step's LCP sees), on the candidates of a :class:`._fine_grid.FineGrid`.

    The layer of unit modulus is that layer scaled, ``C_unit x = C_step (x / J_eff)``, so
    the history costs one product of the step's own layer per step.

    Advection. The rubber moves with the road, ``V dt`` (``cells`` grid spacings) towards
    -x per step. Its state lives on a material lattice, the grid's candidates offset by
    ``phi`` spacings towards +x: each step ``phi`` decreases by ``cells``, and each time it
    passes below 0 the lattice is relabelled by one whole column (an exact shift; the
    column entering at +x is fresh, unloaded rubber) and ``phi`` gains 1. The grid reads
    the lattice by linear interpolation between columns and the lattice the grid's forces
    likewise, once each per step, so the interpolation smooths the history once instead of
    diffusing it step after step (shifting the state itself by a fraction of a cell each
    step would blur it by ``sqrt(n phi (1 - phi))`` cells after n steps: about 5 cells over
    the patch at 2 mm and 80 km/h).
    """

    def __init__(self, step: PronyStep, layer: Any, grid: Any) -> None:
        self.step, self.layer, self.grid = step, layer, grid
        self._inv = 1.0 / step.J_eff

    def relaxed_state(self, f: np.ndarray) -> LayerState:
        """Rubber at rest under the forces ``f`` long enough: ``q_k = J_k f``, on the
        lattice of the grid itself (``phi = 0``)."""
        f = np.asarray(f, dtype=float)
        return LayerState(self.step.relaxed_state(f), f.copy(), 0.0)

    def advance(self, s: LayerState, cells: float) -> LayerState:
        """The state after the rubber moved ``cells`` spacings towards -x (a new state)."""
        phi, q, f = s.phi - float(cells), s.q, s.f
        while phi < 0.0:  # relabel by one column: the value at x + h, exact
            phi += 1.0
            q = self.grid.shift_columns(q, 1) if q.size else q  # all K fields in one gather
            f = self.grid.shift_columns(f, 1)
        return LayerState(q, f, phi)

    def _to_grid(self, v: np.ndarray, phi: float) -> np.ndarray:
        """Lattice values at the grid's candidates: at ``x - phi h`` of the lattice."""
        return v if phi == 0.0 else self.grid.shift_x(v, -phi)

    def history_displacement(self, s: LayerState) -> np.ndarray:
        """``C_unit h_n`` (m) on the candidates: the step's displacement before its
        forces (module docstring)."""
        h = self._to_grid(self.step.history(s.q, s.f), s.phi)
        return self.layer.apply_masked(h * self._inv, self.grid.mask)

    def update(self, s: LayerState, f: np.ndarray) -> LayerState:
        """The state after the step's forces ``f`` (N, on the candidates): the lattice's
        forces read at ``x + phi h`` and :meth:`PronyStep.update`."""
        fl = f if s.phi == 0.0 else self.grid.shift_x(f, s.phi)
        return LayerState(self.step.update(s.q, s.f, fl), fl, s.phi)

    def displacement(self, s: LayerState, f: np.ndarray) -> np.ndarray:
        """The layer's compression ``C_unit (J0 f + sum_k q_k)`` (m) after a step."""
        e = self.step.series.J0 * f + self._to_grid(s.q.sum(axis=0), s.phi)
        return self.layer.apply_masked(e * self._inv, self.grid.mask)


# --------------------------------------------------------------------------- the data
def compound_data(name: str) -> dict[str, Any]:
    """The package data of a tread compound (``contactsim/data/tread/<name>.json``): its
    sources, conditions, model, parameter sets and the tabulated moduli."""
    if name not in COMPOUNDS:
        raise ValueError(f"unknown tread compound {name!r}: use one of {', '.join(COMPOUNDS)}")
    return copy.deepcopy(_load(name))


@cache
def _load(name: str) -> dict[str, Any]:
    path = resources.files("contactsim") / "data" / "tread" / f"{name}.json"
    return json.loads(path.read_text(encoding="utf-8"))


@cache
def tread_prony(compound: str, spread: str = "nominal") -> PronySeries:
    """The Prony series of a compound's parameter set, fitted to its tabulated complex
    modulus (10 Hz - 10 kHz) with the relaxed compliance pinned to its static modulus
    (:func:`fit_prony`)."""
    if spread not in SPREADS:
        raise ValueError(f"unknown tread spread {spread!r}: use one of {', '.join(SPREADS)}")
    d = compound_data(compound)
    s = d["sets"][spread]
    tab = d["table"]
    return fit_prony(
        tab["f_Hz"],
        s["E_storage_Pa"],
        s["E_loss_Pa"],
        static_modulus=float(s["E_static_Pa"]),
    )
