"""The Riccati method on the synthesis stress family (issue 13 items 3 and 4).

Every claim is judged by references independent of lmihinf's synthesis code: SLICOT
(SB10FD / SB10DD) controllers at given levels and the 30-digit norm of
``hp_reference.hp_hinfnorm`` on closed loops formed by the textbook LFT of
``stress_synthesis.closed_loop``. The CI subset checks, per member:

- never optimistic: ``result.gamma`` >= the 30-digit norm of the returned loop (1e-8);
- never above a verified level: no SLICOT controller at ``gamma_opt (1 - 1e-6)`` or
  ``gamma_opt (1 - 1e-8)`` has a 30-digit norm below that level;
- the same optimum (1e-8) for two realizations of one transfer function.

The full family (``-m slow``, also run by ``benchmarks/trust.py``) compares
``gamma_opt`` with the bisection reference :func:`stress_synthesis.reference_gamma`.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import stress_synthesis as ss
import lmihinf
from lmihinf import GeneralizedPlant, LmihinfError, hinfsyn

FAST = ss.fast_members()


def _plant(m):
    pl = ss.build_plant(m)
    P = GeneralizedPlant.from_statespace(pl[:4] if pl[4] == 0 else pl, 1, 1)
    return pl, P


def _riccati(P):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return hinfsyn(P, method="riccati")


def _K(r):
    return (np.asarray(r.K.A), np.asarray(r.K.B), np.asarray(r.K.C), np.asarray(r.K.D))


@pytest.mark.parametrize("m", FAST, ids=[m.key for m in FAST])
def test_claim_is_never_optimistic(m):
    pl, P = _plant(m)
    r = _riccati(P)
    true = ss.hp_norm(pl, _K(r))
    assert np.isfinite(true)
    assert r.gamma >= true * (1.0 - 1e-8), (r.gamma, true)
    assert r.gamma_opt <= r.gamma * (1.0 + 1e-12)


@pytest.mark.parametrize("m", FAST, ids=[m.key for m in FAST])
def test_optimum_never_above_a_verified_level(m):
    pl, P = _plant(m)
    g = _riccati(P).gamma_opt
    for rel in (1e-6, 1e-8):
        level = g * (1.0 - rel)
        for K in ss._builders(pl, level):
            v = ss.hp_norm(pl, K)
            assert not v <= level, (
                f"a controller of 30-digit norm {v!r} exists below gamma_opt = {g!r}")
            break    # SLICOT's controller only: lmihinf's own at that level is not a referee


_PAIRS = [m for m in FAST if m.realization == "augw"
          and any(o.realization == "similar" and o.key.replace("similar", "augw") == m.key for o in FAST)]


@pytest.mark.parametrize("m", _PAIRS, ids=[m.key for m in _PAIRS])
def test_same_optimum_in_two_realizations(m):
    other = ss.Member(m.g, m.A, m.squared, m.w2, m.kind, m.dt, "similar")
    g1 = _riccati(_plant(m)[1]).gamma_opt
    g2 = _riccati(_plant(other)[1]).gamma_opt
    np.testing.assert_allclose(g2, g1, rtol=1e-8, atol=0)


def test_similar_realization_of_a_sampled_near_integrator_is_not_refused():
    # W1's pole at z = 1 - 1e-9 (s = -1e-7 sampled at 10 ms) is an invariant zero of
    # (A, B1, C2, D21); after a similarity with cond(T) = 100 the realization's C2 is 1e2
    # times larger than its A, and the zero, computed to 4e-14 (eigenvalue condition 32),
    # was called "on the unit circle" with its neighbour at 0.999 -- the Riccati method
    # refused the plant and the LMI's gamma_opt was 1.9405 (trust.json, 2026-12-18). Both
    # realizations must give the Riccati optimum (1e-8 apart), the LMI the same gamma_opt
    # (1e-6), and every claim must hold against the 30-digit norm
    pair = [ss.Member("lag2", 1e-8, False, "lead", "SKS", 0.01, real) for real in ("augw", "similar")]
    opts = []
    for m in pair:
        pl, P = _plant(m)
        assert lmihinf.check_assumptions(P)["zeros_21"].passed
        r = _riccati(P)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", lmihinf.NumericalWarning)
            rl = lmihinf.hinfsyn(P, method="lmi")
        for res in (r, rl):
            assert res.verification.passed
            assert res.gamma >= ss.hp_norm(pl, _K(res)) * (1.0 - 1e-8)
        opts.append((r.gamma_opt, rl.gamma_opt))
    np.testing.assert_allclose(opts[1][0], opts[0][0], rtol=1e-8, atol=0)
    np.testing.assert_allclose([opts[0][1], opts[1][1]], [opts[0][0]] * 2, rtol=1e-6, atol=0)


@pytest.mark.parametrize("m", ss.singular_members(), ids=lambda m: m.key)
def test_singular_member_gets_a_specific_exception(m):
    pl, P = _plant(m)
    with pytest.raises(ss.NoReference):
        ss.reference_gamma(pl, max_iter=12)
    with pytest.raises(LmihinfError, match="detectable|imaginary|unit circle|assumption"):
        _riccati(P)


def test_dc_motor_optimum_matches_robustandoptimalcontrol():
    """RobustAndOptimalControl.jl's DC motor (its test suite: gamma* ~ 4.4632)."""
    from lmihinf import examples

    P = examples.dc_motor_mixsyn()
    r = _riccati(P)
    assert abs(r.gamma_opt - 4.4632) <= 5e-5
    assert r.verification.passed


def _two_weight_members():
    return [m for m in ss.members() if m.realization == "augw"]


@pytest.mark.slow
@pytest.mark.parametrize("m", _two_weight_members(), ids=lambda m: m.key)
def test_full_family_against_reference(m):
    """gamma_opt never above the bisection reference (1e-8) and the claim never optimistic;
    a plant without any reference level must be refused with a specific exception. A
    double weight pole that double precision cannot tell from the boundary
    (ss.unresolved_boundary_pole, a closed form) may be refused by the Riccati method with
    the boundary assumption named (a boundary zero of the w-to-y channel, or the weight's
    mode itself on the boundary); the LMI method then either raises a specific exception
    or returns a controller whose claim holds at 30 digits (lag1/A=1e-6/W1^2/const/SKS/
    dt=1e-3: LMI 1.6414 verified, while the builders of the reference reached only 1.4e4;
    pole1e-5/A=1e-8/W1^2/const/dt=0.1, a DC weight gain of 1e16 and three modes within
    3e-9 of z = 1: SolverError, the reference's builders only at 5e15)."""
    pl, P = _plant(m)
    try:
        ref = ss.reference_gamma(pl)
    except ss.NoReference:
        with pytest.raises(LmihinfError):
            _riccati(P)
        return
    try:
        r = _riccati(P)
    except lmihinf.AssumptionError as exc:
        if not ss.unresolved_boundary_pole(m):
            raise
        assert "boundary" in str(exc)   # a mode or a zero on the stability boundary
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", lmihinf.NumericalWarning)
                r = hinfsyn(P, method="lmi")
        except LmihinfError:
            return   # singular at the data's precision: a specific exception is allowed
        assert r.verification.passed
        assert r.gamma >= ss.hp_norm(pl, _K(r)) * (1.0 - 1e-8)
        return
    assert r.gamma_opt <= ref.gamma * (1.0 + 1e-8)
    assert r.gamma >= ss.hp_norm(pl, _K(r)) * (1.0 - 1e-8)


def test_sampled_near_integrator_is_designed_not_refused():
    # a sampled weight pole at z = 1 - 1e-10 (s = -1e-7 at dt = 1 ms): 1 - |z| is below
    # axis_rtol, but its bilinear image is as far from the axis as the continuous pole (a
    # damping of 1), and the mode is resolved at the data's precision. The Riccati method
    # must neither claim "no stabilizing controller exists" nor refuse the plant: its claim
    # is the 30-digit norm of its controller and gamma_opt is not above the verified
    # bisection reference; the LMI method designs a verified controller too
    m = next(m for m in ss.members() if m.key == "lag2/A=1e-08/W1/W2=lead/SKST/dt=0.001/augw")
    pl, P = _plant(m)
    r = _riccati(P)
    assert r.verification.passed
    assert r.gamma >= ss.hp_norm(pl, _K(r)) * (1.0 - 1e-8)
    assert r.gamma_opt <= ss.reference_gamma(pl).gamma * (1.0 + 1e-8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        r = lmihinf.hinfsyn(P, method="lmi")
    assert r.verification.passed
    assert r.gamma >= ss.hp_norm(pl, _K(r)) * (1.0 - 1e-8)


def test_unresolved_boundary_pole_classification():
    # the closed form behind the refusals the full family allows: a double weight pole
    # 5e-11 (singular_members) or 5e-9 inside z = 1 is unresolved, a simple one is not,
    # and neither is a double pole well inside (1e-2 A at 0.1 s)
    find = {m.key: m for m in ss.members()}
    assert all(ss.unresolved_boundary_pole(m) for m in ss.singular_members())
    assert ss.unresolved_boundary_pole(find["lag1/A=1e-06/W1^2/W2=const/SKS/dt=0.001/augw"])
    assert not ss.unresolved_boundary_pole(find["lag2/A=1e-08/W1/W2=lead/SKS/dt=0.01/similar"])
    assert not ss.unresolved_boundary_pole(find["pole1e-5/A=1e-08/W1/W2=const/SKS/dt=0/augw"])
    assert not ss.unresolved_boundary_pole(find["lag3/A=0.01/W1^2/W2=const/SKST/dt=0.1/augw"])


def test_controller_from_the_balanced_coordinates_when_the_schur_one_fails():
    # lmihinf.riccati._coordinates: a double weight pole at -1e-8 (lag2/A=1e-8/W1^2,
    # continuous): the central controller from the Schur coordinates' X_inf, Y_inf fails
    # verification at every backoff (norm 1.83 for a bound of 1.474); the one from the
    # balanced coordinates at the first backoff is verified, and its claim holds at 30 digits
    m = next(m for m in ss.members() if m.key == "lag2/A=1e-08/W1^2/W2=const/SKS/dt=0/augw")
    pl, P = _plant(m)
    r = _riccati(P)
    assert r.stats["coordinates"] == "balanced" and r.stats["backoff"] == lmihinf.DEFAULT_SETTINGS.riccati_backoff
    assert any("Schur coordinates" in n for n in r.stats["notes"])
    assert r.gamma >= ss.hp_norm(pl, _K(r)) * (1.0 - 1e-8)
