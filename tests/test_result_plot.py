"""``run.png`` (viz.plot_result): readable traces for long runs and the spectrum panel."""

from types import SimpleNamespace

import numpy as np
import pytest

from contactsim.viz import plot_result
from contactsim.viz._result_plot import trace_envelope


def test_trace_envelope_matches_a_direct_reduction():
    rng = np.random.default_rng(3)
    t = np.arange(10_007) * 1e-4
    y = rng.normal(size=t.size)
    y[100:300] = np.nan  # a gap, e.g. a centroid without contact
    tm, lo, hi, mean = trace_envelope(t, y, 500)
    edges = np.unique(np.linspace(0, t.size, 501).astype(int))
    assert tm.size == edges.size - 1 == 500
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        seg = y[a:b][np.isfinite(y[a:b])]
        if seg.size == 0:
            assert np.isnan(lo[k]) and np.isnan(hi[k]) and np.isnan(mean[k])
            continue
        assert (lo[k], hi[k]) == (seg.min(), seg.max())
        assert mean[k] == pytest.approx(seg.mean(), rel=1e-12, abs=1e-12)
        assert tm[k] == pytest.approx(0.5 * (t[a] + t[b - 1]))
    assert np.isnan(lo[6:14]).sum() > 0, "all-NaN columns stay NaN"
    # fewer samples than columns: every sample is its own column
    tm, lo, hi, _ = trace_envelope(t[:7], y[:7], 500)
    np.testing.assert_array_equal(lo, y[:7])
    np.testing.assert_array_equal(hi, y[:7])


def _fake(n, nc=5):
    t = np.arange(n + 1) * 1e-4
    force = 2750 + 300 * np.sin(2 * np.pi * 800 * t)
    return SimpleNamespace(
        t=t,
        total_force=force,
        contact_area=np.full(t.size, 7e-3),
        centroid=np.zeros((t.size, 2)),
        node_xy=np.column_stack([np.linspace(-0.05, 0.05, nc), np.zeros(nc)]),
        node_force=np.tile(force[:, None] / nc, (1, nc)),
        params={"tyre": "t", "road": "r", "speed_kmh": 80.0},
        interrupted=False,
    )


@pytest.mark.parametrize("n, enveloped", [(500, False), (20_000, True)])
def test_long_runs_plot_an_envelope_and_the_spectrum_panel(n, enveloped):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import PolyCollection

    centres = 10 ** (np.arange(20, 36) / 10)
    level = np.linspace(10, 40, centres.size)
    level[3] = -np.inf  # a band with no power is left out
    fig = plot_result(_fake(n), spectrum=(centres, level))
    ax_f, ax_a, ax_c, ax_m, ax_s = fig.axes[:5]
    for ax in (ax_f, ax_a, ax_c):
        polys = [c for c in ax.collections if isinstance(c, PolyCollection)]
        line_points = max(len(line.get_xdata()) for line in ax.get_lines())
        if enveloped:
            assert polys and line_points < n / 10, "min/max envelope + column mean"
        else:
            assert not polys and line_points == n + 1, "every sample drawn"
    assert len(ax_s.patches) == centres.size - 1
    assert ax_s.get_xscale() == "log" and "dB re 1 N" in ax_s.get_ylabel()
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_spectrum_panel_says_when_no_band_is_resolved():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plot_result(_fake(50), spectrum=(np.empty(0), np.empty(0)))
    assert any("no band resolved" in t.get_text() for t in fig.axes[4].texts)
    plt.close(fig)


def test_spectrum_panel_draws_the_converged_bands_apart():
    """With the bands' flags: the converged bands solid, the others hatched and grey, a
    legend naming both; the bars are the same bands either way."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    centres = 10 ** (np.arange(16, 26) / 10)
    level = np.linspace(0, 30, centres.size)
    converged = centres < 300.0
    fig = plot_result(_fake(500), spectrum=(centres, level), converged=converged)
    ax_s = fig.axes[4]
    bars = ax_s.patches
    assert len(bars) == centres.size
    hatched = [b for b in bars if b.get_hatch()]
    assert len(hatched) == int((~converged).sum()) and 0 < len(hatched) < len(bars)
    labels = [t.get_text() for t in ax_s.get_legend().get_texts()]
    assert any(lb.startswith("converged") for lb in labels)
    assert any(lb.startswith("not converged") for lb in labels)
    plt.close(fig)
