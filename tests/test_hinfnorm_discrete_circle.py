"""Discrete hinfnorm next to poles at 1 - 1e-10 of the unit circle: the evaluation points
themselves must be on the circle to twice the precision (lmihinf._freqresp.circle_lo).

``exp(1j w)`` rounded to double is off the circle by up to an ulp, which next to a pole at
distance 1e-10 moves G by ~1e-6 relative; before the fix hinfnorm returned 2.9e-7 above the
peak (independent review, 2026-12-18). Reference: sigma_max on the exact circle at 50
digits (mpmath), maximized by a golden section around the returned frequency.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import lmihinf


def _g_mp(A, B, C, w):
    with mp.workdps(50):
        z = mp.expj(mp.mpf(w))
        M = mp.matrix(A.tolist())
        x = mp.lu_solve(z * mp.eye(2) - M, mp.matrix(B.tolist()))
        return abs((mp.matrix(C.tolist()) * x)[0, 0])


def _peak_mp(A, B, C, w0, width):
    with mp.workdps(50):
        a, b = mp.mpf(w0) - width, mp.mpf(w0) + width
        g = (mp.sqrt(5) - 1) / 2
        for _ in range(200):
            c, d = b - g * (b - a), a + g * (b - a)
            if _g_mp(A, B, C, c) > _g_mp(A, B, C, d):
                b = d
            else:
                a = c
        return float(_g_mp(A, B, C, (a + b) / 2))


@pytest.mark.parametrize("gap", [1e-6, 1e-8, 1e-10])
def test_lightly_damped_discrete_peak_within_rtol_of_the_50_digit_peak(gap):
    r, th = 1.0 - gap, 0.3
    A = r * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    B, C, D = np.array([[1.0], [0.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    g, w = lmihinf.hinfnorm((A, B, C, D, 1.0))
    peak = _peak_mp(A, B, C, w, 10 * gap)
    np.testing.assert_allclose(g, peak, rtol=1e-12, atol=0)
