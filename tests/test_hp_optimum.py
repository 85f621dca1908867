"""gamma_opt of both methods against the 50-digit Glover-Doyle optimum (tests/hp_riccati.py).

The reference decides the existence conditions at 50 digits on the float data as given,
in their normalization-free form, with no code of lmihinf. It is checked here against a
closed form (Parrott's bound, when the states cannot help), a peer whose controller is
verified by the 30-digit norm (SLICOT SB10FD at the reference's upper end), and its own
invariance under a change of state, input and output coordinates.

A method's ``gamma_opt`` is within ``rtol`` of the optimum when the reference calls
``gamma_opt (1 + rtol)`` feasible and ``gamma_opt (1 - rtol)`` infeasible: two
evaluations, no bisection.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import stress_synthesis as ss
import lmihinf
from hp_riccati import hp_feasible
from lmihinf import GeneralizedPlant, examples


def _blocks(P):
    b = {k: np.asarray(v, float) for k, v in P.blocks.items()}
    b["dt"] = P.dt
    return b


def _member(key):
    m = next(m for m in ss.members() if m.key == key)
    pl = ss.build_plant(m)
    return GeneralizedPlant.from_statespace(pl if pl[4] > 0 else pl[:4], 1, 1)


_PLANTS = {
    "sgc97_ex7": lambda: examples.EXAMPLES["sgc97_ex7"].plant(),
    "sp211": lambda: examples.EXAMPLES["sp211"].plant(),
    "dc_motor": examples.dc_motor_mixsyn,
    # a sampled near-integrator (weight pole at z = 1 - 1e-9), both realizations
    "lag2_sampled_augw": lambda: _member("lag2/A=1e-08/W1/W2=lead/SKS/dt=0.01/augw"),
    "lag2_sampled_similar": lambda: _member("lag2/A=1e-08/W1/W2=lead/SKS/dt=0.01/similar"),
    # a lightly damped two-mass plant sampled at 1 ms (its bilinear image alone was
    # refused by the Riccati method's assumption report, the discrete plant is not)
    "twomass_sampled": lambda: _member("twomass/A=1e-06/W1/W2=lead/SKS/dt=0.001/augw"),
    # a squared weight: a double pole at -1e-3
    "lag3_w1sq": lambda: _member("lag3/A=0.0001/W1^2/W2=const/SKS/dt=0/augw"),
}


def _within(P, g, rtol):
    b = _blocks(P)
    return hp_feasible(b, g * (1.0 + rtol)), not hp_feasible(b, g * (1.0 - rtol))


# --- the reference itself ----------------------------------------------------------------

def test_reference_is_parrotts_bound_when_the_states_cannot_help():
    # a decoupled stable state (B = 0, C = 0): gamma* = max(||(I - P12) D11||,
    # ||D11 (I - P21)||) (Parrott's theorem), computed here by numpy's SVD
    rng = np.random.default_rng(7)
    D11 = rng.standard_normal((3, 3))
    D12 = rng.standard_normal((3, 1))
    D21 = rng.standard_normal((1, 3))
    Q12 = np.linalg.qr(D12, mode="complete")[0][:, 1:]
    Q21 = np.linalg.qr(D21.T, mode="complete")[0][:, 1:]
    g = max(np.linalg.norm(Q12.T @ D11, 2), np.linalg.norm(D11 @ Q21, 2))
    b = dict(A=np.array([[-1.0]]), B1=np.zeros((1, 3)), B2=np.zeros((1, 1)), C1=np.zeros((3, 1)),
             C2=np.zeros((1, 1)), D11=D11, D12=D12, D21=D21, dt=0.0)
    assert hp_feasible(b, g * (1 + 1e-12)) and not hp_feasible(b, g * (1 - 1e-12))


def test_reference_upper_end_is_achieved_by_a_verified_peer_controller():
    # SLICOT SB10FD at a level the reference calls feasible, 1e-6 above the optimum (1e-8
    # above, its central controller has gains of 1e10 and misses the level by 4e-8): its
    # closed loop's 30-digit norm reaches that level (a central controller's peak equals
    # gamma up to round-off, stress_synthesis._REACHED)
    slycot = pytest.importorskip("slycot")
    P = examples.EXAMPLES["sp211"].plant()
    g = lmihinf.hinfsyn(P, method="riccati").gamma_opt * (1 + 1e-6)
    assert hp_feasible(_blocks(P), g)
    S = P.to_statespace()
    A, B, C, D = (np.asarray(M, float) for M in (S.A, S.B, S.C, S.D))
    Ak, Bk, Ck, Dk, _ = slycot.sb10fd(A.shape[0], B.shape[1], C.shape[0], 1, 1, g, A, B, C, D, 1e-10)
    assert ss.hp_norm((A, B, C, D, 0.0), (Ak, Bk, Ck, Dk)) <= g * (1 + ss._REACHED)  # textbook LFT


def test_reference_is_invariant_under_coordinate_changes():
    rng = np.random.default_rng(11)
    P = examples.EXAMPLES["sgc97_ex7"].plant()
    g = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    b = _blocks(P)
    T = rng.standard_normal((P.nx, P.nx)) + 3 * np.eye(P.nx)
    Ti = np.linalg.inv(T)
    ru, ry = 3.0, 0.25   # input and output scalings: the optimum does not depend on them
    c = dict(A=Ti @ b["A"] @ T, B1=Ti @ b["B1"], B2=Ti @ b["B2"] * ru, C1=b["C1"] @ T, C2=ry * b["C2"] @ T,
             D11=b["D11"], D12=b["D12"] * ru, D21=ry * b["D21"], dt=0.0)
    for rel in (1e-7, -1e-7):
        assert hp_feasible(b, g * (1 + rel)) == hp_feasible(c, g * (1 + rel)) == (rel > 0)


# --- the methods against it ----------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(_PLANTS))
def test_riccati_gamma_opt_within_1e_8_of_the_50_digit_optimum(name):
    P = _PLANTS[name]()
    assert _within(P, _method(P, "riccati").gamma_opt, 1e-8) == (True, True)


def _method(P, method):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        return lmihinf.hinfsyn(P, method=method)


@pytest.mark.parametrize("name", sorted(_PLANTS))
def test_lmi_bracket_and_gamma_opt_against_the_50_digit_optimum(name):
    # gamma_opt within 1e-6, and the certified bracket: the reference calls gamma_lower
    # infeasible
    P = _PLANTS[name]()
    r = _method(P, "lmi")
    assert r.verification.passed
    assert _within(P, r.gamma_opt, 1e-6) == (True, True)
    assert r.gamma_lower is not None and r.gamma_lower <= r.gamma_opt <= r.gamma
    assert not hp_feasible(_blocks(P), r.gamma_lower)


def test_defective_weight_pole_after_a_similarity():
    # lag3/W1^2: a double weight pole at -1e-3 (defective) after a similarity with
    # cond(T) = 100. The 50-digit optimum of the float data is 2.0440079655, the augw
    # realization's; double precision splits the pole into -9.97e-4 +- 7.2e-4j in these
    # coordinates, and the Riccati gamma_opt was 6.6e-6 below the optimum until the
    # method worked in Schur coordinates (lmihinf/riccati/_normalize.py)
    P = _member("lag3/A=0.0001/W1^2/W2=const/SKS/dt=0/similar")
    g = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    assert _within(P, g, 1e-8) == (True, True)
