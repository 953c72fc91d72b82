"""Force-displacement characteristics of every crash-energy device (like the paper's Fig. 5):
each curve is driven through a load, unload and reload path by the same kernels the
simulation uses."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import atomic_write
from . import require_matplotlib

__all__ = ["plot_devices", "device_paths"]


def _path(points, n=400):
    """Piecewise-linear displacement path through ``points`` [m], n samples per leg."""
    out = [np.linspace(a, b, n) for a, b in zip(points[:-1], points[1:])]
    return np.concatenate(out)


def device_paths(config) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(displacement [m], force [N]) of each device over a load-unload-reload path."""
    from ..core import devices as cd
    from ..model import car_ends as ce
    from ..model import devices as md

    dp = md.device_params(config)
    out = {}
    d = config.devices
    for name, p, c in (("heading coupler", dp.heading_coupler, d.heading_coupler),
                       ("intermediate coupler", dp.intermediate_coupler, d.intermediate_coupler)):
        s = md.new_coupler_state()
        xov = p[cd.CP_XOV]
        tab, nt = md.curve_table(c.collapse_tube.curve)  # a tabulated tube (docs/model.md 6a), or none
        x = _path([0.0, 0.5 * xov, 0.5 * xov - 0.12, 0.8 * xov, 0.8 * xov - 0.12, xov + 0.3])
        buf, nb = md.buffer_table(c)  # a tabulated buffer (docs/model.md 6a), or none
        f = np.array([cd.coupler_force(p, tab, nt, buf, nb, s, xi) for xi in x])
        out[name] = (x, f)
    ac = config.devices.anti_climber
    p = dp.anti_climber
    s = md.new_anti_climber_state()
    tab, nt = md.curve_table(ac.curve)
    du = ac.steady_force / ac.contact_stiffness if ac.curve is None else 0.0  # a curve's stroke is all of it
    top = du + ac.stroke
    x = _path([0.0, du + 0.5 * ac.stroke, 0.5 * du, du + 0.8 * ac.stroke, 0.5 * ac.stroke, top + (0.02 if nt == 0 else 0.0)])
    out["anti-climber"] = (x, np.array([cd.anti_climber_force(p, tab, nt, s, xi, 1.0) for xi in x]))
    st = dp.stops
    x = _path([-3 * st.secondary_lateral_clearance, 3 * st.secondary_lateral_clearance])
    out["secondary lateral stop"] = (
        x,
        np.array([cd.stop_force(st.stiffness, st.secondary_lateral_clearance, st.secondary_lateral_clearance, xi) for xi in x]),
    )
    for kind in ("cab", "intermediate"):
        it = ce.car_end_interface(config.car_ends, kind)
        tab, nt = md.curve_table(getattr(config.car_ends, kind).curve, 2.0)  # the pair of ends in series
        n = it.section.shape[0]
        s = ce.new_car_end_state()
        scratch = ce.new_car_end_scratch(n, n)
        res = np.zeros(cd.CAR_END_NOUT)
        x = _path([0.0, 0.15, 0.10, 0.30, 0.25, 0.4])
        f = np.empty_like(x)
        v0 = config.scenario.impact_speed
        for i, xi in enumerate(x):
            cd.car_end_contact(it.params, tab, nt, it.section, n, it.section, n, 0.0, 0.0, xi, v0, 0.0, 0.0, s,
                               scratch, res)
            f[i] = res[cd.EO_P]
        out[f"{kind} car end"] = (x, f)
    return out


def plot_devices(config, path) -> Path:
    """Draw every device's force against displacement (load, unload, reload) into ``path``.

    Written atomically (temporary file in the same folder, then os.replace). Returns the path.
    """
    require_matplotlib()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    curves = device_paths(config)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, (name, (x, f)) in zip(axes.flat, curves.items()):
        ax.plot(x * 1e3, f / 1e6, lw=1.4)
        ax.set_title(name)
        ax.set_xlabel("displacement [mm]")
        ax.set_ylabel("force [MN]")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(curves):]:
        ax.set_visible(False)
    fig.suptitle(f"{config.name}: device characteristics, load - unload - reload (compression +)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        atomic_write(path, lambda fh: fig.savefig(fh, dpi=110, format=(path.suffix.lstrip(".") or "png")))
    finally:
        plt.close(fig)
    return path
