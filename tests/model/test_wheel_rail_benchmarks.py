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
import math
import re
from pathlib import Path

import numpy as np
import pytest

from crash_env.model import contact as C
from crash_env.model import profiles as P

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
