"""The default time step: the road step and the dynamics both resolved.

``dt="auto"`` (the default of :func:`~contactsim.contact.simulate`, ``prepare_run`` and
``contactsim simulate``) is ::

    dt = min(AUTO_DT_MAX, AUTO_ROAD_STEP / V)

with ``AUTO_DT_MAX = 1e-4 s`` and ``AUTO_ROAD_STEP = 1.1 mm`` (V the travel speed, m/s).
Each contact node reads the road at intervals of ``V dt``; texture shorter than
``2 V dt`` aliases into the force spectrum. The convergence study (docs/convergence,
``benchmarks/convergence.py``: builtin:fe3d on SMA 0/11 at 80 km/h against dt = 2.5e-5 s)
measured at ``V dt`` = 2.2 mm (dt 1e-4 s) an RMS force 16.6 % high and band levels 1-14 dB
off from 100 Hz up, at ``V dt`` = 1.1 mm (dt 5e-5 s) the RMS within 0.15 % and every
1/3-octave band within 1 dB up to 1 kHz: the stated accuracy of the default. Below
40 km/h the cap of 1e-4 s (second-order accurate for the dynamics; stable to ~6e-4 s for
the shipped tyre) takes over. An explicit ``dt`` is used as given.

On a regular contact grid of spacing ``h`` (:func:`grid_auto_dt`) the default is ::

    dt = min(AUTO_DT_MAX, GRID_ROAD_STEP / V, GRID_CELLS_PER_STEP h / V)

made a whole number of cells a step (or a whole fraction of one) when the tread is
viscoelastic, with ``GRID_ROAD_STEP = 2 mm`` and ``GRID_CELLS_PER_STEP = 2``. The converged
configuration's study (docs/convergence/converged.md: 1 mm grid, viscoelastic tread, the
SMA 0/11 map, 80 km/h, 0.5 s, rolling start) measured two cells a step (dt 9e-5 s) within
0.45 dB of one cell (4.5e-5 s) in every band up to 2.5 kHz and 1 dB at 3.15 kHz; the
earlier grid study measured 2.2 mm a step (dt 1e-4 s) 5 dB off at 100 Hz, so the road step
stays at the 2 mm measured.
"""

from __future__ import annotations

import math

from .._bands import CELLS_PER_STEP_MAX, ROAD_PER_STEP_MAX_REGULAR_M

__all__ = [
    "AUTO_DT_MAX",
    "AUTO_ROAD_STEP",
    "GRID_CELLS_PER_STEP",
    "GRID_ROAD_STEP",
    "auto_dt",
    "grid_auto_dt",
    "resolve_dt",
]

#: Largest default time step, s.
AUTO_DT_MAX = 1.0e-4
#: Largest default road advance per step, m (1 dB to 1 kHz on SMA 0/11, docs/convergence).
AUTO_ROAD_STEP = 1.1e-3
#: Largest default road advance per step on a regular grid, m (measured good at 2 mm,
#: bad at 2.2 mm; module docstring): the band flags' own limit, so that the default step
#: is the coarsest one whose bands the flags still judge by their dt rule.
GRID_ROAD_STEP = ROAD_PER_STEP_MAX_REGULAR_M
#: Most grid cells of road a step under the default on a regular grid (the flags' limit).
GRID_CELLS_PER_STEP = int(CELLS_PER_STEP_MAX)


def auto_dt(speed_m_s: float) -> float:
    """The default time step at a travel speed.

    Parameters
    ----------
    speed_m_s : float
        Travel speed, m/s (>= 0).

    Returns
    -------
    float
        ``min(AUTO_DT_MAX, AUTO_ROAD_STEP / speed_m_s)``, s.
    """
    v = float(speed_m_s)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"speed must be a finite number >= 0 in m/s, got {speed_m_s!r}")
    return AUTO_DT_MAX if v * AUTO_DT_MAX <= AUTO_ROAD_STEP else AUTO_ROAD_STEP / v


def grid_auto_dt(speed_m_s: float, spacing_m: float, whole_cells: bool = True) -> float:
    """The default time step on a regular contact grid (module docstring).

    Parameters
    ----------
    speed_m_s : float
        Travel speed, m/s (>= 0).
    spacing_m : float
        Grid spacing, m (> 0).
    whole_cells : bool
        Round down to a whole number of cells a step, or a whole fraction of one (the
        viscoelastic layer reads its history at whole-cell shifts then).

    Returns
    -------
    float
        ``min(AUTO_DT_MAX, GRID_ROAD_STEP / V, GRID_CELLS_PER_STEP h / V)``, s, rounded
        as asked.
    """
    v, h = float(speed_m_s), float(spacing_m)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"grid spacing must be a finite number > 0 in m, got {spacing_m!r}")
    auto_dt(v)  # the speed's own check
    if v == 0:
        return AUTO_DT_MAX
    dt = min(AUTO_DT_MAX, GRID_ROAD_STEP / v, GRID_CELLS_PER_STEP * h / v)
    if whole_cells:
        cells = v * dt / h
        if cells >= 1.0 - 1e-12:
            dt = math.floor(cells + 1e-12) * h / v
        else:
            dt = h / (v * math.ceil(1.0 / cells - 1e-12))
    return dt


def resolve_dt(dt: float | str, speed_m_s: float) -> float:
    """``dt`` itself, or :func:`auto_dt` of the speed for ``dt="auto"``.

    Parameters
    ----------
    dt : float or "auto"
        Time step, s, or "auto".
    speed_m_s : float
        Travel speed, m/s.

    Returns
    -------
    float
        Time step, s.
    """
    if isinstance(dt, str):
        if dt != "auto":
            raise ValueError(f"dt must be a number in s or 'auto', got {dt!r}")
        return auto_dt(speed_m_s)
    return dt
