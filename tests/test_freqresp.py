"""The twice-precision product of the exact frequency response against exact rationals."""

from fractions import Fraction

import numpy as np
import pytest

from lmihinf import _freqresp as fr


def _exact(M, X, terms):
    """``M X + sum(terms)`` in exact rational arithmetic of the floats: (k, r, c) Fractions."""
    k, n, c = X.shape
    r = M.shape[0]
    F = np.vectorize(Fraction, otypes=[object])
    Mq, Xq = F(M), F(X)
    out = np.empty((k, r, c), object)
    for a in range(k):
        for i in range(r):
            for j in range(c):
                s = sum((Mq[i, t] * Xq[a, t, j] for t in range(n)), Fraction(0))
                out[a, i, j] = s + sum((Fraction(T[a, i, j]) for T in terms), Fraction(0))
    return out


@pytest.mark.parametrize("n", [1, 3, 17, 130])
def test_dot2_is_exact_to_twice_the_precision(n):
    # badly scaled factors (entries over 16 decades) and terms that cancel the product to
    # ~1e-12 of its size: the cases where a plain product loses every digit
    rng = np.random.default_rng(n)
    r, k, c = 4, 2, 3
    M = rng.standard_normal((r, n)) * 10.0 ** rng.uniform(-8, 8, (r, n))
    X = rng.standard_normal((k, n, c)) * 10.0 ** rng.uniform(-8, 8, (k, n, c))
    plain = np.einsum("rn,knc->krc", M, X)
    T1 = -plain
    T2 = plain * rng.uniform(-1e-12, 1e-12, plain.shape)
    got = fr._dot2(M, X, (T1, T2))
    ref = _exact(M, X, (T1, T2))
    scale = np.einsum("rn,knc->krc", np.abs(M), np.abs(X)) + np.abs(T1) + np.abs(T2)
    err = np.abs(np.vectorize(lambda g, q: float(Fraction(g) - q))(got, ref))
    refv = np.abs(np.vectorize(float)(ref))
    # one rounding of the result, and the remainders of the splitting negligible
    assert np.all(err <= 2 * fr._EPS * refv + 1e-30 * scale)
    # and far below what double precision gives
    assert np.max(err / scale) < 1e-26
