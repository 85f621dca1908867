"""The recovery policy of the LMI controller stage: a pure function, table-tested.

An :class:`Attempt` says how the controller LMI is posed; :func:`after` says what to try
next after an attempt failed in a given way. The driver
(:func:`lmihinf.lmi._synthesize.synthesize`) only runs attempts in order; it carries no
flags of its own.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ._tuning import BACKOFF_FACTORS

__all__ = ["Attempt", "FAILURES", "first_attempt", "after", "is_shortcut"]

# why an attempt failed
FAILURES = ("solver", "verification", "ill_posed")


@dataclass(frozen=True)
class Attempt:
    """One way of posing the change-of-variables LMI.

    Attributes
    ----------
    level : int
        Index into ``_tuning.BACKOFF_FACTORS`` (``gamma_design = (1 + factor *
        lmi_backoff) gamma_opt``; ignored when a gamma was requested).
    weights : bool
        Normalize the unknowns by the elimination certificates R, S (for ``"explicit"``:
        solve the center in the state coordinates that balance them).
    strictly_proper : bool
        ``D_K = 0`` (when ``I + D_K D22`` would be singular).
    source : {"explicit", "cov", "riccati"}
        ``"explicit"``: a strictly feasible (R, S) and the explicit formulas (continuous
        time); ``"cov"``: the change-of-variables LMI; ``"riccati"``: the Glover-Doyle
        central controller at the same ``gamma_design`` (regular plants only).
    center : bool
        For ``"explicit"``: the most interior (R, S) at ``gamma_design`` (one SDP); False:
        the gamma-optimal certificates scaled to ``gamma_design`` (no SDP).
    """

    level: int = 0
    weights: bool = True
    strictly_proper: bool = False
    source: str = "cov"
    center: bool = True


def first_attempt(dt=0.0):
    """The attempt the controller stage starts with: the explicit formulas from the
    scaled gamma-optimal certificates in continuous time (no controller SDP), the change
    of variables in discrete time."""
    return Attempt(source="explicit", center=False) if dt == 0 else Attempt()


def is_shortcut(attempt):
    """True for the attempt without an SDP (scaled gamma-optimal certificates): when it
    fails, the regular construction follows and nothing was recovered."""
    return attempt.source == "explicit" and not attempt.center


def after(attempt, failure, fixed_gamma=False, regular=False):
    """The attempts to make after ``attempt`` failed with ``failure`` (a tuple, maybe empty).

    Parameters
    ----------
    attempt : Attempt
    failure : {"solver", "verification", "ill_posed"}
        ``"solver"``: the LMI solve gave no strictly feasible point; ``"verification"``:
        its controller failed the independent verification; ``"ill_posed"``: the loop
        shift of ``D22`` is impossible with this ``D_K``.
    fixed_gamma : bool
        A gamma was requested: the level cannot be backed off.
    regular : bool
        The Riccati formulas apply: D12 and D21 have full rank, or (singular plants) a
        regularized plant's optimum was found (:mod:`lmihinf.lmi._regularized`).

    Rules: a failed explicit construction from the scaled gamma-optimal certificates is
    followed by the one from the center; a failed one from the center is repeated in the user's coordinates, then
    followed by the change of variables at the same level; on a regular plant, a failed change of variables (R/S
    normalized, at any backoff level) is followed by the central controller of the
    Riccati formulas at the same ``gamma_design`` (backing off costs more than changing
    the construction: measured on the DC-motor and sampled S/KS/T plants,
    benchmarks/results/lmi_vs_plain.json; and near a near-integrator weight the central
    controller itself may need the next level); a failed Riccati attempt continues the
    ladder as its change-of-variables attempt would have. An ill-posed loop is
    re-posed with ``D_K = 0``; otherwise the next backoff level with the R/S
    normalization; when the levels run out, the whole ladder once more without it
    (degenerate certificates of singular plants).
    """
    if failure not in FAILURES:
        raise ValueError(f"failure: expected one of {FAILURES}, found {failure!r}")
    if attempt.source == "explicit" and not attempt.center:
        # the scaled certificates sit at the gamma-optimal boundary: the center next
        return (replace(attempt, center=True),)
    if attempt.source == "explicit":
        # balanced certificate coordinates first, then the user's (measured: the DC-motor
        # plant's center is strictly feasible only in the latter)
        return (replace(attempt, weights=False),) if attempt.weights else (replace(attempt, source="cov",
                                                                                   weights=True),)
    if attempt.source == "riccati":
        return after(replace(attempt, source="cov"), "solver", fixed_gamma)
    if regular and attempt == Attempt(level=attempt.level) and failure != "ill_posed":
        return (replace(attempt, source="riccati"),)
    if failure == "ill_posed":
        return () if attempt.strictly_proper else (replace(attempt, strictly_proper=True),)
    last = fixed_gamma or attempt.level + 1 >= len(BACKOFF_FACTORS)
    if not last:
        return (replace(attempt, level=attempt.level + 1),)
    if attempt.weights:
        return (replace(attempt, level=0, weights=False),)
    return ()
