"""The standing assumptions of the Riccati method, turned into exceptions.

Stabilizability, detectability, the ranks of D12, D21 and the boundary zeros are decided
by :func:`lmihinf.analysis.check_assumptions`, the library's one implementation of these
tests. For a discrete plant the rank items are not required of P itself: the bilinear
image's D12, D21 are ``P12(-1)``, ``P21(-1)`` (or ``P12(1)``, ``P21(1)``), and
:mod:`._normalize` decides their ranks.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._errors import AssumptionError, InfeasibleError

__all__ = ["require_regular", "LMI_HINT"]

LMI_HINT = ('method="lmi" (lmihinf.hinfsyn(P, method="lmi")) needs no rank or boundary-zero '
            "assumption and handles such singular problems")

_RANK_KEYS = ("d12_rank", "d21_rank")


def require_regular(P, settings):
    """Raise unless the plant satisfies the assumptions of Glover-Doyle (1988).

    Returns
    -------
    AssumptionReport

    Raises
    ------
    InfeasibleError
        (A, B2) not stabilizable or (C2, A) not detectable: no stabilizing controller.
    AssumptionError
        D12 or D21 rank deficient (continuous time), or an invariant zero of
        (A, B2, C1, D12) or (A, B1, C2, D21) on the imaginary axis (unit circle).
    """
    from ..analysis import check_assumptions

    rep = check_assumptions(P, settings=settings)
    failed = [it for it in rep.failures() if not (P.dt > 0 and it.key in _RANK_KEYS)]
    stab = [it for it in failed if it.key in ("stabilizable", "detectable")]
    if stab:
        _raise_stabilizability(P, stab)
    if failed:
        raise AssumptionError(
            "the Riccati (Glover-Doyle) method's standard assumption(s) fail: " + "; ".join(
                f"{it.name} fails ({it.details}); the assumption says {it.meaning}" for it in failed)
            + f". {LMI_HINT}.")
    return rep


def _raise_stabilizability(P, stab):
    """InfeasibleError when the PBH test and the O(n^3) witness agree that no stabilizing
    controller exists; AssumptionError when the witness finds a stabilizing gain anyway
    (a mode on the stability boundary to the data's precision: a sampled weight pole at
    z = 1 - 5e-11 computed as |z| = 1; measured on tests/stress_synthesis.py's lag2
    members with A = 1e-8 at dt = 1e-3)."""
    from .._stabilizability import stabilizable

    b = P.blocks
    witness = dict(stabilizable=lambda: stabilizable(b["A"], b["B2"], P.dt),
                   detectable=lambda: stabilizable(b["A"].T, b["C2"].T, P.dt))
    text = lambda items: "; ".join(f"{it.name} fails ({it.details}); the assumption says {it.meaning}"  # noqa: E731
                                   for it in items)
    hard = [it for it in stab if not witness[it.key]() and _resolved_beyond(b["A"], it.data["failing_modes"], P.dt)]
    if hard:
        raise InfeasibleError("no stabilizing controller exists: " + text(hard))
    raise AssumptionError(
        "a mode on the stability boundary to the data's precision: " + text(stab) + ", but a stabilizing "
        "gain exists (its closed loop computes as stable), so the plant is neither clearly stabilizable nor "
        f"clearly not; the Riccati method needs a margin from the boundary. {LMI_HINT}.")


def _resolved_beyond(A, modes, dt):
    """Whether some failing mode lies beyond the stability boundary by more than its
    round-off radius ``kappa * 64 eps * ||A||`` (kappa its eigenvalue condition number).
    A double weight pole 5e-11 inside the unit circle, which a similarity splits by ~1e-8
    to both sides (kappa ~ 1e8), is not resolved: "no stabilizing controller exists"
    would be a claim the data cannot support (tests/stress_synthesis.py, W1^2 members)."""
    from .._assumptions import _DATA_PRECISION

    lam, W, V = sla.eig(A, left=True, right=True)
    normA = np.linalg.norm(A, 2)
    for mode in np.atleast_1d(modes):
        i = int(np.argmin(np.abs(lam - mode)))
        w, v = W[:, i], V[:, i]
        kappa = np.linalg.norm(w) * np.linalg.norm(v) / max(abs(np.vdot(w, v)), np.finfo(float).tiny)
        beyond = abs(lam[i]) - 1.0 if dt > 0 else lam[i].real
        if beyond > kappa * _DATA_PRECISION * normA:
            return True
    return False
