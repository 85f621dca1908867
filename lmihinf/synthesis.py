"""``hinfsyn``: the one entry point of H-infinity synthesis, dispatching to a method."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ._errors import DimensionError
from ._settings import DEFAULT_SETTINGS, Settings
from .plant import GeneralizedPlant

__all__ = ["hinfsyn", "as_plant", "check_gamma"]

METHODS = ("lmi", "riccati")


def as_plant(P, nmeas=None, ncon=None):
    """Return P as a :class:`GeneralizedPlant`.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or (A, B, C, D) tuple
    nmeas, ncon : int, optional
        Required unless P is a GeneralizedPlant (then they must match it when given).
    """
    if isinstance(P, GeneralizedPlant):
        for name, val, actual in (("nmeas", nmeas, P.ny), ("ncon", ncon, P.nu)):
            if val is not None and val != actual:
                raise DimensionError(f"{name}: the GeneralizedPlant has {actual}, found {name}={val}")
        return P
    if nmeas is None or ncon is None:
        missing = " and ".join(n for n, v in (("nmeas", nmeas), ("ncon", ncon)) if v is None)
        raise DimensionError(f"{missing}: required when P is a {type(P).__name__}, not a GeneralizedPlant")
    return GeneralizedPlant.from_statespace(P, nmeas, ncon)


def hinfsyn(P, nmeas=None, ncon=None, *, method="lmi", gamma=None, settings=None, **options):
    """H-infinity output-feedback synthesis, verified independently.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or (A, B, C, D) tuple
        The generalized plant. A StateSpace follows python-control's convention (last
        ``nmeas`` outputs are y, last ``ncon`` inputs are u), so this is a drop-in for
        ``control.hinfsyn(P, nmeas, ncon)``.
    nmeas, ncon : int, optional
        Needed when P is not a GeneralizedPlant.
    method : {"lmi", "riccati"}
        ``"lmi"``: Gahinet-Apkarian elimination SDP for gamma_opt (solved plain and
        scaled, never above the plain value; polished on the Riccati boundary on
        regular plants; a certified dual lower bound), then one Scherer-Gahinet-Chilali
        change-of-variables solve for the controller (no rank assumptions). ``"riccati"``: Glover-Doyle formulas with a gamma-iteration (the
        standard assumptions must hold).
    gamma : float, optional
        None: optimal design. A number: a controller with ``||Tzw||_inf < gamma`` or
        :class:`InfeasibleError`.
    settings : Settings, optional
        Tolerances; :data:`DEFAULT_SETTINGS` when omitted.
    **options
        ``region=`` (a :mod:`lmihinf.regions` region, method ``"lmi"``): closed-loop
        poles in the region, by :func:`lmihinf.mixed_syn` with the H-infinity objective
        only (one Lyapunov matrix for both: an upper bound on the constrained optimum).
        Method-specific options (see :func:`lmihinf.lmi.synthesize`,
        :func:`lmihinf.riccati.synthesize`).

    Returns
    -------
    HinfResult
        Also unpacks as ``K, CL, gamma, info``, like ``control.hinfsyn``'s
        ``K, CL, gam, rcond`` except for the 4th item: ``info`` is a dict (``gamma_opt``,
        ``gamma_design``, ``method``, ``verification``, ``stats``), not ``rcond``.
        ``gamma`` is the verified closed-loop norm of the returned (backed-off)
        controller, ``||F_l(P, K)||_inf``, slightly above the optimum ``gamma_opt``.

    Raises
    ------
    DimensionError, AssumptionError, InfeasibleError, SolverError, VerificationError
    """
    P = as_plant(P, nmeas, ncon)
    if settings is None:
        settings = DEFAULT_SETTINGS
    if not isinstance(settings, Settings):
        raise DimensionError(f"settings: expected a lmihinf.Settings, found {type(settings).__name__}")
    if gamma is not None and (isinstance(gamma, bool) or not isinstance(gamma, numbers.Real)
                              or not gamma > 0 or gamma == float("inf")):
        raise DimensionError(f"gamma: expected None or a finite number > 0, found {gamma!r}")
    if gamma is not None:
        check_gamma(gamma, max(P.scale(), np.finfo(float).tiny))
    if P.nx == 0:
        # a static plant: no Lyapunov matrix, and neither method's formulas apply
        raise DimensionError("A: synthesis needs at least one state, found a static plant (A is 0 x 0); "
                             "for a static problem use a 1-state plant with a stable unobservable mode")
    region = options.pop("region", None)
    if region is not None:  # pole placement: the multi-objective LMI with the H-infinity objective only
        if method != "lmi":
            raise DimensionError(f"region: pole regions need method='lmi', found method={method!r}")
        from .lmi._mixed import mixed_syn
        return mixed_syn(P, hinf=(None, None), hinf_max=gamma, region=region, settings=settings).as_hinf_result()
    if method == "lmi":
        from .lmi import synthesize
    elif method == "riccati":
        from .riccati import synthesize
    else:
        raise DimensionError(f"method: expected one of {METHODS}, found {method!r}")
    return synthesize(P, gamma=gamma, settings=settings, **options)


def check_gamma(gamma, scale):
    """A requested gamma both methods can represent: ``gamma^2`` (which they form) a normal,
    finite float on the plant's scale (1e160 had overflowed the Riccati method into a bare
    ValueError, 1e200 panicked Clarabel inside the LMI method)."""
    try:
        g = float(gamma)
    except (TypeError, ValueError):
        raise DimensionError(f"gamma: expected a number > 0, found {gamma!r}") from None
    r = g / scale if scale > 0 else g
    if not (math.isfinite(g) and g > 0 and math.isfinite(r * r) and r * r >= np.finfo(float).tiny):
        raise DimensionError(f"gamma: expected a number > 0 within about 1e+-150 of the plant's scale "
                             f"({scale:.3g}), found {gamma!r}; gamma=None gives the optimum")
