"""Discrete-time LMI synthesis through the bilinear image of the plant.

``z = (1 + s)/(1 - s)`` maps the unit disk onto the left half plane and preserves the
H-infinity norm and stability of every closed loop (:mod:`lmihinf.riccati._bilinear`),
so the discrete problem and the continuous problem of the image have the same optimum
and the same controllers, mapped by the inverse transform. The continuous pipeline has
what the discrete one lacks: the explicit controller formulas and the Riccati-boundary
polish. On the sampled members of the synthesis stress family where the discrete
elimination SDP (Gahinet and Apkarian 1994, Thm. 5.3) went wrong -- a gamma_opt 25 %
above the verified reference, change-of-variables solves without a strict point
(``benchmarks/results/trust.json``) -- the image gives verified controllers below the
reference. The state coordinates are shared: the Cayley map preserves Lyapunov and
bounded-real certificates, so ``R, S, X, Y`` hold for the plant as they do for its image.

The image needs ``A + I`` (standard map) or ``I - A`` (after ``z -> -z``) invertible;
with poles at both ``z = -1`` and ``z = 1`` there is no image and the caller solves the
discrete LMIs directly.
"""

from __future__ import annotations

import control
import numpy as np

from .._errors import VerificationError
from .._result import HinfResult, verify_controller
from ..plant import GeneralizedPlant
from ..riccati import _bilinear
from ._scaling import balance_state

__all__ = ["bilinear_image", "via_bilinear_image"]


def bilinear_image(P, settings):
    """``(Pc, kind, s)``: the continuous image of the discrete plant P, or None.

    ``kind`` is ``"standard"`` (``A + I`` better conditioned) or ``"flipped"`` (the map
    composed with ``z -> -z``); None when both ``A + I`` and ``I - A`` are singular to
    ``settings.rank_rtol``. ``s``: the image's states are ``diag(s)^{-1} x``.
    """
    n = P.nx
    # decided (and mapped) in the states balanced by an exact diagonal similarity, with B
    # and C: cond(A + I) of the user's realization depends on the state units
    # (sb10dd scaled by diag(1e-3 .. 1e3): 2.5e-11, "no bilinear image", 1e-4 high; 0.027
    # balanced; review of 2026-12-18), the image's transfer function does not
    b = P.blocks
    s = balance_state(b) if n else np.ones(0)
    Pb = P.replace(A=b["A"] * s[None, :] / s[:, None], B1=b["B1"] / s[:, None], B2=b["B2"] / s[:, None],
                   C1=b["C1"] * s[None, :], C2=b["C2"] * s[None, :])
    A = np.asarray(Pb.A, float)
    rc = {kind: (1.0 / np.linalg.cond(M) if n else 1.0)
          for kind, M in (("standard", A + np.eye(n)), ("flipped", np.eye(n) - A))}
    kind = max(rc, key=rc.get)
    if not rc[kind] >= settings.rank_rtol:
        return None
    Pc = GeneralizedPlant.from_statespace(control.ss(*_bilinear.plant_image(Pb, kind)), P.ny, P.nu)
    return Pc, kind, s


def _discrete_controller(K, kind, dt, settings):
    """The discrete controller of the image's controller K, or None when K has a pole
    at s = 1 (its image would be improper)."""
    Ak, Bk, Ck, Dk = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    nk = Ak.shape[0]
    if nk and not 1.0 / np.linalg.cond(np.eye(nk) - Ak) >= settings.rank_rtol:
        return None
    return control.ss(*_bilinear.controller_preimage(Ak, Bk, Ck, Dk, kind), dt)


def via_bilinear_image(P, gamma, settings, continuous):
    """Design for the discrete plant P by ``continuous(Pc, gamma, settings)`` on its image.

    Returns the HinfResult for P (verified on P itself), or None when P has no image.
    ``stats["bilinear"]`` names the map; the continuous stats are kept, with the
    discrete verification's time as ``times["verify_discrete"]``.

    Raises
    ------
    VerificationError
        The mapped controller failed the verification on P, or has no proper image.
    InfeasibleError, SolverError
        As raised by ``continuous`` on the image.
    """
    img = bilinear_image(P, settings)
    if img is None:
        return None
    Pc, kind, s = img
    res = continuous(Pc, gamma, settings)
    K = _discrete_controller(res.K, kind, P.dt, settings)
    if K is None:
        raise VerificationError("the image's LMI controller has a pole at s = 1: its discrete image is improper",
                                res.verification)
    CL, ver, seconds = verify_controller(P, K, res.gamma_design, settings, notes=tuple(res.verification.notes))
    if not ver.passed:
        raise VerificationError(f"the bilinear image's LMI controller failed verification on the discrete plant: "
                                f"{ver.summary()}", ver)
    stats = dict(res.stats, bilinear=kind)
    stats["times"] = dict(stats.get("times", {}), verify_discrete=seconds)
    upper = float(ver.hinf_norm)
    return HinfResult(K=K, gamma=upper, gamma_opt=float(min(res.gamma_opt, upper)), closed_loop=CL, method="lmi",
                      certificate=_user_coordinates(res.certificate, s), verification=ver, stats=stats, plant=P,
                      gamma_design=float(res.gamma_design), gamma_lower=res.gamma_lower)


def _user_coordinates(cert, s):
    """The image's certificates in the user's state units (``x = diag(s) x_b``):
    ``R, Y`` (on x x^T) to ``T R T^T``, ``S, X`` (on the dual) to ``T^-T S T^-1``."""
    out = dict(cert)
    for key, f in (("R", s), ("Y", s), ("S", 1.0 / s), ("X", 1.0 / s)):
        M = out.get(key)
        if isinstance(M, np.ndarray) and M.shape == (s.size, s.size):
            out[key] = M * f[:, None] * f[None, :]
    return out
