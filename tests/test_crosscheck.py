"""crosscheck: LMI versus Riccati in one report (continuous and discrete plants)."""

import json

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings as hsettings, strategies as st

import lmihinf
from lmihinf import examples as ex
from lmihinf.crosscheck import CROSSCHECK_RTOL, CrosscheckReport, crosscheck


def test_public_names():
    assert lmihinf.crosscheck is crosscheck
    assert lmihinf.CrosscheckReport is CrosscheckReport
    assert CROSSCHECK_RTOL == 1e-6


def test_failure_of_one_method_is_recorded_not_raised():
    """pc_issue367 has D21 = 0: the Riccati method refuses it with an AssumptionError."""
    rep = crosscheck(ex.pc_issue367_plant())
    assert not rep.riccati.ok
    assert rep.riccati.error == "AssumptionError"
    assert "D21" in rep.riccati.message and 'method="lmi"' in rep.riccati.message
    assert rep.gap is None and rep.agree is False and rep.consistent is None
    assert "AssumptionError" in rep.to_markdown() and "INCOMPLETE" in repr(rep)
    d = json.loads(json.dumps(rep.to_dict()))
    assert d["riccati"]["error"] == "AssumptionError" and d["agree"] is False


def test_statespace_input_and_report_formats():
    P = ex.mixed_sensitivity_sp211()
    rep = crosscheck(P.to_statespace(), nmeas=1, ncon=1)
    r = rep.riccati
    assert r.ok and r.stable and r.error is None
    assert r.gamma_opt <= r.gamma <= r.gamma_design * (1 + lmihinf.DEFAULT_SETTINGS.verify_rtol)
    assert r.seconds > 0 and r.result.method == "riccati"
    md = rep.to_markdown()
    assert md.count("\n| lmi |") == 1 and md.count("\n| riccati |") == 1
    assert "nx = 4" in md
    d = json.loads(json.dumps(rep.to_dict()))
    assert set(d) == {"plant", "lmi", "riccati", "gap", "sdp_gap", "rtol", "atol", "agree", "consistent",
                      "certifies"}
    assert d["plant"]["nx"] == 4 and d["rtol"] == 1e-6
    np.testing.assert_allclose(d["riccati"]["gamma_opt"], r.gamma_opt, rtol=0)


class _FakeResult:
    """Stands in for an HinfResult (only what crosscheck reads)."""

    def __init__(self, gamma_opt, gamma, method):
        from lmihinf import Verification

        self.gamma_opt, self.gamma, self.gamma_design, self.method = gamma_opt, gamma, gamma, method
        self.verification = Verification(stable=True, spectral_abscissa=-1.0, hinf_norm=gamma,
                                         omega_peak=0.0, gamma_bound=gamma, norm_ok=True)


@pytest.mark.parametrize("g_lmi, g_ric, ach_lmi, ach_ric, agree, consistent", [
    (2.0 * (1 + 5e-7), 2.0, 2.01, 2.002, True, True),      # gap 5e-7 <= 1e-6
    (2.0 * (1 + 5e-6), 2.0, 2.01, 2.002, False, True),     # gap 5e-6 > 1e-6
    (2.5, 2.0, 2.51, 2.002, False, False),                 # riccati's K beats the LMI optimum
    (0.0, 0.0, 1e-9, 1e-9, True, True),                    # gamma_opt = 0: gap 0
])
def test_agree_and_consistent_formulas(monkeypatch, g_lmi, g_ric, ach_lmi, ach_ric, agree, consistent):
    import sys

    cc = sys.modules["lmihinf.crosscheck"]  # lmihinf.crosscheck is the function (re-export)
    fake = {"lmi": _FakeResult(g_lmi, ach_lmi, "lmi"), "riccati": _FakeResult(g_ric, ach_ric, "riccati")}
    monkeypatch.setattr(cc, "hinfsyn", lambda P, method, settings: fake[method])
    rep = cc.crosscheck(ex.mixed_sensitivity_sp211(), atol=0.0)
    big = max(g_lmi, g_ric)
    np.testing.assert_allclose(rep.gap, abs(g_lmi - g_ric) / big if big else 0.0, rtol=1e-14)
    assert rep.agree is agree and rep.consistent is consistent
    assert ("AGREE" if agree else "DISAGREE") in repr(rep).split("\n")[0]


# --------------------------------------------------------------------------------------
# agreement of the two independent methods (needs the LMI method)
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["sb10fd", "sp211", "sgc97_ex7", "sb10dd"])
def test_methods_agree_on_regular_examples(name):
    """Including the stiff S/KS mixed-sensitivity plant (weight pole at -1e-3) and SB10DD."""
    rep = crosscheck(ex.EXAMPLES[name].plant())
    assert rep.lmi.ok, rep.lmi.message
    assert rep.riccati.ok, rep.riccati.message
    assert rep.agree, repr(rep)
    assert rep.gap <= 1e-6
    assert rep.consistent


def test_methods_agree_on_gamma_zero_plant():
    rep = crosscheck(ex.python_control_hinfsyn_plant())
    assert rep.lmi.ok and rep.riccati.ok, repr(rep)
    assert rep.agree, repr(rep)


@pytest.mark.slow
@pytest.mark.parametrize("dt", [0.0, 0.1])
@pytest.mark.parametrize("seed", range(4))
def test_methods_agree_on_random_plants(seed, dt):
    P = ex.random_plant(6, 3, 2, 3, 2, rng=seed, dt=dt, d11=bool(seed % 2))
    rep = crosscheck(P)
    assert rep.agree, repr(rep)
    assert rep.consistent


def test_discrete_d12_zero_plant_solved_by_both():
    """D12 = 0 is singular for the discrete Riccati formulas (SB10DD refuses it), but the
    bilinear image has D12 = P12(-1) of full rank: the Riccati method solves it, and the
    independent LMI must find the same optimum."""
    rep = crosscheck(ex.singular_d12_plant(dt=1.0))
    assert rep.riccati.ok and rep.lmi.ok, repr(rep)
    assert rep.agree and rep.consistent, repr(rep)


@hsettings(max_examples=5, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(2, 6), nw=st.integers(2, 3), nu=st.integers(1, 2), seed=st.integers(0, 10**6),
       dt=st.sampled_from([0.0, 0.1]))
def test_property_lmi_and_riccati_agree_on_random_regular_plants(n, nw, nu, seed, dt):
    P = ex.random_plant(n, nw, nu, nu + 1, min(nw, 2), rng=seed, dt=dt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        rep = crosscheck(P)
    assert rep.lmi.ok and rep.riccati.ok, repr(rep)
    assert rep.agree, repr(rep)
    assert rep.consistent, repr(rep)


def test_report_separates_raw_sdp_polish_and_verified_norms():
    """The raw SDP value is compared with Riccati on its own (issue 13 item 5), and each
    agreement says what it certifies."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rep = crosscheck(ex.mixed_sensitivity_sp211())
    sdp = rep.lmi.gamma_sdp
    assert sdp is not None and rep.sdp_gap is not None
    b = rep.riccati.gamma_opt
    np.testing.assert_allclose(rep.sdp_gap, abs(sdp - b) / max(sdp, b), rtol=1e-12, atol=0)
    c = rep.certifies()
    assert set(c) == {"sdp_vs_riccati", "polished_vs_riccati", "verified_norms"}
    if sdp != rep.lmi.gamma_opt:
        assert "does not check the SDP" in c["polished_vs_riccati"]
    d = rep.to_dict()
    assert d["sdp_gap"] == rep.sdp_gap and d["lmi"]["gamma_sdp"] == sdp
    assert "raw SDP vs Riccati" in rep.to_markdown()
    # the verified-norm check needs neither optimiser: each norm >= the other's optimum
    assert rep.consistent
    assert rep.lmi.gamma >= b * (1 - rep.rtol) - rep.atol
