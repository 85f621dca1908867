"""hinfnorm on the norm stress family against the 30-digit reference (issue 13).

The reference (tests/hp_reference.py) evaluates the float system as given in mpmath and
shares no code with lmihinf; it is checked against closed forms in test_hp_reference.py.
Target on every member: the norm within 1e-8 of the reference, and the reference's
sigma_max at the returned frequency equal to the returned norm within 1e-8.
"""

import numpy as np
import pytest

from hp_reference import hp_hinfnorm, hp_sigma_max
from stress_norm import (flat_top_closed_loop, norm_family, sampled_double_pole_closed_loop,
                         slow_double_pole_closed_loop, tf1_closed_loop, twomass_dc_closed_loop)

from lmihinf.analysis import hinfnorm

RTOL = 1e-8
_FAST = norm_family(fast=True)
_REFS = {}  # within one run only: each member's reference is computed once


def _ref(case):
    if case.name not in _REFS:
        _REFS[case.name] = hp_hinfnorm(*case.system)
    return _REFS[case.name]


def _check(case):
    ref, w_ref = _ref(case)
    g, w = hinfnorm(case.system)
    # the norm, and the value the reference finds at the returned frequency
    np.testing.assert_allclose(g, ref, rtol=RTOL, atol=0, err_msg=f"{case.name}: norm")
    np.testing.assert_allclose(hp_sigma_max(*case.system, w), g, rtol=RTOL, atol=0,
                               err_msg=f"{case.name}: sigma_max at omega_peak {w}")


def test_fast_family_covers_every_kind():
    kinds = {c.family for c in _FAST}
    assert {"modes", "slow", "mimo", "discrete"} <= kinds
    assert any("/T" in c.name for c in _FAST)  # badly conditioned realizations
    assert any(c.dt > 0 for c in _FAST) and any(np.any(c.D) for c in _FAST)


@pytest.mark.parametrize("case", _FAST, ids=[c.name for c in _FAST])
def test_fast_family_matches_hp_reference(case):
    _check(case)


# Closed loops on which an earlier hinfnorm missed the peak, with the frequency of the
# true peak (the norm is at least the reference's value there):
# - COMPleib TF1 (issue 13): 12.18235 at 0.004715 rad/s returned; a 40-digit evaluation
#   gives 12.37432 at 0.003918 rad/s;
# - a DC peak beside near-cancelled poles at -9.94e-7 and -1.006e-6 (the modal screen is
#   off by 1e-3 at DC): 2.490917 at 0.68 rad/s returned, sigma_max(G(0)) = 2.494732;
# - a sampled double weight pole at z = 1 - 1e-7: 1.4601747 at 0.855 rad/s returned, the
#   peak is 1.4601772 at 1.73e-4 rad/s;
# - two flat maxima: 2.14439887 at 3.334 rad/s (a window point) returned, the higher one,
#   2.14439892 at 3.057 rad/s, lies between two window points;
# - a double pole at -1e-5 under a controller pole at -8.8e3, where the screen is 3.5 %
#   low: 1.47392303 at 11.6 rad/s returned, the peak is 1.47393132 at 1.732e-5 rad/s.
_MISSED_PEAKS = [(tf1_closed_loop, 0.003918), (twomass_dc_closed_loop, 0.0),
                 (sampled_double_pole_closed_loop, 1.7317e-4), (flat_top_closed_loop, 3.0572206717),
                 (slow_double_pole_closed_loop, 1.732044e-5)]


@pytest.mark.parametrize("loop, w_peak", _MISSED_PEAKS, ids=[f.__name__ for f, _ in _MISSED_PEAKS])
def test_previously_missed_peak_is_found(loop, w_peak):
    case = loop()
    g, w = hinfnorm(case.system)
    assert g >= hp_sigma_max(*case.system, w_peak) * (1 - 1e-12)
    _check(case)


def test_same_transfer_function_in_two_realizations():
    # each member beside its badly conditioned similar realization (cond(T) 1e3 ... 1e5):
    # the two float systems represent the same transfer function up to the rounding of
    # the transformation, which the two references measure; the norms agree as closely
    pairs = [(c, t) for c in _FAST for t in _FAST if t.name.startswith(c.name + "/T")]
    assert len(pairs) == 5
    for case, other in pairs:
        r1, r2 = _ref(case)[0], _ref(other)[0]
        g1, g2 = hinfnorm(case.system)[0], hinfnorm(other.system)[0]
        assert abs(g1 - g2) <= RTOL * r1 + abs(r1 - r2), (case.name, g1, g2, r1, r2)


def test_peak_frequency_units_discrete():
    # the returned frequency is in rad/s (angle / dt); sigma_max there is the norm
    case = next(c for c in _FAST if c.dt > 0)
    g, w = hinfnorm(case.system)
    assert 0 <= w <= np.pi / case.dt
    np.testing.assert_allclose(hp_sigma_max(*case.system, w), g, rtol=RTOL, atol=0)


_FULL = norm_family(fast=False)


@pytest.mark.slow
@pytest.mark.parametrize("case", _FULL, ids=[c.name for c in _FULL])
def test_full_family_matches_hp_reference(case):
    _check(case)


def test_ill_conditioned_closed_loop_plain_steps_end_exact():
    # the sp211 Riccati closed loop (cond(A) ~ 2e8): its plain solves carry error bounds
    # of 1e-10 relative, so the level-set iteration takes plain lower bounds for its early
    # steps; the returned norm must still be the exact value at the returned frequency
    import lmihinf
    from lmihinf import examples

    from lmihinf._hinfnorm import _Search
    from lmihinf._freqresp import Response

    CL = lmihinf.hinfsyn(examples.EXAMPLES["sp211"].plant(), method="riccati").closed_loop
    A, B, C, D = (np.asarray(M, float) for M in (CL.A, CL.B, CL.C, CL.D))
    low, exact = _Search(Response(A, B, C, D), 0.0).lower(np.array([1.0, 5.0, 9.0]))
    assert not exact.all()   # the case the plain steps are for
    g, w = hinfnorm((A, B, C, D))
    ref, _ = hp_hinfnorm(A, B, C, D)
    np.testing.assert_allclose(g, ref, rtol=1e-10, atol=0)
    np.testing.assert_allclose(hp_sigma_max(A, B, C, D, 0.0, w), g, rtol=1e-12, atol=0)


def test_screen_bound_is_not_below_the_exact_value():
    # Response.screen_bound adds the Schur screen's first-order error: next to the double
    # pole of slow_double_pole_closed_loop the screen alone is 3.5 % low, the bound not
    from lmihinf._freqresp import Response

    case = slow_double_pole_closed_loop()
    R = Response(*case.system[:4])
    s = 1j * np.array([1e-5, 1.5e-5, 1.732044e-5, 2e-5, 4e-5])
    exact = R.exact_many(s, every=True)
    assert R.screen(s)[2] < (1 - 1e-2) * exact[2]       # at the peak: what the safety pass had trusted
    assert np.all(R.screen_bound(s) >= exact * (1 - 1e-12))
