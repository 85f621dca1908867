r"""Synthesis stress family (issue 13 item 4) and its independent reference optimum.

Members are mixed-sensitivity plants built by ``control.augw`` from

- ``G``: a first-, second- and third-order lag, the DC motor with a pole at -1e-5
  (RobustAndOptimalControl.jl's test plant), a lightly damped two-mass system;
- ``W1 = (s/M + wb)/(s + wb A)`` with ``A`` from 1e-2 down to 1e-8 (a near-integrator),
  or its square ``W1^2``;
- ``W2`` a constant or a lead; S/KS (``augw(G, W1, W2)``) or S/KS/T (a constant ``W3``);
- continuous, or ZOH-sampled with ``dt`` from 1e-3 to 0.1 s;
- two realizations of the same transfer function: ``augw`` as built, and the same after
  a seeded random state similarity (condition number 1e2).

Reference (:func:`reference_gamma`): a bisection on gamma that accepts a level only when a
controller built there gives a closed loop whose norm, evaluated independently, is
below the level. The controllers are built by SLICOT (SB10FD continuous, SB10DD
discrete: Glover-Doyle formulas at a given gamma, no code of lmihinf), with lmihinf's
Riccati central controller at that gamma as a second builder (acceptance, not the
builder, makes the reference independent). The bisection is steered by the float
norm of :func:`lmihinf.hinfnorm` (fast), with the high-precision norm of
:func:`hp_reference.hp_hinfnorm` (mpmath, 30 digits, the closed loop *as given* in
floats, formed here by the textbook LFT formulas, not by ``lmihinf.plant``) deciding
where the float norm is within 1e-6 above the level; the reference value is the
high-precision norm of the best controller found. It is therefore an *upper bound* on
the optimum (a level at which a verified controller exists); the lower end of the final
bracket (no builder reached it: not a proof of infeasibility) is reported too. Plants on
which no builder reaches any level raise :class:`NoReference` (singular at the data's
precision, e.g. a doubled weight pole 5e-11 inside the unit circle).
"""

from __future__ import annotations

import math
import warnings
import zlib
from dataclasses import dataclass

import control
import numpy as np

__all__ = ["Member", "members", "fast_members", "singular_members", "unresolved_boundary_pole",
           "build_plant", "reference_gamma",
           "closed_loop", "hp_norm", "RefResult", "NoReference"]

# G(s): name -> (num, den)
_PLANTS = {
    "lag1": ([10.0], [1.0, 1.0]),
    "lag2": ([200.0], np.polymul([10.0, 1.0], [0.05, 1.0])),
    "lag3": ([200.0], np.polymul([10.0, 1.0], np.polymul([0.05, 1.0], [0.05, 1.0]))),
    "pole1e-5": ([11.2], np.polymul([1.0, 0.12], [1.0, 1e-5])),
    # two masses coupled by a spring, force on mass 1, position of mass 2, viscous damping
    # on mass 1: a mode at 5 rad/s with damping ratio 0.01
    "twomass": ([25.0 * 0.5], np.polymul([1.0, 0.5], [1.0, 2 * 0.01 * 5.0, 25.0])),
}
# bandwidth of W1 per plant (rad/s): below the plant's crossover region
_WB = {"lag1": 5.0, "lag2": 10.0, "lag3": 10.0, "pole1e-5": 20.0 * 1.5 / 10, "twomass": 1.0}
_AS = (1e-2, 1e-4, 1e-6, 1e-8)
_DTS = (0.0, 1e-3, 1e-2, 0.1)


@dataclass(frozen=True)
class Member:
    """One plant of the family; ``key`` names it."""

    g: str
    A: float
    squared: bool
    w2: str          # "const" | "lead"
    kind: str        # "SKS" | "SKST"
    dt: float
    realization: str  # "augw" | "similar"

    @property
    def key(self):
        return (f"{self.g}/A={self.A:g}/{'W1^2' if self.squared else 'W1'}/W2={self.w2}/"
                f"{self.kind}/dt={self.dt:g}/{self.realization}")


def members():
    """The full family (every combination)."""
    out = []
    for g in _PLANTS:
        for A in _AS:
            for sq in (False, True):
                for w2 in ("const", "lead"):
                    for kind in ("SKS", "SKST"):
                        for dt in _DTS:
                            for real in ("augw", "similar"):
                                out.append(Member(g, A, sq, w2, kind, dt, real))
    return out


def fast_members():
    """A CI subset: the sampled S/KS/T pair of issue 13 (z = 0.9999), the pole at -1e-5 with
    a 1e-8 weight, the lightly damped two-mass plant; see :func:`singular_members`."""
    return [
        Member("lag3", 1e-4, False, "const", "SKST", 0.1, "augw"),
        Member("lag3", 1e-4, False, "const", "SKST", 0.1, "similar"),
        Member("pole1e-5", 1e-8, False, "const", "SKS", 0.0, "augw"),
        Member("twomass", 1e-6, False, "const", "SKST", 0.0, "augw"),
    ]


def singular_members():
    """Members singular at the data's precision: W1^2 with A = 1e-8 sampled at 1 ms puts a
    double weight pole 5e-11 inside the unit circle, which round-off splits by ~1e-8 (the
    square root of eps): neither SLICOT nor lmihinf can tell it from a pole on the circle."""
    return [Member("lag1", 1e-8, True, "lead", "SKS", 1e-3, "similar")]


def unresolved_boundary_pole(m):
    """True when the member's weight pole is closer to the stability boundary than double
    precision resolves a pole of its multiplicity (a closed form, not lmihinf's test).

    A defective eigenvalue of multiplicity ``k`` moves by ``(kappa eps)^(1/k)`` under a
    perturbation of the data of ``kappa eps`` (``kappa`` = 1 as built, the similarity's
    condition number 1e2 for the "similar" realization): a double pole (W1^2) within
    ``sqrt(kappa eps)`` of z = 1 -- or, continuous, within that fraction of the plant's
    fastest pole of s = 0 -- is on the boundary for any double-precision method, and
    a method resting on the boundary assumption may refuse it (the singular_members
    case is the extreme one). Simple weight poles (W1) are always resolved.
    """
    k = 2 if m.squared else 1
    resolution = ((1e2 if m.realization == "similar" else 1.0) * np.finfo(float).eps) ** (1.0 / k)
    wb = _WB[m.g]
    if m.dt > 0:
        distance = -math.expm1(-wb * m.A * m.dt)
    else:
        distance = wb * m.A / max(np.max(np.abs(np.roots(_PLANTS[m.g][1]))), wb, 1.0)
    return distance < resolution


def _tf(num, den):
    return control.tf(np.atleast_1d(num).astype(float), np.atleast_1d(den).astype(float))


def build_plant(m):
    """``(A, B, C, D, dt)`` of the member's generalized plant (nmeas = ncon = 1)."""
    G = _tf(*_PLANTS[m.g])
    wb, M = _WB[m.g], 1.5
    W1 = _tf([1.0 / M, wb], [1.0, wb * m.A])
    if m.squared:
        W1 = W1 * W1
    W2 = _tf([1.0], [1.0]) if m.w2 == "const" else _tf([1.0, 1.0], [0.1, 10.0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        args = [control.ss(G), control.ss(W1), control.ss(W2)]
        if m.kind == "SKST":
            args.append(control.ss(_tf([0.5], [1.0])))
        P = control.augw(*args)
        if m.dt > 0:
            P = control.c2d(P, m.dt, "zoh")
    A, B, C, D = (np.asarray(X, float) for X in (P.A, P.B, P.C, P.D))
    if m.realization == "similar":
        rng = np.random.default_rng(zlib.crc32(m.key.replace("/similar", "").encode()))
        n = A.shape[0]
        Q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
        Q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
        T = Q1 @ np.diag(np.logspace(0, 2, n)) @ Q2
        Ti = np.linalg.inv(T)
        A, B, C = Ti @ A @ T, Ti @ B, C @ T
    return A, B, C, D, float(m.dt)


def closed_loop(plant, K, nmeas=1, ncon=1):
    """Textbook LFT ``F_l(P, K)`` with ``u = K y`` (positive feedback), K = (Ak, Bk, Ck, Dk)."""
    A, B, C, D, _ = plant
    n = A.shape[0]
    nw, nz = B.shape[1] - ncon, C.shape[0] - nmeas
    B1, B2 = B[:, :nw], B[:, nw:]
    C1, C2 = C[:nz], C[nz:]
    D11, D12, D21, D22 = D[:nz, :nw], D[:nz, nw:], D[nz:, :nw], D[nz:, nw:]
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.asarray(X, float)) for X in K)
    nk = Ak.shape[0]
    Ak, Bk, Ck = Ak.reshape(nk, nk), Bk.reshape(nk, nmeas), Ck.reshape(ncon, nk)
    # u = Ck xk + Dk y, y = C2 x + D21 w + D22 u  =>  u = M (Ck xk + Dk C2 x + Dk D21 w)
    M = np.linalg.inv(np.eye(ncon) - Dk @ D22)
    Cu = np.hstack([M @ Dk @ C2, M @ Ck])
    Du = M @ Dk @ D21
    Cy = np.hstack([C2, np.zeros((nmeas, nk))]) + D22 @ Cu
    Dy = D21 + D22 @ Du
    Acl = np.block([[A, np.zeros((n, nk))], [np.zeros((nk, n)), Ak]])
    Acl = Acl + np.vstack([B2 @ Cu, Bk @ Cy])
    Bcl = np.vstack([B1 + B2 @ Du, Bk @ Dy])
    Ccl = np.hstack([C1, np.zeros((nz, nk))]) + D12 @ Cu
    Dcl = D11 + D12 @ Du
    return Acl, Bcl, Ccl, Dcl


def hp_norm(plant, K, dps=30):
    """High-precision norm of the closed loop (inf when unstable at ``dps`` digits)."""
    from hp_reference import hp_hinfnorm

    Acl, Bcl, Ccl, Dcl = closed_loop(plant, K)
    return hp_hinfnorm(Acl, Bcl, Ccl, Dcl, plant[4], dps=dps)[0]


def _float_norm(plant, K):
    from lmihinf import hinfnorm

    Acl, Bcl, Ccl, Dcl = closed_loop(plant, K)
    ev = np.linalg.eigvals(Acl)
    if plant[4] > 0:
        if np.max(np.abs(ev)) >= 1.0:
            return math.inf
    elif np.max(ev.real) >= 0:
        return math.inf
    try:
        return float(hinfnorm((Acl, Bcl, Ccl, Dcl, plant[4]) if plant[4] > 0 else (Acl, Bcl, Ccl, Dcl))[0])
    except Exception:  # noqa: BLE001 - an unevaluable loop is not accepted
        return math.inf


def _builders(plant, g):
    """Controllers at level g: SLICOT SB10FD / SB10DD, then lmihinf's central controller."""
    import slycot

    A, B, C, D, dt = plant
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    try:
        if dt > 0:
            out = slycot.sb10dd(n, m, p, 1, 1, g, A, B, C, D)
            yield out[1:5]
        else:
            yield slycot.sb10fd(n, m, p, 1, 1, g, A, B, C, D)[:4]
    except Exception:  # noqa: BLE001 - SLICOT found no controller at g
        pass
    from lmihinf import GeneralizedPlant, hinfsyn

    try:
        P = GeneralizedPlant.from_statespace((A, B, C, D, dt) if dt > 0 else (A, B, C, D), 1, 1)
        r = hinfsyn(P, method="riccati", gamma=g)
        K = r.K
        yield (np.asarray(K.A), np.asarray(K.B), np.asarray(K.C), np.asarray(K.D))
    except Exception:  # noqa: BLE001
        pass


# A central controller built at gamma achieves a closed-loop norm equal to gamma up to
# round-off on many plants (its peak approaches gamma): a level counts as reached when the
# float norm is within this factor of it, and the reference level is then the *verified
# norm itself*, not gamma.
_REACHED = 1e-9


# Where the float norm is this close above the level, the high-precision norm decides
# (measured: SB10FD's controller at 1.40167 on the pole-at-1e-5 plant has float norm
# 1.401670010 and 30-digit norm 1.401669999979).
_MARGINAL = 1e-6


def _accepts_float(plant, g):
    for K in _builders(plant, g):
        v = _float_norm(plant, K)
        if v <= g * (1.0 + _REACHED):
            return K, v
        if v <= g * (1.0 + _MARGINAL):
            v = hp_norm(plant, K)
            if v <= g * (1.0 + _REACHED):
                return K, v
    return None, math.inf


class NoReference(RuntimeError):
    """No controller could be built and verified at any level."""


@dataclass(frozen=True)
class RefResult:
    """The reference optimum.

    ``gamma``: the high-precision norm of the best verified controller (a level at which a
    controller exists); ``lower``: the highest level at which no builder reached it (not
    a proof of infeasibility); ``levels``: the number of levels tried.
    """

    gamma: float
    lower: float
    levels: int


def reference_gamma(plant, rtol=1e-10, start=None, dps=30, max_iter=80):
    """Bisection on gamma with independently verified acceptance (see the module docstring).

    Parameters
    ----------
    plant : tuple ``(A, B, C, D, dt)`` with nmeas = ncon = 1.
    start : float, optional
        A first level to try (e.g. a method's answer); the search brackets from there.
    """
    g = start if start is not None and start > 0 else 1.0
    lo, hi, K_hi = 0.0, None, None
    tried = 0
    for _ in range(60):
        tried += 1
        K, v = _accepts_float(plant, g)
        if K is not None:
            hi, K_hi = min(g, v), K
            break
        lo = g
        g *= 2.0
    if hi is None:
        raise NoReference("no builder reached any level up to 2^60 times the start")
    if hi <= lo:
        # the controller accepted at g has a norm below the last level refused (the
        # builders are not monotone in gamma): that refusal bounds nothing, search below
        lo = 0.0
    if lo == 0.0:
        g = hi
        for _ in range(60):
            tried += 1
            g *= 0.5
            K, v = _accepts_float(plant, g)
            if K is None:
                lo = g
                break
            hi, K_hi = min(g, v), K
    while hi - lo > rtol * hi and tried < max_iter:
        tried += 1
        g = math.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        K, v = _accepts_float(plant, g)
        if K is not None:
            hi, K_hi = min(g, v), K
        else:
            lo = g
    # the builders are not monotone in gamma near the optimum (SLICOT's tests fail at some
    # levels and pass above): probe upwards from the given start as well
    if start is not None and start > 0:
        for k in range(10, 2, -1):
            g = start * (1.0 + 10.0 ** -k)
            if g >= hi:
                break
            tried += 1
            K, v = _accepts_float(plant, g)
            if K is not None:
                hi, K_hi = min(g, v), K
                break
    # the reference is what the independent high-precision norm says of the best controller
    return RefResult(gamma=hp_norm(plant, K_hi, dps=dps), lower=lo, levels=tried)
