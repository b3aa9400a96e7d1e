"""Kept for ``from contactsim.viz._plots_core import ...``; the figures live in ``_plots``."""

from ._plots import plot_campbell, plot_green

__all__ = ["plot_green", "plot_campbell"]
