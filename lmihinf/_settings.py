"""The one place where lmihinf's tolerances and numerical settings live.

Every tolerance is *relative to the scale of the data* it is applied to (the norm of the
matrix, pencil or system involved), never an absolute number picked for one plant. Pass a
modified copy to any function that takes ``settings=``::

    s = lmihinf.DEFAULT_SETTINGS.replace(lmi_backoff=1e-2)
    res = lmihinf.hinfsyn(P, settings=s)
"""

from dataclasses import dataclass, fields, replace as _replace

from ._errors import DimensionError

__all__ = ["Settings", "DEFAULT_SETTINGS"]



@dataclass(frozen=True)
class Settings:
    """Tolerances and limits, frozen; build variants with :meth:`replace`.

    Parameters
    ----------
    rank_rtol : float
        A singular value counts as zero when it is below ``rank_rtol`` times the largest
        singular value of the matrix (or of the plant data, for D12, D21) it belongs to.
    axis_rtol : float
        An invariant zero ``s`` lies on the stability boundary (imaginary axis, or unit
        circle for discrete time) when its distance from it is below ``axis_rtol * |s|``,
        or when the pencil is singular at the nearest boundary point at the data's
        precision (round-off); an eigenvalue is marginal below ``axis_rtol * |s|`` plus
        its round-off level (:mod:`lmihinf._assumptions`).
    stability_rtol : float
        A closed loop counts as stable when every eigenvalue's distance from the boundary
        exceeds ``stability_rtol`` times ``|lambda|`` (continuous) or ``|1 - z|``
        (discrete) plus ``100 eps ||A_cl||``.
    hinfnorm_rtol : float
        Relative accuracy of :func:`lmihinf.hinfnorm` when called for verification.
    verify_rtol : float
        Slack of the verification ``hinfnorm(closed loop) <= claimed gamma`` that absorbs
        the round-off of the norm computation itself.
    lmi_backoff : float
        The LMI controller is built at ``(1 + lmi_backoff) * gamma_opt`` (singular plants:
        plus ``lmi_backoff**2`` times the data's unit level, since gamma* may be 0): a
        strictly interior point of the change-of-variables LMI, far enough from the
        boundary for the reconstruction (``I - X Y`` factorization) to be well
        conditioned. Measured on 20 test plants (literature, singular, random continuous
        and discrete): backoff 1e-3 / 2e-3 / 5e-3 / 1e-2 gave a first change-of-variables
        solve that succeeded on 12 / 12 / 15 / 15 plants, median ``gamma / gamma_opt - 1``
        of 5.7e-4 / 9.5e-4 / 2.0e-3 / 4.4e-3: the default 5e-3 has the most first-try
        successes at the smallest norm penalty.
    lmi_eps : float
        Clarabel's relative gap and feasibility tolerances (``tol_gap_rel``,
        ``tol_feas``, ``tol_ktratio``; ``tol_gap_abs`` equal, the data being scaled) for
        the scaled elimination SDP and the change-of-variables LMI. The plain
        elimination solve always runs at Clarabel's own defaults (the reference the
        method must never be worse than).
    lmi_max_iter : int
        Clarabel's iteration limit. Reaching it is never a certificate.
    lmi_time_limit : float
        Wall-clock limit per Clarabel solve, seconds.
    lmi_rescale_passes : int
        How many re-scaled re-solves :func:`lmihinf.lmi.hinfnorm_lmi` may do when the
        solver reports an inaccurate solution.
    riccati_gamma_rtol : float
        Relative width of the final gamma bracket of the Riccati gamma-iteration.
    riccati_gamma_atol : float
        The gamma-iteration stops when its feasible end is below this times the plant's
        scale (gamma* is then 0 to the data's resolution).
    riccati_backoff : float
        The Riccati central controller is built at ``(1 + riccati_backoff) * gamma_opt``.
    riccati_max_iter : int
        Iteration limit of the gamma search; exceeding it raises, never hangs.
    riccati_psd_rtol : float
        X_inf, Y_inf count as positive semidefinite when their smallest eigenvalue is above
        ``-riccati_psd_rtol`` times their largest; the Riccati solutions count as symmetric
        when ``||X - X^T|| <= sqrt(riccati_psd_rtol) ||X||``.
    """

    # rank, boundary and stability decisions
    rank_rtol: float = 1e-9
    axis_rtol: float = 1e-8
    stability_rtol: float = 1e-9
    # norms and verification
    hinfnorm_rtol: float = 1e-10
    verify_rtol: float = 1e-7
    # LMI method
    lmi_backoff: float = 5e-3
    lmi_eps: float = 1e-8
    lmi_max_iter: int = 500
    lmi_time_limit: float = 600.0
    lmi_rescale_passes: int = 2
    # Riccati method
    riccati_gamma_rtol: float = 1e-10
    riccati_gamma_atol: float = 1e-12
    riccati_backoff: float = 1e-3
    riccati_max_iter: int = 200
    riccati_psd_rtol: float = 1e-8

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not v >= 0 or v != v:
                raise DimensionError(f"Settings.{f.name}: expected a number >= 0, found {v!r}")
            if f.name in _POSITIVE and not v > 0:
                raise DimensionError(f"Settings.{f.name}: expected a number > 0, found {v!r} ({_POSITIVE[f.name]})")

    def replace(self, **changes):
        """Return a copy with the given fields changed.

        Raises
        ------
        DimensionError
            An unknown field name (named, with the valid ones) or an invalid value.
        """
        names = [f.name for f in fields(self)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise DimensionError(f"Settings.replace: unknown field(s) {', '.join(unknown)}; "
                                 f"expected some of {', '.join(names)}")
        return _replace(self, **changes)


#: The fields 0 would break, and why (``lmi_backoff=0`` had been accepted and every
#: design then failed on a negative margin that did not name it; review 2026-12-18).
_POSITIVE = dict(
    lmi_backoff="the controller is built strictly above gamma_opt: at gamma_opt itself the LMIs have no interior",
    riccati_backoff="the central controller at gamma_opt itself does not exist (X_inf or Y_inf escapes to infinity)",
    lmi_eps="the solver's tolerances", hinfnorm_rtol="the norm's relative accuracy",
    lmi_max_iter="the solver's iteration limit", riccati_max_iter="the gamma-iteration's limit",
    lmi_time_limit="the solver's time limit")

DEFAULT_SETTINGS = Settings()
