"""The high-precision reference (tests/hp_reference.py) against closed forms.

Each expected value is a textbook formula, computed independently of the reference's
grid, Hessenberg reduction and golden search; the evaluation of G itself is checked
against mpmath's own LU solve and SVD. Every test runs on both arithmetic backends
(mpmath's Hessenberg elimination and Arb's ball arithmetic), and the two are compared on
the frozen closed loops whose peaks float codes missed.
"""

import math
from pathlib import Path

import mpmath
import numpy as np
import pytest

from hp_reference import hp_hinfnorm, hp_poles, hp_sigma_max

DATA = Path(__file__).parent / "data"


@pytest.fixture(params=["mpmath", "arb"])
def backend(request):
    return request.param


def _resonance(zeta, wn):
    """wn^2 / (s^2 + 2 zeta wn s + wn^2) in companion form."""
    A = np.array([[0.0, 1.0], [-wn ** 2, -2 * zeta * wn]])
    return A, np.array([[0.0], [wn ** 2]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))


def test_first_order_lag(backend):
    # k / (s + a): peak k / a at omega = 0
    g, w = hp_hinfnorm([[-2.0]], [[1.0]], [[3.0]], [[0.0]], backend=backend)
    np.testing.assert_allclose(g, 1.5, rtol=1e-14)
    assert w == 0.0


@pytest.mark.parametrize("zeta", [1e-2, 1e-3, 1e-5])
def test_second_order_resonance_peak(zeta, backend):
    # peak 1 / (2 zeta sqrt(1 - zeta^2)) at wn sqrt(1 - 2 zeta^2)
    wn = 3.0
    g, w = hp_hinfnorm(*_resonance(zeta, wn), backend=backend)
    np.testing.assert_allclose(g, 1 / (2 * zeta * math.sqrt(1 - zeta ** 2)), rtol=1e-12)
    np.testing.assert_allclose(w, wn * math.sqrt(1 - 2 * zeta ** 2), rtol=1e-9)


def test_peak_at_infinity(backend):
    # (s + 1) / (s + 10) = 1 - 9 / (s + 10): |G| rises from 0.1 to 1 at infinity
    g, w = hp_hinfnorm([[-10.0]], [[1.0]], [[-9.0]], [[1.0]], backend=backend)
    np.testing.assert_allclose(g, 1.0, rtol=1e-14)
    assert math.isinf(w)


def test_mimo_column_with_feedthrough(backend):
    # G = [1 / (s + 1); d]: sigma_max^2 = 1 / (1 + w^2) + d^2, peak sqrt(1 + d^2) at 0
    d = 0.75
    g, w = hp_hinfnorm([[-1.0]], [[1.0]], [[1.0], [0.0]], [[0.0], [d]], backend=backend)
    np.testing.assert_allclose(g, math.sqrt(1 + d ** 2), rtol=1e-14)
    assert w == 0.0


def test_mimo_diagonal_two_resonances(backend):
    # diag of two resonances: the norm is the larger peak (zeta 1e-3 at 1, 2e-3 at 100)
    A1, B1, C1, _ = _resonance(1e-3, 1.0)
    A2, B2, C2, _ = _resonance(2e-3, 100.0)
    A = np.block([[A1, np.zeros((2, 2))], [np.zeros((2, 2)), A2]])
    B = np.block([[B1, np.zeros((2, 1))], [np.zeros((2, 1)), B2]])
    C = np.block([[C1, np.zeros((1, 2))], [np.zeros((1, 2)), C2]])
    g, w = hp_hinfnorm(A, B, C, np.zeros((2, 2)), backend=backend)
    z = 1e-3
    np.testing.assert_allclose(g, 1 / (2 * z * math.sqrt(1 - z ** 2)), rtol=1e-12)
    np.testing.assert_allclose(w, math.sqrt(1 - 2 * z ** 2), rtol=1e-9)


def test_repeated_singular_values(backend):
    # G = I2 / (s + 2) + diag(0.5, 0.5): two equal singular values at every frequency (Arb
    # does not isolate the Gram matrix's double eigenvalue), peak 1 at 0, 0.5 at infinity
    A, B, C, D = -2.0 * np.eye(2), np.eye(2), np.eye(2), 0.5 * np.eye(2)
    g, w = hp_hinfnorm(A, B, C, D, backend=backend)
    np.testing.assert_allclose(g, 1.0, rtol=1e-14)
    assert w == 0.0
    np.testing.assert_allclose(hp_sigma_max(A, B, C, D, 0.0, math.inf, backend=backend), 0.5, rtol=1e-15)


def test_entry_cancelling_to_zero(backend):
    # G = [1 / (s + 3); 1 / (s + 3) - 1 / (s + 3)]: the second entry is computed as a
    # difference that is zero (in balls: a real interval around 0 at s = 0), peak 1/3 at 0
    A, B = -3.0 * np.eye(2), np.ones((2, 1))
    C, D = np.array([[1.0, 0.0], [1.0, -1.0]]), np.zeros((2, 1))
    g, w = hp_hinfnorm(A, B, C, D, backend=backend)
    np.testing.assert_allclose(g, 1 / 3, rtol=1e-14)
    for omega in (0.0, 3.0):
        np.testing.assert_allclose(hp_sigma_max(A, B, C, D, 0.0, omega, backend=backend),
                                   1 / (9 + omega ** 2) ** 0.5, rtol=1e-14)


@pytest.mark.parametrize("a, theta", [(0.9, 0.0), (-0.95, math.pi), (0.999, 0.0)])
def test_discrete_first_order(a, theta, backend):
    # 1 / (z - a): peak 1 / (1 - |a|) at z = sign(a)
    dt = 0.1
    g, w = hp_hinfnorm([[a]], [[1.0]], [[1.0]], [[0.0]], dt=dt, backend=backend)
    np.testing.assert_allclose(g, 1 / (1 - abs(a)), rtol=1e-13)
    np.testing.assert_allclose(w, theta / dt, rtol=1e-14, atol=0)


def test_discrete_resonance(backend):
    # poles r e^{+-j phi}; H(z) = 1 / ((z - p)(z - conj p)); |H(e^{jt})| is
    # 1 / (|e^{jt} - p| |e^{jt} - conj p|), maximized numerically here in closed form of
    # t: d/dt of |e^{jt}-p|^2 |e^{jt}-conj p|^2 = 0 gives cos t = (1 + r^2) cos(phi) / (2 r)
    r, phi, dt = 0.99, 0.6, 0.5
    A = np.array([[2 * r * math.cos(phi), -r * r], [1.0, 0.0]])
    B, C, D = np.array([[1.0], [0.0]]), np.array([[0.0, 1.0]]), np.zeros((1, 1))
    ct = (1 + r * r) * math.cos(phi) / (2 * r)
    t = math.acos(ct)
    p = r * complex(math.cos(phi), math.sin(phi))
    e = complex(math.cos(t), math.sin(t))
    peak = 1 / (abs(e - p) * abs(e - p.conjugate()))
    g, w = hp_hinfnorm(A, B, C, D, dt=dt, backend=backend)
    np.testing.assert_allclose(g, peak, rtol=1e-12)
    np.testing.assert_allclose(w * dt, t, rtol=1e-9)


def test_unstable_is_inf(backend):
    assert math.isinf(hp_hinfnorm([[1e-12]], [[1.0]], [[1.0]], [[0.0]], backend=backend)[0])
    assert math.isinf(hp_hinfnorm([[1.0]], [[1.0]], [[1.0]], [[0.0]], dt=1.0, backend=backend)[0])


def test_sigma_matches_mpmath_lu_and_svd(backend):
    # the Hessenberg evaluation against mpmath's dense LU solve and SVD on A itself
    rng = np.random.default_rng(3)
    n, m, p = 6, 2, 3
    A = rng.standard_normal((n, n)) - 3 * np.eye(n)
    B, C, D = rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
    for w in (0.0, 0.37, 5.0):
        with mpmath.workdps(40):
            M = mpmath.matrix(n, n)
            for i in range(n):
                for j in range(n):
                    M[i, j] = (mpmath.mpc(0, w) if i == j else 0) - mpmath.mpf(float(A[i, j]))
            X = mpmath.matrix(n, m)
            for j in range(m):
                col = mpmath.lu_solve(M, mpmath.matrix(B[:, j].tolist()))
                for i in range(n):
                    X[i, j] = col[i]
            G = mpmath.matrix(C.tolist()) * X + mpmath.matrix(D.tolist())
            ref = max(mpmath.svd_c(G, compute_uv=False))
        np.testing.assert_allclose(hp_sigma_max(A, B, C, D, 0.0, w, backend=backend), float(ref), rtol=1e-15)


def test_poles_of_exactly_converted_matrix(backend):
    # 1 + 2^-52 is kept exactly: the eigenvalues of diag(-(1 + 2^-52), -1) differ
    a = -(1 + 2.0 ** -52)
    lam = sorted(float(mpmath.re(z)) for z in hp_poles(np.diag([a, -1.0]), backend=backend))
    assert lam[0] == a and lam[1] == -1.0


@pytest.mark.parametrize("name", ["tf1_lmi_closed_loop", "lag2_w1sq_riccati_closed_loop",
                                  "twomass_w1sq_sampled_riccati_closed_loop"])
def test_backends_agree_on_missed_peak_loops(name):
    # two independent arithmetics (pure-Python Hessenberg elimination; Arb's LU in balls)
    # on loops with clustered slow poles, cond(A) up to 8e10
    d = np.load(DATA / f"{name}.npz")
    sysdata = [d[k] for k in ("A", "B", "C", "D")] + [float(d["dt"]) if "dt" in d else 0.0]
    g_mp, w_mp = hp_hinfnorm(*sysdata, backend="mpmath")
    g_arb, w_arb = hp_hinfnorm(*sysdata, backend="arb")
    np.testing.assert_allclose(g_arb, g_mp, rtol=1e-14)
    np.testing.assert_allclose(w_arb, w_mp, rtol=1e-6)


def test_arb_raises_precision_on_ill_conditioned_realization(monkeypatch):
    # a random stable 20-state system in a similar realization with cond(T) = 1e10: Arb's
    # elimination at the base precision leaves 3 digits there (measured), so the value is
    # right only if the preconditioned solve and the doubled precision take over
    import hp_reference

    rng = np.random.default_rng(7)
    n = 20
    A = rng.standard_normal((n, n))
    A -= (max(np.linalg.eigvals(A).real) + 0.1) * np.eye(n)
    B, C, D = rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.zeros((1, 1))
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    T = U @ np.diag(np.logspace(0, -10, n)) @ V
    Ti = np.linalg.inv(T)
    sysdata = (Ti @ A @ T, Ti @ B, C @ T, D, 0.0)
    for w in (0.0, 1.0, 30.0):
        ref = hp_sigma_max(*sysdata, w, dps=50, backend="mpmath")
        np.testing.assert_allclose(hp_sigma_max(*sysdata, w, backend="arb"), ref, rtol=1e-14)
    first = next(hp_reference._arb_attempts())
    monkeypatch.setattr(hp_reference, "_arb_attempts", lambda: iter([first]))
    with pytest.raises(ValueError, match="not determined"):
        hp_sigma_max(*sysdata, 1.0, backend="arb")
