"""h2norm on the realizations that broke the plain Gramian formula (independent review,
2026-12-18): exact state scalings (0 instead of 1.5811) and a similarity of condition
1e6 (3e-3 off). References: the closed form of a second-order mode, and the Lyapunov
equation solved by mpmath (Kronecker form, 40 digits) on the same floats."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import lmihinf


def _mp_h2(A, B, C, D, dt, dps=40):
    """sqrt(trace(C P C^T) [+ trace(D D^T)]) with P from the Kronecker form, in mpmath."""
    with mp.workdps(dps):
        n = A.shape[0]
        Am = mp.matrix(A.tolist())
        I = mp.eye(n)
        K = mp.zeros(n * n, n * n)
        for i in range(n):
            for j in range(n):
                for k in range(n):
                    for l in range(n):
                        if dt:
                            v = Am[i, k] * Am[j, l] - (1 if (i == k and j == l) else 0)
                        else:
                            v = Am[i, k] * I[j, l] + I[i, k] * Am[j, l]
                        K[i * n + j, k * n + l] = v
        BB = mp.matrix(B.tolist()) * mp.matrix(B.tolist()).T
        rhs = mp.matrix([-BB[i, j] for i in range(n) for j in range(n)])
        p = mp.lu_solve(K, rhs)
        P = mp.matrix(n, n)
        for i in range(n):
            for j in range(n):
                P[i, j] = p[i * n + j]
        Cm = mp.matrix(C.tolist())
        val = sum((Cm * P * Cm.T)[i, i] for i in range(C.shape[0]))
        if dt:
            val += sum(mp.mpf(float(x)) ** 2 for x in np.ravel(D))
        return float(mp.sqrt(val))


@pytest.mark.parametrize("k", [0, 20, 40, 60])
def test_second_order_mode_in_exactly_scaled_states(k):
    zeta, wn = 0.1, 1.0
    A = np.array([[0.0, 1.0], [-wn ** 2, -2 * zeta * wn]])
    B, C = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    s = np.array([1.0, 2.0 ** k])   # x = diag(s) x': exact in floating point
    As, Bs, Cs = A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :]
    exact = 1.0 / np.sqrt(4 * zeta * wn ** 3)
    np.testing.assert_allclose(lmihinf.h2norm((As, Bs, Cs, np.zeros((1, 1)))), exact, rtol=1e-14, atol=0)


def _random_stable(rng, n, dt):
    A = rng.standard_normal((n, n))
    if dt:
        A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    else:
        A -= (max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), rng.standard_normal((2, 2))


@pytest.mark.parametrize("dt", [0.0, 0.5])
@pytest.mark.parametrize("cond", [1e3, 1e6])
def test_badly_conditioned_similarity_against_40_digits_on_the_same_floats(dt, cond):
    rng = np.random.default_rng(11)
    n = 5
    A, B, C, D = _random_stable(rng, n, dt)
    Q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    T = Q1 @ np.diag(np.logspace(0, np.log10(cond), n)) @ Q2
    Ti = np.linalg.inv(T)
    A2, B2, C2 = Ti @ A @ T, Ti @ B, C @ T
    D2 = D if dt else np.zeros_like(D)
    got = lmihinf.h2norm((A2, B2, C2, D2, dt) if dt else (A2, B2, C2, D2))
    np.testing.assert_allclose(got, _mp_h2(A2, B2, C2, D2, dt), rtol=1e-13, atol=0)


@pytest.mark.parametrize("k", [0, 30, 60])
def test_discrete_states_scaled_apart(k):
    rng = np.random.default_rng(3)
    A, B, C, D = _random_stable(rng, 6, 1.0)
    s = 2.0 ** np.linspace(0, k, 6).round()
    As, Bs, Cs = A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :]
    ref = _mp_h2(A, B, C, D, 1.0)
    np.testing.assert_allclose(lmihinf.h2norm((As, Bs, Cs, D, 1.0)), ref, rtol=1e-13, atol=0)


@pytest.mark.parametrize("shape_b, shape_c", [((2, 0), (1, 2)), ((2, 1), (0, 2)), ((2, 0), (0, 2))])
def test_unstable_system_with_an_empty_port_has_infinite_norms(shape_b, shape_c):
    # the documented rule: inf for an unstable A whether or not its modes reach the ports
    A = np.eye(2)
    B, C = np.ones(shape_b), np.ones(shape_c)
    D = np.zeros((shape_c[0], shape_b[1]))
    assert lmihinf.hinfnorm((A, B, C, D))[0] == np.inf
    assert lmihinf.h2norm((A, B, C, D)) == np.inf
    # and a stable one with an empty port is 0
    assert lmihinf.hinfnorm((-A, B, C, D))[0] == 0.0
    assert lmihinf.h2norm((-A, B, C, D)) == 0.0


@pytest.mark.parametrize("scale", [1e-160, 1e-170, 1e150])
def test_h2norm_of_a_tiny_or_huge_system_does_not_underflow(scale):
    # trace(C P C^T) scales as |B|^2 |C|^2: 1e-160 lost 4 digits and 1e-170 gave 0
    A = np.array([[0.0, 1.0], [-1.0, -0.2]])
    B, C = np.array([[0.0], [1.0]]) * scale, np.array([[1.0, 0.0]])
    np.testing.assert_allclose(lmihinf.h2norm((A, B, C, np.zeros((1, 1)))), scale / np.sqrt(0.4), rtol=1e-14, atol=0)


def test_canonical_balancing_gives_bit_identical_data_under_exact_rescalings():
    # lmihinf._balance.io_scaling(canonical=True): the property the LMI initial scaling
    # relies on (tests/test_mixed.py); xGEBAL alone stops within a factor 2 of balance,
    # wherever it started
    from lmihinf._balance import io_scaling

    rng = np.random.default_rng(0)
    for A, B, C in ((rng.standard_normal((4, 4)), rng.standard_normal((4, 2)), rng.standard_normal((2, 4))),
                    (np.array([[0.0, 1, 0], [0, 0, 1], [-6, -11, -6]]), np.array([[0.0], [0], [1]]),
                     np.array([[1.0, 0, 0]]))):
        n = A.shape[0]
        s0 = io_scaling(A, (B,), (C,), canonical=True)
        ref = (A * s0[None, :] / s0[:, None], B / s0[:, None], C * s0[None, :])
        for k in (1, 7, 20, 40):
            d = 2.0 ** np.round(np.linspace(0, k, n))
            Ad, Bd, Cd = A * d[None, :] / d[:, None], B / d[:, None], C * d[None, :]
            s = io_scaling(Ad, (Bd,), (Cd,), canonical=True)
            for got, want in zip((Ad * s[None, :] / s[:, None], Bd / s[:, None], Cd * s[None, :]), ref):
                np.testing.assert_array_equal(got, want)
