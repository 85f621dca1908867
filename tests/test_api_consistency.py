"""API consistency (issue 18, item 9): check_assumptions takes what hinfsyn and crosscheck
take, and the documented meaning of the unpacked result holds."""

import re

import control
import numpy as np
import pytest

import lmihinf
from lmihinf import examples


def _items(rep):
    return [(it.key, it.passed, it.details) for it in rep.items]


@pytest.mark.parametrize("factory", [examples.sb10fd_example, examples.singular_d12_plant,
                                     examples.undetectable_plant, examples.sb10dd_example])
def test_check_assumptions_accepts_a_state_space_with_nmeas_ncon(factory):
    P = factory()
    ss = P.to_statespace()
    ref = lmihinf.check_assumptions(P)
    for sys in (ss, (ss.A, ss.B, ss.C, ss.D, P.dt)):
        rep = lmihinf.check_assumptions(sys, P.ny, P.nu)
        assert _items(rep) == _items(ref)
        assert rep.regular == ref.regular
        assert rep.stabilizable_detectable == ref.stabilizable_detectable
    # the same call shape as hinfsyn and crosscheck
    assert lmihinf.check_assumptions(ss, nmeas=P.ny, ncon=P.nu).regular == ref.regular


def test_check_assumptions_argument_errors_name_the_argument():
    P = examples.sb10fd_example()
    ss = P.to_statespace()
    with pytest.raises(lmihinf.DimensionError, match="^P: expected a GeneralizedPlant, or a state-space model "
                                                     "with nmeas and ncon, found StateSpace"):
        lmihinf.check_assumptions(ss)
    with pytest.raises(lmihinf.DimensionError, match="ncon: required"):
        lmihinf.check_assumptions(ss, 2)
    with pytest.raises(lmihinf.DimensionError, match="nmeas: expected 1 <= nmeas"):
        lmihinf.check_assumptions(ss, 5, 2)
    with pytest.raises(lmihinf.DimensionError, match="ncon: the GeneralizedPlant has 2, found ncon=1"):
        lmihinf.check_assumptions(P, 2, 1)
    with pytest.raises(lmihinf.DimensionError, match="settings"):
        lmihinf.check_assumptions(P, settings="tight")


def test_check_assumptions_keyword_settings_are_used():
    P = examples.sb10fd_example()
    loose = lmihinf.DEFAULT_SETTINGS.replace(rank_rtol=0.9)   # every D12 singular value counts as zero
    assert lmihinf.check_assumptions(P).regular
    assert not lmihinf.check_assumptions(P, settings=loose)["d12_rank"].passed


def test_unpacked_result_is_k_cl_gamma_info_as_documented():
    P = examples.sb10fd_example()
    res = lmihinf.hinfsyn(P, method="riccati")
    K, CL, gamma, info = res
    assert isinstance(K, control.StateSpace) and isinstance(CL, control.StateSpace)
    assert isinstance(info, dict) and info["gamma_opt"] == res.gamma_opt
    # gamma is the verified norm of the backed-off controller: computed from K, and not the optimum
    np.testing.assert_allclose(gamma, lmihinf.hinfnorm(P.lft(K))[0], rtol=1e-9, atol=0)
    assert gamma > res.gamma_opt
    doc = lmihinf.hinfsyn.__doc__
    assert "not ``rcond``" in doc and "gamma_opt" in doc and "backed-off" in doc


@pytest.mark.parametrize("dt", [0.0, 0.1])
def test_verification_summary_names_the_stability_measure_of_the_time_domain(dt):
    # discrete loops: the spectral radius max|z| (not "spectral abscissa -1e-4", which is max|z| - 1)
    P = examples.sb10fd_example()
    P = P.sample(dt) if dt else P
    res = lmihinf.hinfsyn(P, method="riccati")
    line = res.verification.summary()
    ev = np.linalg.eigvals(np.asarray(res.closed_loop.A))
    if dt:
        m = re.search(r"spectral radius ([0-9.eE+-]+)\)", line)
        assert m and "abscissa" not in line
        np.testing.assert_allclose(float(m.group(1)), np.max(np.abs(ev)), rtol=1e-5, atol=0)
    else:
        m = re.search(r"spectral abscissa ([0-9.eE+-]+)\)", line)
        assert m and "radius" not in line
        np.testing.assert_allclose(float(m.group(1)), np.max(ev.real), rtol=1e-3, atol=0)


@pytest.mark.parametrize("measure, word", [(-0.164, "NOT certified stable"), (0.3, "UNSTABLE")])
def test_verification_summary_does_not_call_an_uncertified_stable_loop_unstable(measure, word):
    # an eigenvalue at Re -0.164 beside a 1e14-gain controller is inside the boundary but
    # within the loop's round-off level: the verification fails, but the loop is not unstable
    from lmihinf._result import Verification

    v = Verification(stable=False, spectral_abscissa=measure, hinf_norm=float("inf"), omega_peak=float("nan"),
                     gamma_bound=2.0, norm_ok=False)
    line = v.summary()
    assert word in line and "FAILED" in line
    assert ("UNSTABLE" in line) == (measure > 0)


def test_siso_system_partition_says_why_it_cannot_be_a_plant():
    # "expected 1 <= nmeas <= 0" said nothing (review, 2026-12-18)
    with pytest.raises(lmihinf.DimensionError, match="has 1 output, so nmeas = 1 leaves none for z"):
        lmihinf.hinfsyn(control.tf([1.0], [1.0, 1.0]), 1, 1)


@pytest.mark.parametrize("field", ["lmi_backoff", "riccati_backoff", "hinfnorm_rtol", "lmi_max_iter"])
def test_settings_that_zero_would_break_are_refused_by_name(field):
    with pytest.raises(lmihinf.DimensionError, match=rf"Settings\.{field}: expected a number > 0"):
        lmihinf.DEFAULT_SETTINGS.replace(**{field: 0})
