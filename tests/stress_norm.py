r"""Stress family for H-infinity norm codes (issue 13 item 2).

Each member is a float system ``(A, B, C, D, dt)`` of a kind this field designs for; its
reference is :func:`hp_reference.hp_hinfnorm` of the system *as given* (the floats), so a
member's badly conditioned realization is a system of its own, with its own reference.

Families
--------
``modes``     several lightly damped modes (zeta from 1e-2 down to 1e-5, natural
              frequencies over 5 decades), gains set so that the two highest isolated
              peaks differ by 0.1 ... 1 %; SISO, in real modal form, with a coupling
              term so that the realization is not block diagonal;
``slow``      a cluster of slow poles (|lambda| ~ 1e-4 ... 1e-3, real and complex,
              non-normal coupling) beside fast poles (1e2 ... 1e4), in a random
              orthogonal basis (the COMPleib TF1 closed loop's pattern);
``mimo``      MIMO (2 x 3, 3 x 2) with D != 0 comparable to the dynamic peak, one lightly
              damped mode among well damped ones;
``discrete``  discrete time, poles near the unit circle (1 - |z| from 1e-3 to 1e-5, angles
              from 1e-3 to 3 rad) and a real pole at z = 1 - 1e-4 (a sampled weight);
each also as ``<name>/T<k>``: ``(T^-1 A T, T^-1 B, C T, D)`` with ``cond(T) = 10^k``,
``k <= 5``, kept only when the represented system stays robustly stable in double
precision (the eigenvalue perturbation bound ``eps ||A_T|| cond(V)`` is below 1e-3 of the
stability margin; otherwise ``k`` is lowered).

API
---
``norm_family(fast)`` -> list of :class:`Case`; ``fast=True`` is the CI subset (small
orders), ``fast=False`` the full family (used by ``benchmarks/trust.py``). Everything is
generated from fixed seeds: the same call gives the same floats.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Case", "norm_family", "similar", "tf1_closed_loop"]

_EPS = np.finfo(float).eps
_DATA = Path(__file__).resolve().parent / "data"


@dataclass(frozen=True)
class Case:
    """One member: the system ``(A, B, C, D)`` with sampling time ``dt`` (0: continuous)."""

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float = 0.0
    family: str = ""
    note: str = field(default="", compare=False)

    @property
    def system(self):
        """``(A, B, C, D, dt)``, the tuple form lmihinf and the reference accept."""
        return self.A, self.B, self.C, self.D, self.dt


def _mode_block(zeta, wn):
    """Real 2 x 2 block with eigenvalues -zeta wn +- j wn sqrt(1 - zeta^2)."""
    s, w = zeta * wn, wn * np.sqrt(1 - zeta ** 2)
    return np.array([[-s, w], [-w, -s]])


def _blockdiag(blocks):
    n = sum(b.shape[0] for b in blocks)
    A = np.zeros((n, n))
    k = 0
    for b in blocks:
        r = b.shape[0]
        A[k:k + r, k:k + r] = b
        k += r
    return A


def _modes(name, zetas, wns, rel_gap, seed):
    """SISO sum of modes; the two highest isolated peaks differ by ``rel_gap``.

    Mode ``i`` is ``c_i (s I - A_i)^{-1} b_i`` with ``b_i = [0, 1]^T``, ``c_i = g_i [1, 0]``;
    its isolated peak is about ``g_i / (2 zeta_i wn_i)``. The gains make the peaks
    decrease geometrically from the first, the second peak ``(1 - rel_gap)`` of the first.
    A small strictly upper triangular coupling (norm 1e-3 of the block it couples) makes
    the realization non-normal without moving the poles.
    """
    rng = np.random.default_rng(seed)
    k = len(zetas)
    A = _blockdiag([_mode_block(z, w) for z, w in zip(zetas, wns)])
    n = 2 * k
    for i in range(k - 1):
        A[2 * i:2 * i + 2, 2 * i + 2:2 * i + 4] = 1e-3 * min(wns[i], wns[i + 1]) * rng.standard_normal((2, 2))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    target = [1.0, 1.0 - rel_gap] + list(0.5 ** np.arange(1, k - 1))
    for i, (z, w) in enumerate(zip(zetas, wns)):
        B[2 * i + 1, 0] = 1.0
        C[0, 2 * i] = target[i] * 2 * z * w
    return Case(name, A, B, C, np.zeros((1, 1)), 0.0, "modes",
                f"zeta {list(zetas)}, wn {list(wns)}, isolated peak gap {rel_gap}")


def _slow(name, n_slow, n_fast, m, p, seed):
    """Slow cluster (|lambda| 1e-4 ... 1e-3) beside fast poles (1e2 ... 1e4), rotated."""
    rng = np.random.default_rng(seed)
    blocks = []
    k = 0
    while k < n_slow:
        r = 6e-4 * (1 + 0.1 * rng.standard_normal())
        if k + 2 <= n_slow and rng.uniform() < 0.6:
            blocks.append(_mode_block(rng.uniform(0.3, 0.99), r))
            k += 2
        else:
            blocks.append(np.array([[-r]]))
            k += 1
    fast = -np.logspace(2, 4, n_fast) * (1 + 0.05 * rng.standard_normal(n_fast))
    blocks += [np.array([[f]]) for f in fast]
    A = _blockdiag(blocks)
    n = A.shape[0]
    # non-normal coupling between the slow poles (TF1's clusters are nearly defective),
    # scaled to the slow poles' size so that the cluster stays well inside the half-plane
    U = np.triu(rng.standard_normal((n_slow, n_slow)), 1) * 3e-4
    A[:n_slow, :n_slow] += U
    A[:n_slow, n_slow:] = rng.standard_normal((n_slow, n_fast))
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = Q.T @ A @ Q
    B = Q.T @ rng.standard_normal((n, m))
    C = rng.standard_normal((p, n)) @ Q * 1e-3
    D = 0.1 * rng.standard_normal((p, m))
    return Case(name, A, B, C, D, 0.0, "slow",
                f"{n_slow} slow poles ~6e-4 (coupled), {n_fast} fast poles 1e2..1e4, orthogonal basis")


def _mimo(name, n, m, p, zeta, seed):
    """Random stable MIMO with one lightly damped mode and D comparable to the peak."""
    rng = np.random.default_rng(seed)
    k = n - 2
    R = rng.standard_normal((k, k))
    R -= (np.max(np.linalg.eigvals(R).real) + rng.uniform(0.3, 1.0)) * np.eye(k)
    A = _blockdiag([R, _mode_block(zeta, 2.0)])
    A[:k, k:] = rng.standard_normal((k, 2))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    B[k:, :] *= 2 * zeta * 2.0  # the resonant peak comparable to the rest
    D = rng.standard_normal((p, m))
    return Case(name, A, B, C, D, 0.0, "mimo", f"{p}x{m}, n={n}, one mode zeta={zeta}, D != 0")


def _discrete(name, radii, angles, dt, seed, m=1, p=1):
    """Discrete time: poles r e^{+-j theta} near the unit circle and z = 1 - 1e-4."""
    rng = np.random.default_rng(seed)
    blocks = []
    for r, th in zip(radii, angles):
        c, s = r * np.cos(th), r * np.sin(th)
        blocks.append(np.array([[c, s], [-s, c]]))
    blocks.append(np.array([[1.0 - 1e-4]]))
    A = _blockdiag(blocks)
    n = A.shape[0]
    A += np.triu(rng.standard_normal((n, n)), 2) * 1e-4
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    # gains so that the peaks (about |c b| / (1 - r)) are of comparable size
    for i, r in enumerate(radii):
        C[:, 2 * i:2 * i + 2] *= (1 - r)
    C[:, -1] *= 1e-4
    D = 0.5 * rng.standard_normal((p, m))
    return Case(name, A, B, C, D, dt, "discrete",
                f"radii {list(radii)}, angles {list(angles)}, pole at 1 - 1e-4, dt={dt}")


def _robustly_stable(A, dt):
    """Eigenvalue perturbation bound (eps ||A|| cond(V)) below 1e-3 of the margin."""
    lam, V = np.linalg.eig(A)
    kappa = np.linalg.cond(V)
    bound = _EPS * np.linalg.norm(A, 2) * kappa
    margin = np.min(1 - np.abs(lam)) if dt > 0 else np.min(-lam.real)
    return margin > 0 and bound < 1e-3 * margin


def similar(case, log10_cond, seed):
    """``case`` in the basis ``T = U diag(s) W^T`` with ``cond(T) = 10^log10_cond``.

    Returns the transformed :class:`Case`, or None when the transformed float matrix is
    not robustly stable in double precision (see the module docstring).
    """
    rng = np.random.default_rng(seed)
    n = case.A.shape[0]
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    W, _ = np.linalg.qr(rng.standard_normal((n, n)))
    s = np.logspace(0, -log10_cond, n)
    T = (U * s) @ W.T
    Ti = (W / s) @ U.T
    A = Ti @ case.A @ T
    if not _robustly_stable(A, case.dt):
        return None
    return Case(f"{case.name}/T{log10_cond}", A, Ti @ case.B, case.C @ T, case.D.copy(),
                case.dt, case.family, f"{case.note}; similar, cond(T)=1e{log10_cond}")


def _with_similar(cases, seed, top=5):
    out = []
    for i, c in enumerate(cases):
        out.append(c)
        for k in range(top, 1, -1):
            t = similar(c, k, seed + i)
            if t is not None:
                out.append(t)
                break
    return out


def tf1_closed_loop():
    """COMPleib TF1 closed loop of issue 13 (tests/data/tf1_lmi_closed_loop.md)."""
    d = np.load(_DATA / "tf1_lmi_closed_loop.npz")
    return Case("compleib_tf1_lmi_cl", d["A"], d["B"], d["C"], d["D"], 0.0, "compleib",
                "TF1 closed loop of hinfsyn(method='lmi'), issue 13")


def twomass_dc_closed_loop():
    """A DC peak beside near-cancelled slow poles (tests/data/twomass_w1sq_riccati_closed_loop.md)."""
    d = np.load(_DATA / "twomass_w1sq_riccati_closed_loop.npz")
    return Case("twomass_w1sq_riccati_cl", d["A"], d["B"], d["C"], d["D"], 0.0, "slow",
                "synthesis stress member twomass/A=1e-06/W1^2/SKS closed loop, peak at DC")


def sampled_double_pole_closed_loop():
    """A peak at 1.7e-4 rad/s beside a double pole at z = 1 - 1e-7
    (tests/data/synthesis_closed_loops_2026-12-18.md)."""
    d = np.load(_DATA / "twomass_w1sq_sampled_riccati_closed_loop.npz")
    return Case("twomass_w1sq_sampled_riccati_cl", d["A"], d["B"], d["C"], d["D"], float(d["dt"]), "discrete",
                "synthesis stress member twomass/A=1e-4/W1^2/SKST/dt=1e-3 closed loop, peak next to z = 1")


def flat_top_closed_loop():
    """Two maxima 2e-8 apart, the higher between two window points
    (tests/data/synthesis_closed_loops_2026-12-18.md)."""
    d = np.load(_DATA / "pole1e5_w1sq_riccati_closed_loop.npz")
    return Case("pole1e5_w1sq_riccati_cl", d["A"], d["B"], d["C"], d["D"], 0.0, "slow",
                "synthesis stress member pole1e-5/A=1e-4/W1^2/SKS closed loop, flat top")


def slow_double_pole_closed_loop():
    """A peak at 1.7e-5 rad/s beside a double pole at -1e-5 under a controller pole at
    -8.8e3 (tests/data/synthesis_closed_loops_2026-12-18.md)."""
    d = np.load(_DATA / "lag2_w1sq_riccati_closed_loop.npz")
    return Case("lag2_w1sq_riccati_cl", d["A"], d["B"], d["C"], d["D"], 0.0, "slow",
                "synthesis stress member lag2/A=1e-6/W1^2/SKS closed loop, peak next to s = -1e-5")


def norm_family(fast):
    """The stress family: list of :class:`Case` (``fast``: the CI subset)."""
    if fast:
        base = [
            _modes("modes3_z1e-4_gap1e-3", [1e-4, 1e-2, 1e-3], [1.0, 100.0, 0.01], 1e-3, 1),
            _modes("modes3_z1e-5_gap1e-2", [1e-5, 3e-3, 1e-2], [1e3, 1.0, 0.03], 1e-2, 2),
            _slow("slow3_fast2", 3, 2, 1, 2, 3),
            _mimo("mimo_3x2_n6", 6, 2, 3, 1e-3, 4),
            _discrete("disc2_r1e-4", [1 - 1e-4, 1 - 1e-3], [0.3, 0.003], 0.1, 5),
        ]
        return _with_similar(base, 100)
    base = [
        _modes("modes4_z1e-2..1e-5_gap1e-3", [1e-2, 1e-5, 1e-3, 1e-4], [1e-2, 1.0, 10.0, 1e3], 1e-3, 11),
        _modes("modes4_z1e-5_gap5e-3", [1e-5, 1e-5, 1e-3, 1e-2], [1e3, 1e-1, 3.0, 30.0], 5e-3, 12),
        _modes("modes6_gap1e-2", [1e-3, 1e-4, 1e-2, 1e-5, 3e-3, 3e-4],
               [0.01, 0.1, 1.0, 10.0, 100.0, 1000.0], 1e-2, 13),
        _modes("modes8_gap2e-3", [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-3],
               list(np.logspace(-2, 3, 8)), 2e-3, 14),
        _slow("slow4_fast3", 4, 3, 1, 2, 21),
        _slow("slow6_fast4_mimo", 6, 4, 2, 3, 22),
        _slow("slow8_fast6", 8, 6, 1, 4, 23),
        _mimo("mimo_2x3_n8", 8, 3, 2, 1e-4, 31),
        _mimo("mimo_3x3_n12", 12, 3, 3, 1e-2, 32),
        _mimo("mimo_3x2_n16", 16, 2, 3, 1e-5, 33),
        _discrete("disc3", [1 - 1e-3, 1 - 1e-5, 1 - 1e-4], [1e-3, 0.1, 3.0], 0.01, 41),
        _discrete("disc4_mimo", [1 - 1e-4, 1 - 1e-4, 1 - 1e-3, 1 - 1e-5], [0.01, 0.0101, 1.0, 2.5],
                  0.1, 42, m=2, p=2),
        _discrete("disc5", [1 - 1e-5, 1 - 3e-5, 1 - 1e-4, 1 - 3e-4, 1 - 1e-3],
                  [1e-3, 1e-2, 0.1, 1.0, 3.1], 1e-3, 43),
    ]
    return _with_similar(base, 200) + [tf1_closed_loop()]
