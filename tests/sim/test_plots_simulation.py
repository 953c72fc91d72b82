"""Figures of a SimResult: each function gives a Figure with labelled axes, the PNGs are written
completely (nothing temporary left), and the moving mean matches the TCSS metric."""

from __future__ import annotations

import numpy as np
import pytest

from crash_env.metrics import max_average_acceleration

pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def small_result():
    from crash_env.simulation import simulate

    return simulate("tiny", {"scenario.end_time": 0.15})


def _funcs():
    from crash_env.plots import simulation as ps

    return [getattr(ps, name) for name in ps.PLOTS.values()]


@pytest.mark.parametrize("index", range(5))
def test_each_figure_has_labelled_axes_with_units(small_result, index):
    from matplotlib.figure import Figure

    fig = _funcs()[index](small_result)
    assert isinstance(fig, Figure)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert axes
    for ax in axes:
        assert ax.get_ylabel(), f"{fig._suptitle.get_text()}: an axis without a y label"
        assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel(), ax.get_ylabel()
        if ax.get_xlabel():  # a twin axis shares the x label of its host
            assert "[" in ax.get_xlabel(), ax.get_xlabel()
    assert any(ax.get_xlabel() for ax in axes)
    assert small_result.config_name in fig._suptitle.get_text()


def test_figures_name_every_vehicle_and_interface(small_result):
    from crash_env.plots.simulation import plot_accelerations, plot_coupler_forces, plot_wheel_lift

    titles = {ax.get_title() for ax in plot_accelerations(small_result).axes if ax.get_visible()}
    assert {v.name for v in small_result.vehicles} <= titles
    titles = {ax.get_title() for ax in plot_coupler_forces(small_result).axes if ax.get_visible()}
    assert {f"coupler, {i}" for i in small_result.interfaces} | {"anti-climbers, heading"} <= titles
    labels = plot_wheel_lift(small_result).axes[0].get_legend_handles_labels()[1]
    assert {v.name for v in small_result.vehicles} <= set(labels)
    assert any(lab.startswith("limit") for lab in labels) and any(lab.startswith("flange") for lab in labels)


def test_moving_mean_peak_is_the_tcss_metric(small_result):
    from crash_env.plots.simulation import moving_mean_acceleration

    h, w = small_result.history, small_result.settings["acceleration_window_s"]
    for v in small_result.vehicles:
        _, mean = moving_mean_acceleration(h.t, h[f"{v.name}/vx"], w)
        assert np.max(np.abs(mean)) == pytest.approx(max_average_acceleration(h.t, h[f"{v.name}/vx"], w), rel=1e-12)
        # the compiled indicator works on every step, the plot on the output rate
        assert np.max(np.abs(mean)) == pytest.approx(v.indicators.acceleration, rel=0.02)
    t, m = moving_mean_acceleration(h.t[:3], h[f"{small_result.vehicles[0].name}/vx"][:3], w)
    assert t.size == m.size == 0  # shorter than the window: nothing to draw


def test_save_writes_every_png_and_nothing_else(small_result, tmp_path):
    from crash_env.plots.simulation import PLOTS, save_simulation_plots

    out = tmp_path / "new" / "plots"
    paths = save_simulation_plots(small_result, out)
    assert [p.name for p in paths] == [f"{stem}.png" for stem in PLOTS]
    assert sorted(p.name for p in out.iterdir()) == sorted(p.name for p in paths)
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000


def test_a_failed_write_leaves_nothing(small_result, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from crash_env.plots.simulation import save_simulation_plots

    def boom(self, *a, **k):  # half a file written (to a path or an open file), then the disk is full
        if hasattr(a[0], "write"):
            a[0].write(b"half")
        else:
            with open(a[0], "wb") as fh:
                fh.write(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(Figure, "savefig", boom)
    with pytest.raises(OSError, match="disk full"):
        save_simulation_plots(small_result, tmp_path)
    assert list(tmp_path.iterdir()) == []
