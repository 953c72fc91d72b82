"""Wheel and rail profiles (docs/model.md section 4; docs/references.md sections 2.4-2.6).

Two kinds of profile, both sampled on a fine, strictly increasing lateral grid:

* :class:`WheelProfile`: ``lateral`` S [m] measured from the nominal rolling circle (taping
  line), positive toward the field side (away from the flange), and ``height`` F(S) [m], the
  increase of the wheel radius over the nominal rolling radius (the flange tip is positive).
  The wheel back face lies at ``back_face`` (S = -70 mm for S1002).
* :class:`RailProfile`: ``lateral`` u [m] measured from the rail-head centre line, positive
  toward the field side (away from the gauge face), and ``height`` [m], 0 at the crown and
  negative below, in the rail's own (un-canted) frame. The rail is canted and placed at the
  track gauge by :mod:`crash_env.model.contact`.

Profiles named in a config: wheels ``S1002``, ``S1002CN``; rails ``UIC60``, ``CHN60``, ``60N``; any
other value is read as the path of a profile file (lateral, vertical, in mm):

* a two-column text file (``#`` starts a comment; comma or white space separates the columns), or
* a SIMPACK profile (``.prw`` wheel, ``.prr`` rail, or any file with a ``point.begin`` ...
  ``point.end`` block): rows ``y z [weight]``, ``!`` starts a comment, the length unit from
  ``units.len.f`` (1000: mm).

The orientation of a file is taken from its shape, so files in the EN 15302 / SIMPACK
conventions (vertical axis down, or lateral axis toward the flange) load unchanged: a wheel is
turned so that its flange tip (the point farthest from the median height) is positive and on the
negative-S side, a rail so that its crown is up (its two ends lie below it). A rail file's
lateral axis must point toward the field side (its gauge face at negative u), as in the EN 15302
and Manchester benchmark files; a rail file already inclined is used with ``track.rail_cant: 0``.
A wheel file's S = 0 must be the nominal rolling circle; its back face is its first point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.base import did_you_mean

__all__ = [
    "ProfileError",
    "WheelProfile",
    "RailProfile",
    "s1002_height",
    "s1002",
    "s1002cn",
    "uic60",
    "chn60",
    "rail_60n",
    "load_profile_file",
    "wheel_profile",
    "rail_profile",
    "WHEEL_PROFILES",
    "RAIL_PROFILES",
]

#: sampling step of the built-in profiles [m]
SAMPLE_STEP = 1.0e-4


class ProfileError(ValueError):
    """A profile cannot be built: unknown name or malformed profile file."""


@dataclass(frozen=True)
class WheelProfile:
    """A wheel tread profile. ``lateral`` (n,) [m], ``height`` (n,) [m] (see module docstring).

    ``back_face`` [m]: S of the wheel back (inner) face; ``flange_height`` [m]: the largest
    height (flange tip over the rolling circle).
    """

    name: str
    lateral: np.ndarray
    height: np.ndarray
    back_face: float

    @property
    def flange_height(self) -> float:
        return float(np.max(self.height))

    def flange_thickness(self, gauge_height: float = 0.010) -> float:
        """Flange thickness [m]: distance from the back face to the flange face, measured
        ``gauge_height`` above the rolling circle (EN 13715: 10 mm)."""
        tip = int(np.argmax(self.height))
        s, f = self.lateral[tip:], self.height[tip:]  # flange face, from the tip toward the tread
        k = int(np.argmax(f < gauge_height))
        s_face = np.interp(gauge_height, [f[k], f[k - 1]], [s[k], s[k - 1]])
        return float(s_face - self.back_face)


@dataclass(frozen=True)
class RailProfile:
    """A rail head profile in the rail frame. ``lateral`` (n,) [m], ``height`` (n,) [m].

    ``gauge_depth`` [m]: depth below the running surface at which the track gauge is measured.
    """

    name: str
    lateral: np.ndarray
    height: np.ndarray
    gauge_depth: float


# ---- S1002 (EN 13715 / UIC 510-2), docs/references.md 2.4 ---------------------------------------------

_S_AB, _S_BC, _S_CD = 32.15796, -26.0, -35.0
_S_DE, _S_EF, _S_FG, _S_GH = -38.426669071, -39.764473993, -49.662510381, -62.764705882
_B = (0.0, -3.358537058e-02, 1.565681624e-03, -2.810427944e-05, 5.844240864e-08,
      -1.562379023e-08, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13)
_C = (-4.320221063e03, -1.038384026e03, -1.065501873e02, -6.051367875,
      -2.054332446e-01, -4.169739389e-03, -4.687195829e-05, -2.252755540e-07)


def s1002_height(s_mm):
    """S1002 profile height F(S) [mm] over the rolling circle, S [mm] in [-70, 60] (positive
    toward the field side). Piecewise definition of docs/references.md 2.4 (H. Netter, DLR)."""
    s = np.asarray(s_mm, dtype=float)
    if np.any(s < -70.0 - 1e-9) or np.any(s > 60.0 + 1e-9):
        raise ProfileError(f"S1002 is defined for -70 mm <= S <= 60 mm, got S in [{s.min()}, {s.max()}] mm")
    f = np.empty_like(s)
    a = s > _S_AB
    f[a] = 1.364323640 - 0.066666667 * s[a]
    b = (s <= _S_AB) & (s > _S_BC)
    f[b] = np.polynomial.polynomial.polyval(s[b], _B)
    c = (s <= _S_BC) & (s > _S_CD)
    f[c] = np.polynomial.polynomial.polyval(s[c], _C)
    d = (s <= _S_CD) & (s > _S_DE)
    f[d] = 16.446 - np.sqrt(np.maximum(13.0**2 - (s[d] + 26.210665) ** 2, 0.0))
    e = (s <= _S_DE) & (s > _S_EF)
    f[e] = -93.576667419 - 2.747477419 * s[e]
    g = (s <= _S_EF) & (s > _S_FG)
    f[g] = 8.834924130 + np.sqrt(np.maximum(20.0**2 - (s[g] + 58.558326413) ** 2, 0.0))
    h = (s <= _S_FG) & (s > _S_GH)
    f[h] = 16.0 + np.sqrt(np.maximum(12.0**2 - (s[h] + 55.0) ** 2, 0.0))
    i = s <= _S_GH
    f[i] = 9.519259302 + np.sqrt(np.maximum(20.5**2 - (s[i] + 49.5) ** 2, 0.0))
    return f


def _grid(lo_mm: float, hi_mm: float) -> np.ndarray:
    n = int(round((hi_mm - lo_mm) / (SAMPLE_STEP * 1e3))) + 1
    return np.linspace(lo_mm, hi_mm, n)


def s1002() -> WheelProfile:
    """S1002 wheel, flange thickness 32.5 mm, flange height 28 mm."""
    s = _grid(-70.0, 60.0)
    return WheelProfile("S1002", s * 1e-3, s1002_height(s) * 1e-3, back_face=-0.070)


def s1002cn() -> WheelProfile:
    """S1002CN wheel, taken as S1002 (flange thickness 32.5 mm, height 28 mm).

    No definition of S1002CN was found (docs/references.md 2.4 recalls "S1002 with a 32 mm flange",
    unverified); in a public Chinese dataset the profile file named S1002CN equals S1002 within
    0.004 mm (tests/data/wheel_rail/README.md), so S1002CN is S1002 here, under its own name."""
    w = s1002()
    return WheelProfile("S1002CN", w.lateral, w.height, back_face=w.back_face)


# ---- UIC60 (60E1) rail head, docs/references.md 2.5 ------------------------------------------------------


def _rail_head(name: str, x1: float, x2: float, x3: float, gauge_depth: float) -> RailProfile:
    """Rail head from arcs R300, R80, R13 and a 1:20 flank (GENSYS construction), half-widths
    x1, x2, x3 [mm] of the arc break points; returns the symmetric head (mm -> m)."""
    r1, r2, r3 = 300.0, 80.0, 13.0
    c1 = (0.0, r1)
    f1 = math.asin(x1 / r1)
    c2 = (c1[0] + (r1 - r2) * math.sin(f1), c1[1] - (r1 - r2) * math.cos(f1))
    f2 = math.asin((x2 - c2[0]) / r2)
    c3 = (c2[0] + (r2 - r3) * math.sin(f2), c2[1] - (r2 - r3) * math.cos(f2))
    f3 = math.asin((x3 - c3[0]) / r3)
    step = SAMPLE_STEP * 1e3
    pts = []
    for c, r, a0, a1 in ((c1, r1, 0.0, f1), (c2, r2, f1, f2), (c3, r3, f2, f3)):
        n = max(int(r * (a1 - a0) / step), 2)
        a = np.linspace(a0, a1, n, endpoint=False)
        pts.append(np.column_stack([c[0] + r * np.sin(a), c[1] - r * np.cos(a)]))  # (u, depth)
    p0 = (c3[0] + r3 * math.sin(f3), c3[1] - r3 * math.cos(f3))
    t = np.linspace(0.0, 40.0, 401)  # the 1:20 flank, 40 mm down
    pts.append(np.column_stack([p0[0] + t / 20.0, p0[1] + t]))
    half = np.vstack(pts)
    u = np.concatenate([-half[:0:-1, 0], half[:, 0]])
    depth = np.concatenate([half[:0:-1, 1], half[:, 1]])
    return RailProfile(name, u * 1e-3, -depth * 1e-3, gauge_depth)


def uic60() -> RailProfile:
    """UIC60 (60E1) rail head, 72 mm wide; gauge measured 14 mm below the running surface
    (EN 13848-1)."""
    return _rail_head("UIC60", 20.456 / 2, 52.053 / 2, 72.000 / 2, 0.014)


def chn60() -> RailProfile:
    """CHN60 rail head: an APPROXIMATION. No public CHN60 arc geometry was found (docs/references.md
    2.6): this is the UIC60 construction (R300, R80, R13, 1:20 flank) widened to the recalled
    73 mm CHN60 head: the flank starts at 36.5 mm and the R80/R13 break point (half-width
    26.6235 mm) is placed so that the R13 arc spans the same angle as on UIC60 (the flank keeps
    its 1:20 slope); gauge measured 16 mm below the running surface (Chinese practice, recalled).
    Prefer ``60N`` (built from a public coordinate file) for Chinese high-speed track."""
    return _rail_head("CHN60", 20.456 / 2, 26.62351492537313, 73.000 / 2, 0.016)


#: Chinese 60N rail head [mm]: (end |u|, radius, centre |u|, centre depth below the crown) of each
#: arc, from a circle fit, segment by segment, of a public coordinate file of the 60N head
#: (tests/data/wheel_rail/README.md); not checked against the TB/T 3276 drawing.
_60N_ARCS = ((9.00, 200.0, 0.0, 200.0), (25.53, 60.0, 6.300, 60.142), (34.42, 16.0, 20.405, 18.464),
             (35.40, 8.0, 27.410, 14.599))


def rail_60n() -> RailProfile:
    """Chinese 60N rail head (the reprofiled 60 kg/m head of Chinese high-speed lines): crown
    R200 to |u| = 9.00 mm, R60 to 25.53 mm, R16 to 34.42 mm, R8 to 35.40 mm, then a straight 1:20
    flank; derived from a public coordinate file by circle fits (see ``_60N_ARCS``), not from the
    TB/T drawing. Gauge measured 16 mm below the running surface, as for ``CHN60`` (Chinese
    practice, recalled [assumption])."""
    step = SAMPLE_STEP * 1e3
    u = np.arange(0.0, _60N_ARCS[-1][0], step)
    depth = np.empty_like(u)
    lo = 0.0
    for hi, r, cu, cd in _60N_ARCS:
        m = (u >= lo) & (u <= hi)
        depth[m] = cd - np.sqrt(np.maximum(r * r - (u[m] - cu) ** 2, 0.0))
        lo = hi
    hi, r, cu, cd = _60N_ARCS[-1]
    d_end = cd - math.sqrt(r * r - (hi - cu) ** 2)
    t = np.linspace(0.0, 40.0, 401)  # the 1:20 flank, 40 mm down
    u = np.concatenate([u, hi + t / 20.0])
    depth = np.concatenate([depth, d_end + t])
    uu = np.concatenate([-u[:0:-1], u])
    dd = np.concatenate([depth[:0:-1], depth])
    return RailProfile("60N", uu * 1e-3, -(dd - dd.min()) * 1e-3, 0.016)


WHEEL_PROFILES = {"S1002": s1002, "S1002CN": s1002cn}
RAIL_PROFILES = {"UIC60": uic60, "CHN60": chn60, "60N": rail_60n}


# ---- profile files ---------------------------------------------------------------------------------


def _is_simpack(p: Path, lines: list[str]) -> bool:
    return p.suffix.lower() in (".prw", ".prr") or any(ln.strip().startswith("point.begin") for ln in lines)


def _parse_rows(p: Path, numbered, comment: str, max_cols: int):
    """(y, z) rows of ``numbered`` (line number, text) pairs; ProfileError naming file and line."""
    rows: list[tuple[float, float]] = []
    lines: list[int] = []
    want = "2 columns (lateral, vertical)" if max_cols == 2 else "2 or 3 columns (y, z[, weight])"
    for lineno, raw in numbered:
        text = raw.split(comment, 1)[0].replace(",", " ").strip()
        if not text:
            continue
        parts = text.split()
        if not 2 <= len(parts) <= max_cols:
            raise ProfileError(f"{p}: line {lineno}: expected {want}, got {len(parts)}: {raw.strip()!r}")
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            raise ProfileError(f"{p}: line {lineno}: not a number: {raw.strip()!r}") from None
        if not all(math.isfinite(v) for v in vals):
            raise ProfileError(f"{p}: line {lineno}: values must be finite, got {raw.strip()!r}")
        if rows and vals[0] == rows[-1][0]:
            raise ProfileError(
                f"{p}: line {lineno}: lateral value {vals[0]} repeats line {lines[-1]} (the profile must be "
                "single-valued in the lateral coordinate)"
            )
        if len(rows) >= 2 and (vals[0] - rows[-1][0]) * (rows[-1][0] - rows[-2][0]) < 0:
            raise ProfileError(
                f"{p}: line {lineno}: lateral values must be monotonic (increasing or decreasing), got "
                f"{vals[0]} after {rows[-1][0]} (line {lines[-1]})"
            )
        rows.append((vals[0], vals[1]))
        lines.append(lineno)
    return rows


def load_profile_file(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a profile file (two-column text or SIMPACK .prw/.prr, see the module docstring) and
    return (lateral, vertical) in m as in the file, sorted by increasing lateral coordinate
    (orientation is fixed by :func:`wheel_profile` / :func:`rail_profile`).

    Raises :class:`ProfileError` naming the file, the line and what is wrong: missing file,
    a line without two numbers, a non-finite value, lateral values not strictly monotonic,
    fewer than 4 points, a SIMPACK file without its ``point.begin`` / ``point.end`` block.
    """
    p = Path(path)
    if not p.is_file():
        raise ProfileError(f"profile file {str(p)!r} does not exist (a profile is a known name or a file)")
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise ProfileError(f"{p}: not a text file ({exc})") from None
    scale = 1e-3
    if _is_simpack(p, lines):
        begin = [i for i, ln in enumerate(lines) if ln.split("!", 1)[0].strip() == "point.begin"]
        end = [i for i, ln in enumerate(lines) if ln.split("!", 1)[0].strip() == "point.end"]
        if not begin or not end or end[0] < begin[0]:
            raise ProfileError(f"{p}: SIMPACK profile without a 'point.begin' ... 'point.end' block")
        for i, ln in enumerate(lines[: begin[0]]):
            key, _, val = ln.split("!", 1)[0].partition("=")
            if key.strip() == "units.len.f":
                try:
                    scale = 1.0 / float(val)
                except ValueError:
                    raise ProfileError(f"{p}: line {i + 1}: units.len.f is not a number: {ln.strip()!r}") from None
        numbered = ((i + 1, lines[i]) for i in range(begin[0] + 1, end[0]))
        rows = _parse_rows(p, numbered, "!", 3)
    else:
        rows = _parse_rows(p, enumerate(lines, start=1), "#", 2)
    if len(rows) < 4:
        raise ProfileError(f"{p}: needs at least 4 points, got {len(rows)}")
    a = np.asarray(rows) * scale
    if a[-1, 0] < a[0, 0]:
        a = a[::-1]
    return a[:, 0].copy(), a[:, 1].copy()


def _resample(y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cubic-spline resampling of file data on the SAMPLE_STEP grid (smooth slopes and
    curvatures for the contact geometry)."""
    from scipy.interpolate import CubicSpline

    n = int(round((y[-1] - y[0]) / SAMPLE_STEP)) + 1
    yy = np.linspace(y[0], y[-1], n)
    return yy, CubicSpline(y, z, bc_type="natural")(yy)


def _near(name: str, known) -> str:
    hint = did_you_mean(name, known, form="did you mean {!r}? ")
    return f"{hint}known names: {', '.join(sorted(known))}, or the path of a two-column file (mm)"


def _orient_wheel(y: np.ndarray, z: np.ndarray):
    """Turn file data so that the flange tip (the point farthest from the median height) is
    positive and lies on the negative-S side (module docstring)."""
    k = int(np.argmax(np.abs(z - np.median(z))))
    if z[k] < np.median(z):
        z = -z
    if y[k] > 0.5 * (y[0] + y[-1]):
        y, z = -y[::-1], z[::-1]
    return y, z


def _orient_rail(u: np.ndarray, h: np.ndarray):
    """Turn file data so that the crown is up: both ends lie nearer the lowest than the highest
    point (module docstring)."""
    lo, hi = h.min(), h.max()
    if max(h[0], h[-1]) - lo > hi - min(h[0], h[-1]):
        h = -h
    return u, h


def wheel_profile(name: str) -> WheelProfile:
    """The wheel profile ``name`` (a known name, or a file: S [mm], height [mm]; see module
    docstring). The back face of a file profile is its first lateral point."""
    if name in WHEEL_PROFILES:
        return WHEEL_PROFILES[name]()
    if not Path(name).is_file():
        raise ProfileError(f"wheel_rail.wheel_profile = {name!r}: not a known profile nor a file; " + _near(name, WHEEL_PROFILES))
    s, f = _resample(*_orient_wheel(*load_profile_file(name)))
    return WheelProfile(Path(name).stem, s, f, back_face=float(s[0]))


def rail_profile(name: str) -> RailProfile:
    """The rail profile ``name`` (a known name, or a file: u [mm], height [mm], u toward the field
    side; see module docstring; the gauge is measured 14 mm below its running surface)."""
    if name in RAIL_PROFILES:
        return RAIL_PROFILES[name]()
    if not Path(name).is_file():
        raise ProfileError(f"wheel_rail.rail_profile = {name!r}: not a known profile nor a file; " + _near(name, RAIL_PROFILES))
    u, h = _resample(*_orient_rail(*load_profile_file(name)))
    return RailProfile(Path(name).stem, u, h - h.max(), gauge_depth=0.014)
