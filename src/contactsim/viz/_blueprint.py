"""The default Rerun layout of a contactsim run."""

from __future__ import annotations

__all__ = ["default_blueprint"]


def default_blueprint(
    displacement: list[str] | None = None, *, tyre: bool = False, campbell: bool = False
) -> rerun.blueprint.Blueprint:  # noqa: F821
    """Default viewer layout for :func:`contactsim.viz.log_result`.

    Left: the 3D scene (contact patch points and force arrows, road strip, tyre surface).
    Right: time-series panels of the total force (N), the force centroid x and y (m), the
    chosen node displacements (m) and the contact area (m^2). Below, when a tyre was
    given: the eigenfrequency-vs-speed (Campbell) diagram and the run information.
    The time panel shows the ``time`` timeline (simulated seconds).

    Parameters
    ----------
    displacement : list of str, optional
        Labels of the ``/displacement/<label>`` series (all are shown in one panel).
    tyre, campbell : bool
        Whether ``/tyre/surface`` and the ``/campbell`` entities were logged.

    Returns
    -------
    rerun.blueprint.Blueprint
    """
    import rerun.blueprint as rrb

    scene = ["/patch/**", "/road/**"] + (["/tyre/**"] if tyre else [])
    view3d = rrb.Spatial3DView(name="Contact patch (vehicle frame, m)", origin="/", contents=scene)
    plots = [
        rrb.TimeSeriesView(name="Total force [N]", origin="/forces/total"),
        rrb.TimeSeriesView(name="Force centroid [m]", origin="/forces/centroid"),
    ]
    if displacement:
        plots.append(rrb.TimeSeriesView(name="Node displacement u_z [m]", origin="/displacement"))
    plots.append(rrb.TimeSeriesView(name="Contact area [m^2]", origin="/contact/area"))
    top = rrb.Horizontal(view3d, rrb.Vertical(*plots), column_shares=[3, 2])
    bottom = []
    if campbell:
        bottom.append(
            rrb.Spatial2DView(
                name="Eigenfrequency vs speed (Campbell)",
                origin="/campbell",
                contents="/campbell/diagram",
            )
        )
    bottom.append(rrb.TextDocumentView(name="Run", origin="/info"))
    root = rrb.Vertical(top, rrb.Horizontal(*bottom), row_shares=[3, 1])
    return rrb.Blueprint(root, rrb.TimePanel(timeline="time"), collapse_panels=False)
