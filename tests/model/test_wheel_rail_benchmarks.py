"""Wheel-rail contact geometry against published benchmarks (issue 15).

Reference data in tests/data/wheel_rail/ (provenance and licences: its README.md):

* EN 15302:2008+A1:2010 (UIC 519) Annexes D-F, equivalent conicity benchmark, as transcribed in
  criogenox/B_ECC-Equivalent-Conicity-Calculation and criogenox/A_WRCC-Wheel-Rail-Contact-
  Characterization (MIT): profiles (Annex D), reference Delta r(y) and tan(gamma_e) (Annex E),
  tolerance +-min(0.05, 0.5 tan(gamma_e)) (Annex F).
* Manchester contact benchmark (Shackleton & Iwnicki, VSD 46, 2008), S1002 on UIC60 1:40,
  case A-2.2, reference output of CONTACT (eve70a/CONTACT, Apache-2.0).
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from crash_env.model import contact as C
from crash_env.model import profiles as P

pytestmark = pytest.mark.no_kernels  # contact geometry in NumPy (tests/conftest.py)

DATA = Path(__file__).resolve().parents[1] / "data" / "wheel_rail"
EN = DATA / "en15302"
MB = DATA / "manchester"

#: lateral grid of each reference Delta r file [mm] (tests/data/wheel_rail/README.md)
EN_GRID = {"E1": (-6.8, 6.8), "E2": (-6.8, 6.8), "E3": (-6.8, 6.8), "E4": (-7.1, 7.1), "E5": (-6.8, 6.8),
           "E6": (-6.9, 6.8), "E7": (-6.8, 6.7), "E8": (-7.1, 7.0), "E9": (-6.8, 6.8)}
#: EN 15302 Annex E cases E1-E4: wheel profile of both wheels, on rail A (inclined 1:20 in the file)
EN_PAIRS = {"E1": "A", "E2": "B", "E3": "H", "E4": "I"}
EN_GAUGE, EN_RADIUS, EN_BACK_TO_BACK = 1.43516, 0.460, 1.360  # Annex E; 1360 mm: A_WRCC default
#: the reference tan(gamma_e) is tabulated to 3 decimals: half a unit of the last digit is added
#: to the Annex F band (it matters only where the band is 0, at tan(gamma_e) = 0)
ROUNDING = 0.0005


def annex_f_band(ref):
    """EN 15302 Annex F tolerance on tan(gamma_e): +-min(0.05, 0.5 tan(gamma_e))."""
    return np.minimum(0.05, 0.5 * np.asarray(ref))


def en_delta_r(case):
    """Reference Delta r(y) of ``case``: (y [mm], Delta r [mm]) on its grid (every file holds
    exactly its grid's number of values: checked here, so no alignment is needed)."""
    lo, hi = EN_GRID[case]
    dr = np.loadtxt(EN / f"dr_ce_{case}.dat")
    n = int(round((hi - lo) / 0.1)) + 1
    assert dr.size == n, f"dr_ce_{case}.dat: {dr.size} values for a grid of {n}"
    return lo + 0.1 * np.arange(n), dr


def en_conicity(case):
    """Reference (amplitude [mm], tan(gamma_e)) of ``case`` up to 7 mm (Annex E: 1-7 mm)."""
    b = np.loadtxt(EN / f"ben_{case}.dat")
    keep = b[:, 0] <= 7.0 + 1e-9
    return b[keep, 0], b[keep, 1]


# ---- 1. the conicity method alone, from the reference Delta r -----------------------------------------

#: amplitudes [mm] the method cannot reach from the tabulated Delta r: the oscillation's turning
#: points would lie outside the reference grid (it ends at +-6.8 mm or so; for E5-E8 the
#: 920/918 mm wheels shift the centre of the oscillation by 1-3 mm). No extrapolation is done.
EN_UNREACHED_FROM = {"E1": 6.9, "E2": 6.9, "E3": 6.9, "E4": None, "E5": 5.5, "E6": 5.7, "E7": 5.2,
                     "E8": 6.1, "E9": 6.8}


@pytest.mark.parametrize("case", sorted(EN_GRID))
def test_en15302_method_from_reference_delta_r(case):
    # EN 15302 Annex F: a method is acceptable when, from the Annex E Delta r, it gives
    # tan(gamma_e) within +-min(0.05, 0.5 tan(gamma_e)) of Annex E at each amplitude
    y, dr = en_delta_r(case)
    amps, ref = en_conicity(case)
    got = np.array([C.conicity_from_delta_r(y, dr, a) for a in amps])
    reached = np.isfinite(got)
    first_missing = amps[~reached].min() if (~reached).any() else None
    assert first_missing == (pytest.approx(EN_UNREACHED_FROM[case]) if EN_UNREACHED_FROM[case] else None)
    assert np.all(reached[amps < first_missing]) if first_missing else reached.all()
    err = np.abs(got[reached] - ref[reached])
    assert np.all(err <= annex_f_band(ref[reached]) + ROUNDING), (
        f"{case}: worst |error| {err.max():.4f} at {amps[reached][np.argmax(err)]} mm")


# ---- 2. profiles through the contact geometry to Delta r and conicity ---------------------------------


def en_geometry(case):
    """E1-E4 set-up (Annex E): both wheels the case's profile, rail A (already inclined 1:20 in
    the file: no extra cant), gauge 1435.16 mm measured 14 mm below the rail's highest point,
    920 mm wheels, 1360 mm back-to-back; through the project's file loader."""
    wheel = P.wheel_profile(str(EN / f"RUIC519{EN_PAIRS[case]}.dat"))
    rail = P.rail_profile(str(EN / "SUIC519A.dat"))
    return C.pair_geometry(wheel, rail, EN_RADIUS, EN_BACK_TO_BACK, EN_GAUGE, 0.0, "worn", 8.0e10, 0.28)


#: FINDING (EN 15302 profiles): where Delta r jumps (a contact jump to a second point of the
#: profile), our jump comes within one reference grid step (0.1 mm) of the reference's, but the
#: conicity at an amplitude that just reaches the jump changes by far more than the Annex F band
#: per 0.1 mm. E3 (wheel H): our tread jump is at y = 2.45-2.50 mm, the reference's at
#: 2.50-2.55 mm; our flange jump at 6.6-6.7 mm, the reference's at 6.7-6.8 mm. Placing the gauge
#: point at the file's own z = -14 mm (0.49 mm lower) moves our jumps 0.05-0.1 mm later: E3 then
#: passes but E2 and E4 fail at their jumps, so the difference is in the last 0.05 mm of rail
#: placement / profile interpolation, not in the search. These amplitudes are listed, not hidden.
#: FINDING: our flange contact starts 0.11 mm (E3) and 0.16 mm (E2) before the reference's
#: (Delta r reaches the reference's last value 0.11-0.16 mm early); these points of the steep
#: flange climb fall outside the 0.1 mm lateral allowance.
EN_DR_FLANGE_EARLY = {"E1": (), "E2": (-6.8, 6.8), "E3": (-6.7, 6.7), "E4": ()}
EN_AT_A_JUMP = {"E1": (), "E2": (), "E3": (2.5, 2.6, 6.8), "E4": ()}


@pytest.mark.parametrize("case", sorted(EN_PAIRS))
def test_en15302_profiles_to_delta_r_and_conicity(case):
    geo = en_geometry(case)
    y_ref, dr_ref = en_delta_r(case)
    amps, g_ref = en_conicity(case)
    # (a) Delta r at zero roll (the convention of the Annex E Delta r: their cone cases are exactly
    # 2 tan(gamma) y) against the reference: each of our points lies within the band the Annex F
    # tolerance gives at that amplitude, +-2 min(0.05, 0.5 tan(gamma_e)) |y|, or within 0.1 mm
    # laterally of the reference curve (its grid step: where Delta r jumps or climbs the flange,
    # 10-20 mm per mm, the reference locates it no better; the curve is extended one step
    # linearly beyond each end for that)
    dr = C.rolling_radius_difference(geo, y_ref * 1e-3, solve_roll=False)["delta_r"] * 1e3
    band = 2.0 * annex_f_band(np.interp(np.abs(y_ref), amps, g_ref)) * np.abs(y_ref) + ROUNDING
    vertical = np.abs(dr - dr_ref) <= band
    ye = np.concatenate([[y_ref[0] - 0.1], y_ref, [y_ref[-1] + 0.1]])
    de = np.concatenate([[2 * dr_ref[0] - dr_ref[1]], dr_ref, [2 * dr_ref[-1] - dr_ref[-2]]])
    yf = np.linspace(ye[0], ye[-1], 20 * (ye.size - 1) + 1)
    df = np.interp(yf, ye, de)
    lateral = np.array([np.min(np.abs(yf[np.abs(df - d) <= band[j]] - y_ref[j]), initial=np.inf)
                        for j, d in enumerate(dr)]) <= 0.1 + 1e-9
    inside = vertical | lateral
    assert tuple(np.round(y_ref[~inside], 1)) == EN_DR_FLANGE_EARLY[case], (
        f"{case}: Delta r outside the band at y = {y_ref[~inside]} mm")
    # (b) conicity from our Delta r (EN 15302 method) within the Annex F band
    got = C.conicity_of(geo, amps * 1e-3)
    bad = np.abs(got - g_ref) > annex_f_band(g_ref) + ROUNDING
    assert tuple(np.round(amps[bad], 1)) == EN_AT_A_JUMP[case], (
        f"{case}: outside the Annex F band at {amps[bad]} mm: ours {got[bad]}, reference {g_ref[bad]}")


def test_en15302_solved_roll_moves_flange_contact_earlier():
    # FINDING: with the wheelset roll solved (both wheels resting on the rails) the flanging
    # wheel's flange turns toward the rail by about r0 * roll (roll ~ Delta r / 1.5 m, 3e-3 rad
    # near flange contact: ~1.5 mm at the flange), flange contact starts 0.3-0.5 mm earlier and the
    # conicity at 6.2-7 mm leaves the Annex F band. The Annex E reference is a zero-roll Delta r;
    # the dynamics (tables) keep the roll, the reported conicity follows the standard.
    geo = en_geometry("E1")
    amps, g_ref = en_conicity("E1")
    k = amps >= 6.2 - 1e-9
    rolled = C.conicity_of(geo, amps[k] * 1e-3, solve_roll=True, step=1e-4)
    assert np.all(rolled - g_ref[k] > annex_f_band(g_ref[k]))
    assert np.all(np.abs(C.conicity_of(geo, amps[~k] * 1e-3, solve_roll=True, step=1e-4) - g_ref[~k])
                  <= annex_f_band(g_ref[~k]) + ROUNDING)


# ---- 3. Manchester contact benchmark, case A-2.2 ------------------------------------------------------


def manchester_reference(side="right"):
    """CONTACT's reference output of case A-2.2: per step the wheelset lateral shift [mm], roll,
    yaw [rad] (CONTACT's track frame: y to the right, z down) and per contact patch the reference
    location on the rail (YCP(R) [mm], rail-profile frame), contact angle DELTCP(TR) [rad], FN [N]."""
    text = (MB / f"mbench_a22_{side}.ref_out").read_text()
    steps = []
    for block in text.split("WHEEL-SET POSITION AND VELOCITY")[1:]:
        _s, y, _z, roll, yaw, _pitch = map(float, block.splitlines()[2].split())
        patches = [
            {"u": float(m.group(5)), "delta": float(m.group(4)), "fn": float(m.group(7))}
            for m in re.finditer(r"DATA FOR CONTACT PATCH\s+\d+.*?YCP\(R\)\s+ZCP\(R\)\s*\n\s*(\S+)\s+(\S+)\s+(\S+)"
                                 r"\s+(\S+)\s+(\S+)\s+(\S+).*?FN\s+FX.*?\n\s*(\S+)", block, re.S)
        ]
        steps.append({"y": y, "roll": roll, "yaw": yaw, "patches": patches})
    return steps


def manchester_geometry():
    """S1002 (.prw) on UIC60 (.prr, already inclined 1:40: no extra cant), gauge 1435 mm measured
    14 mm below the top, 1360 mm flange-back distance with the flange back at S = -70 mm (FBPOS of
    the .inp; the file's first point, at -70, is commented out), 460 mm radius."""
    wheel = dataclasses.replace(P.wheel_profile(str(MB / "MBench_S1002_v3.prw")), back_face=-0.070)
    rail = P.rail_profile(str(MB / "MBench_UIC60_v3.prr"))
    return C.pair_geometry(wheel, rail, 0.460, 1.360, 1.435, 0.0, "worn", 8.0e10, 0.28), rail


#: tolerance on the contact position on the rail [mm] and the contact angle [rad]: CONTACT
#: discretises the patch in 0.2 mm elements (DX, DS of the .inp) and reports the reference
#: point of an elastic 10 kN patch; our rigid point is compared within half an element, and the
#: angle within what 0.1 mm means on the tightest rail arc, the R13 gauge corner: 0.1 / 13 rad.
#: (Measured: 0.08 mm and 0.003 rad at most outside the steps below.)
MB_POSITION_TOL, MB_ANGLE_TOL = 0.1, 0.1 / 13.0
#: FINDING: steps where the rigid point and CONTACT's patch differ by more: at 0-1 mm the
#: S1002 / UIC60 1:40 tread is near-conformal and the rigid point runs fast across it (ours
#: -7.30 / -18.53 / -18.86 mm, CONTACT's loaded patch -8.66 / -16.03 / -18.54 mm: 1.36, 2.50,
#: 0.32 mm); at 5.0 mm the contact has just jumped to the gauge corner (ours -33.96 mm, CONTACT
#: -33.45 mm, angle 0.008 rad apart). Both codes jump to the gauge corner at the same step (5.0).
MB_TRANSITION = (0.0, 0.5, 1.0, 5.0)


def test_manchester_a22_contact_position_and_angle():
    geo, rail = manchester_geometry()
    offset = geo.rail_y[0][0] - rail.lateral[0]  # track |y| of a rail-profile u (cant 0)
    ref = manchester_reference("right")
    assert [s["y"] for s in ref] == pytest.approx(np.arange(0.0, 10.01, 0.5))
    outside, flange_from, ref_flange_from, gauge_corner_from, ref_gauge_corner_from = [], None, None, None, None
    for step in ref:
        # CONTACT frame (y right, z down) -> ours (y left, z up): a rotation by pi about x, so
        # y -> -y, roll unchanged, yaw -> -yaw; CONTACT's right wheel is our side 1
        c = C.trace_contact(geo, 1, np.array([-step["y"] * 1e-3]), step["roll"], -step["yaw"])[0]
        k = int(np.argmin(c[:, C.Q.GAP]))
        u = (step["y"] * 1e-3 - c[k, C.Q.DY] - offset) * 1e3  # contact at track y = -(|y|)
        angle = c[k, C.Q.ANGLE]
        main = max(step["patches"], key=lambda p: p["fn"])
        if (abs(u - main["u"]) > MB_POSITION_TOL or abs(angle - main["delta"]) > MB_ANGLE_TOL):
            outside.append(step["y"])
        if gauge_corner_from is None and angle < -0.2:
            gauge_corner_from = step["y"]
        if ref_gauge_corner_from is None and main["delta"] < -0.2:
            ref_gauge_corner_from = step["y"]
        if flange_from is None and angle < -0.5:
            flange_from = step["y"]
        if ref_flange_from is None and main["delta"] < -0.5:
            ref_flange_from = step["y"]
    assert tuple(outside) == MB_TRANSITION
    assert gauge_corner_from == ref_gauge_corner_from == 5.0
    # flange contact (contact angle above 0.5 rad, on the flange face) from the same step: 6.5 mm
    assert flange_from == ref_flange_from == 6.5
