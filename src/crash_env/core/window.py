"""The 30 ms maximum average acceleration (paper Eq. 24's acceleration indicator, EN 15227;
docs/model.md section 10), at the step rate of the time loop.

The mean acceleration over a window of ``win`` steps ending at step n is
``|v_n - v_(n-win)| / (win dt)``: exact for any integrator (no filtering), from the velocity
alone. The loop keeps the last ``win + 1`` velocities of each carbody in a ring buffer and the
largest mean seen; :func:`window_mean` is that one update, :func:`max_window_mean` drives it over
a whole sampled series (the tests' analytic cases).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

__all__ = ["window_mean", "max_window_mean"]


@jit(inline=True)
def window_mean(ring, n, value, win, dt):
    """Store sample ``n`` (``value``) in ``ring`` ((win + 1,)) and return the mean rate over the
    window ending there, |value - sample (n - win)| / (win dt); 0.0 while n < win (no full window yet)."""
    ring[n % (win + 1)] = value
    if n >= win:
        return abs(value - ring[(n - win) % (win + 1)]) / (win * dt)
    return 0.0


@jit
def max_window_mean(values, win, dt):
    """Largest :func:`window_mean` over the series ``values`` (n,) sampled every ``dt`` [s]
    (velocity [m/s] -> acceleration [m/s^2]); 0.0 when it is shorter than a window."""
    ring = np.zeros(win + 1)
    best = 0.0
    for n in range(values.shape[0]):
        m = window_mean(ring, n, values[n], win, dt)
        if m > best:
            best = m
    return best
