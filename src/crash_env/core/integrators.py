"""Explicit two-step integration (Zhai 1996; docs/model.md section 9, docs/references.md 1.2-1.5).

Zhai's method, with a diagonal mass matrix (no linear solve)::

    x_{n+1} = x_n + v_n dt + (1/2 + psi) a_n dt^2 - psi a_{n-1} dt^2
    v_{n+1} = v_n + (1 + phi) a_n dt - phi a_{n-1} dt
    a_{n+1} = M^-1 F(x_{n+1}, v_{n+1}, t_{n+1})

The first step uses psi = phi = 0 (no a_{-1}). psi = phi = 1/2 is second order and, undamped,
stable for omega dt < 2. The predictor-corrector variant ("zhai_pc") predicts with Zhai's
formulas, evaluates the forces, corrects the velocity with the trapezoidal rule
``v_{n+1} = v_n + (a_n + a*_{n+1}) dt / 2`` and re-evaluates the velocity-dependent forces.

The update kernels work in place on flat float64 arrays; the simulation's time loop
(:func:`crash_env.core.simulation.run`) calls them per car (Numba inlines them), and
``integrate_test_system`` drives the same kernels on a small nonlinear system for the tests.
"""

from __future__ import annotations

import functools

import numpy as np

from ._jit import jit

__all__ = [
    "METHOD_ZHAI",
    "METHOD_ZHAI_PC",
    "zhai_predict",
    "trapezoid_correct",
    "accelerations",
    "integrate_test_system",
    "stable_step",
    "stable_step_damped",
    "spectral_radius",
]

METHOD_ZHAI = 0
METHOD_ZHAI_PC = 1


@jit
def zhai_predict(x, v, a, a_prev, dt, psi, phi, first):
    """Advance ``x`` and ``v`` in place by one Zhai step from the accelerations ``a`` (step n)
    and ``a_prev`` (step n-1). ``first``: True on the first step (psi = phi = 0).
    Shapes (n,) float64; units those of the state."""
    if first:
        psi = 0.0
        phi = 0.0
    dt2 = dt * dt
    for i in range(x.shape[0]):
        x[i] += v[i] * dt + ((0.5 + psi) * a[i] - psi * a_prev[i]) * dt2
        v[i] += ((1.0 + phi) * a[i] - phi * a_prev[i]) * dt


@jit(error_model="numpy")
def accelerations(f, m, free, out):
    """a = M^-1 F with the diagonal mass ``m``, zero where ``free`` is 0 (held DOFs), into ``out``.

    A zero mass raises ZeroDivisionError, as Numba's default error model does for any division
    by zero (``out`` is then not meaningful); the zero masses are counted along the loop and the
    error raised after it, so that the loop runs without a branch (error_model "numpy": the same
    IEEE quotients, in vector instructions)."""
    zeros = 0
    for i in range(f.shape[0]):
        out[i] = f[i] / m[i] * free[i]
        zeros += m[i] == 0.0
    if zeros > 0:
        raise ZeroDivisionError("division by zero")


@jit
def trapezoid_correct(v, v_old, a_old, a_new, dt):
    """Corrector of "zhai_pc": v = v_old + (a_old + a_new) dt / 2, in place on ``v``."""
    for i in range(v.shape[0]):
        v[i] = v_old[i] + 0.5 * (a_old[i] + a_new[i]) * dt


@jit
def _test_accel(x, v, m, k, c, k3, out):
    """a = M^-1 (-K x - C v - k3 x^3) for the test system (diagonal cubic springs)."""
    n = x.shape[0]
    for i in range(n):
        f = -k3[i] * x[i] ** 3
        for j in range(n):
            f -= k[i, j] * x[j] + c[i, j] * v[j]
        out[i] = f / m[i]


@jit
def integrate_test_system(m, k, c, k3, x0, v0, dt, n_steps, psi, phi, method, every):
    """Integrate ``m x'' + c x' + k x + k3 x^3 = 0`` and return (t, x, v) sampled every
    ``every`` steps. m (n,) [kg], k, c (n, n), k3 (n,) [N/m^3]. A test harness for the update
    kernels used by the simulation's loop."""
    n = x0.shape[0]
    x = x0.copy()
    v = v0.copy()
    a = np.empty(n)
    a_prev = np.zeros(n)
    a_new = np.empty(n)
    v_old = np.empty(n)
    _test_accel(x, v, m, k, c, k3, a)
    n_out = n_steps // every + 1
    ts = np.empty(n_out)
    xs = np.empty((n_out, n))
    vs = np.empty((n_out, n))
    ts[0] = 0.0
    xs[0] = x
    vs[0] = v
    j = 1
    for step in range(n_steps):
        v_old[:] = v
        zhai_predict(x, v, a, a_prev, dt, psi, phi, step == 0)
        _test_accel(x, v, m, k, c, k3, a_new)
        if method == METHOD_ZHAI_PC:
            trapezoid_correct(v, v_old, a, a_new, dt)
            _test_accel(x, v, m, k, c, k3, a_new)
        a_prev[:] = a
        a[:] = a_new
        if (step + 1) % every == 0:
            ts[j] = (step + 1) * dt
            xs[j] = x
            vs[j] = v
            j += 1
    return ts, xs, vs


def stable_step(omega_max: float, psi: float = 0.5, phi: float = 0.5) -> float:
    """Largest stable step [s] of Zhai's method for an undamped mode of ``omega_max`` [rad/s]:
    omega dt < 2 for psi = phi = 1/2, sqrt(2 / psi) for psi = phi >= 1/2 (docs/references.md 1.3,
    a numerical observation there)."""
    if omega_max <= 0:
        raise ValueError(f"omega_max = {omega_max}: must be > 0")
    if psi == phi:
        limit = 2.0 if psi == 0.5 else float(np.sqrt(2.0 / psi))
    else:
        limit = float(np.sqrt(2.0 / max(psi, phi)))  # conservative off the diagonal
    return limit / omega_max


def spectral_radius(omega: float, gamma: float, dt: float, psi: float = 0.5, phi: float = 0.5) -> float:
    """Spectral radius of one Zhai step for the linear mode ``x'' = -omega^2 x - gamma x'``
    (omega [rad/s], gamma = c / m [1/s]): the eigenvalues of the map (x_n, v_n, x_(n-1),
    v_(n-1)) -> (x_(n+1), v_(n+1), x_n, v_n) of :func:`zhai_predict` with a_n = -omega^2 x_n -
    gamma v_n. Stable (bounded) where it is at most 1."""
    w2 = omega * omega
    h2 = dt * dt
    # a_n = -w2 x_n - gamma v_n; x_{n+1} = x_n + v_n dt + (1/2 + psi) a_n dt^2 - psi a_{n-1} dt^2 ...
    A = np.array([
        [1.0 - (0.5 + psi) * h2 * w2, dt - (0.5 + psi) * h2 * gamma, psi * h2 * w2, psi * h2 * gamma],
        [-(1.0 + phi) * dt * w2, 1.0 - (1.0 + phi) * dt * gamma, phi * dt * w2, phi * dt * gamma],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
    ])
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@functools.lru_cache(maxsize=1024)
def stable_step_damped(omega: float, gamma: float, psi: float = 0.5, phi: float = 0.5) -> float:
    """Largest step [s] of Zhai's method that keeps the mode ``x'' = -omega^2 x - gamma x'``
    bounded (:func:`spectral_radius` <= 1), found by bisection to 1e-6 relative. ``gamma = 0``
    gives :func:`stable_step`; a pure damper (omega = 0) needs gamma dt <= 2 / (1 + 2 phi)
    (forward Euler's 2 at phi = 0, 1 at phi = 1/2): a regularised friction or creep force of
    slope c on a mass m limits the step to m / c at phi = 1/2, half the explicit-Euler bound."""
    if not (omega >= 0.0 and gamma >= 0.0) or omega + gamma <= 0.0:
        raise ValueError(f"omega = {omega}, gamma = {gamma}: both must be >= 0 and one > 0")
    lo = 0.0
    hi = 4.0 / max(omega, 1e-300) if gamma == 0.0 else 4.0 / gamma + (4.0 / omega if omega > 0 else 0.0)
    tol = 1.0 + 1e-9
    while spectral_radius(omega, gamma, hi, psi, phi) <= tol:  # pragma: no cover - hi is already unstable
        hi *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if spectral_radius(omega, gamma, mid, psi, phi) <= tol:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-6 * hi:
            break
    return lo
