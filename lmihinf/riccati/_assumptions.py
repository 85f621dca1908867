"""The standing assumptions of the Riccati method, turned into exceptions.

Stabilizability, detectability, the ranks of D12, D21 and the boundary zeros are decided
by :func:`lmihinf.analysis.check_assumptions`, the library's one implementation of these
tests. For a discrete plant the rank items are not required of P itself: the bilinear
image's D12, D21 are ``P12(-1)``, ``P21(-1)`` (or ``P12(1)``, ``P21(1)``), and
:mod:`._normalize` decides their ranks.
"""

from __future__ import annotations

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
    hard = [it for it in stab if not witness[it.key]()]
    if hard:
        raise InfeasibleError("no stabilizing controller exists: " + text(hard))
    raise AssumptionError(
        "a mode on the stability boundary to the data's precision: " + text(stab) + ", but a stabilizing "
        "gain exists (its closed loop computes as stable), so the plant is neither clearly stabilizable nor "
        f"clearly not; the Riccati method needs a margin from the boundary. {LMI_HINT}.")
