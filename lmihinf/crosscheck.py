"""LMI versus Riccati on the same plant: two independent answers, compared in one report.

``lmihinf.hinfsyn(P, method="lmi")`` (Gahinet-Apkarian elimination LMIs, an SDP) and
``lmihinf.hinfsyn(P, method="riccati")`` (Glover-Doyle formulas and a gamma-iteration)
share no synthesis code; each controller is verified by :func:`lmihinf.hinfnorm` on its
own closed loop. The report separates three comparisons, because they certify different
things:

- **raw SDP value vs. Riccati optimum** (``sdp_gap``): the LMI method's own optimum (the
  SDP's objective, ``stats["gamma_opt_sdp"]``) against the Glover-Doyle gamma-iteration --
  two independent computations; agreement certifies the SDP's accuracy;
- **polished LMI value vs. Riccati optimum** (``gap``, ``agree``): on regular plants the
  LMI's reported ``gamma_opt`` is the Riccati method's own gamma-iteration
  (``lmihinf.riccati.optimum``; where that method refuses the plant, the separately
  coded bisection of ``lmi/_polish.py``), so agreement certifies nothing about the SDP --
  at most the two codings of one test;
- **verified norms vs. the other method's optimum** (``consistent``): neither controller
  may beat the other method's optimum; this holds without trusting either optimiser.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from ._settings import DEFAULT_SETTINGS
from .synthesis import as_plant, hinfsyn

__all__ = ["crosscheck", "CrosscheckReport", "MethodOutcome", "CROSSCHECK_RTOL"]

CROSSCHECK_RTOL = 1e-6
"""Default relative tolerance of :attr:`CrosscheckReport.agree`: the LMI method's target
accuracy on regular plants (issue 3), looser than the Riccati bisection (1e-10) and than
the Clarabel tolerances (1e-9), so that a disagreement beyond it is a real discrepancy."""

CROSSCHECK_ATOL = 1e-8
"""Default absolute tolerance of :attr:`CrosscheckReport.agree`, in units of the plant's
scale (``P.scale()``): gamma_opt may be 0 (then a relative gap means nothing)."""


def _num(x):
    """float, or None for a missing / non-finite number (JSON has no NaN)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class MethodOutcome:
    """What one synthesis method delivered.

    Attributes
    ----------
    method : str
    ok : bool
        A verified controller was returned.
    gamma_opt : float or None
        The method's optimal gamma.
    gamma : float or None
        The closed-loop H-infinity norm of its controller (independently verified).
    gamma_design : float or None
        The gamma at which the controller was built.
    stable : bool or None
        Closed loop stable.
    seconds : float
        Wall time of the call.
    error : str or None
        Exception class name when the method raised.
    message : str or None
        The exception's message.
    gamma_sdp : float or None
        The LMI method's raw SDP optimum (``stats["gamma_opt_sdp"]``, or ``"gamma_sdp"``);
        None for the Riccati method or when the stats do not carry it.
    gamma_lower, gamma_upper : float or None
        The method's bracket on the optimum (``stats["gamma_lower"]``,
        ``stats["gamma_upper"]``) when it reports one.
    result : HinfResult or None
        The full result (not serialized).
    """

    method: str
    ok: bool
    gamma_opt: float | None = None
    gamma: float | None = None
    gamma_design: float | None = None
    stable: bool | None = None
    seconds: float = 0.0
    error: str | None = None
    message: str | None = None
    gamma_sdp: float | None = None
    gamma_lower: float | None = None
    gamma_upper: float | None = None
    result: object = field(default=None, repr=False, compare=False)

    def to_dict(self):
        """JSON-ready dict (numbers, strings, None)."""
        return dict(method=self.method, ok=self.ok, gamma_opt=_num(self.gamma_opt),
                    gamma=_num(self.gamma), gamma_design=_num(self.gamma_design),
                    stable=self.stable, seconds=float(self.seconds), error=self.error,
                    message=self.message, gamma_sdp=_num(self.gamma_sdp),
                    gamma_lower=_num(self.gamma_lower), gamma_upper=_num(self.gamma_upper))


@dataclass(frozen=True)
class CrosscheckReport:
    """The comparison of the LMI and Riccati answers on one plant.

    Attributes
    ----------
    lmi, riccati : MethodOutcome
    gap : float or None
        ``|gamma_opt_lmi - gamma_opt_riccati| / max(gamma_opt_lmi, gamma_opt_riccati)``
        (None unless both methods succeeded; 0 when both optima are 0). On regular plants
        ``gamma_opt_lmi`` is the polished value: this gap certifies the polish.
    sdp_gap : float or None
        The same with the LMI's raw SDP optimum: what certifies the SDP (None when the
        LMI result carries no raw value).
    rtol, atol : float
        Tolerances of :attr:`agree`; ``atol`` is absolute (already multiplied by the
        plant's scale).
    agree : bool
        Both methods returned verified controllers and
        ``|gamma_opt_lmi - gamma_opt_riccati| <= rtol * max(...) + atol``.
    consistent : bool or None
        Neither controller beats the other method's optimum:
        ``gamma_m >= gamma_opt_other * (1 - rtol) - atol`` for both (None unless both
        succeeded). A violation means one optimum is wrong.
    plant : dict
        Sizes and ``dt`` of the plant.
    """

    lmi: MethodOutcome
    riccati: MethodOutcome
    gap: float | None
    rtol: float
    atol: float
    agree: bool
    consistent: bool | None
    plant: dict
    sdp_gap: float | None = None

    @property
    def outcomes(self):
        """``(lmi, riccati)``."""
        return (self.lmi, self.riccati)

    def to_dict(self):
        """JSON-ready dict: ``plant``, ``lmi``, ``riccati``, ``gap``, ``rtol``, ``atol``,
        ``agree``, ``consistent``."""
        return dict(plant=dict(self.plant), lmi=self.lmi.to_dict(), riccati=self.riccati.to_dict(),
                    gap=_num(self.gap), sdp_gap=_num(self.sdp_gap), rtol=self.rtol, atol=self.atol,
                    agree=self.agree, consistent=self.consistent, certifies=self.certifies())

    def certifies(self):
        """What each comparison shows, in words (a dict keyed by comparison)."""
        out = {}
        if self.sdp_gap is not None:
            out["sdp_vs_riccati"] = (
                f"raw SDP optimum {self.lmi.gamma_sdp:.10g} vs Riccati {self.riccati.gamma_opt:.10g}: "
                f"relative gap {self.sdp_gap:.2e} -- the accuracy of the SDP (independent methods)")
        elif self.lmi.ok:
            out["sdp_vs_riccati"] = "the LMI result carries no raw SDP value: the SDP is not checked"
        if self.gap is not None:
            polished = (self.lmi.gamma_sdp is not None and self.lmi.gamma_opt is not None
                        and self.lmi.gamma_sdp != self.lmi.gamma_opt)
            what = ("the LMI value is polished on the Riccati boundary (the Riccati method's own "
                    "gamma-iteration where it applies): this does not check the SDP" if polished else
                    "the LMI value is the SDP's own: an independent confirmation")
            out["polished_vs_riccati"] = (
                f"LMI gamma_opt {self.lmi.gamma_opt:.10g} vs Riccati {self.riccati.gamma_opt:.10g}: "
                f"relative gap {self.gap:.2e} -- {what}")
        if self.consistent is not None:
            out["verified_norms"] = (
                f"verified norms: LMI controller {self.lmi.gamma:.10g}, Riccati controller "
                f"{self.riccati.gamma:.10g}; {'neither' if self.consistent else 'ONE'} beats the other "
                "method's optimum -- a check that needs neither optimiser to be right")
        return out

    def _rows(self):
        rows = []
        for o in self.outcomes:
            if o.ok:
                rows.append((o.method, f"{o.gamma_opt:.10g}", f"{o.gamma:.10g}", f"{o.gamma_design:.10g}",
                             "yes" if o.stable else "NO", f"{o.seconds:.3f}", ""))
            else:
                rows.append((o.method, "-", "-", "-", "-", f"{o.seconds:.3f}", f"{o.error}: {o.message}"))
        return rows

    def _verdict(self):
        if self.gap is None:
            failed = ", ".join(f"{o.method} failed ({o.error})" for o in self.outcomes if not o.ok)
            return f"INCOMPLETE: {failed}; no comparison"
        gap = f"{self.gap:.2e}"
        state = "AGREE" if self.agree else "DISAGREE"
        cons = "" if self.consistent is None else (
            "; each controller respects the other's optimum" if self.consistent
            else "; INCONSISTENT: a controller beats the other method's optimum")
        sdp = "" if self.sdp_gap is None else f"; raw SDP vs Riccati: {self.sdp_gap:.2e}"
        return (f"{state}: relative gap {gap} (tolerance rtol {self.rtol:g}, atol {self.atol:.3g})"
                f"{sdp}{cons}")

    def to_markdown(self):
        """A Markdown table (one row per method) and the verdict line."""
        p = self.plant
        kind = "continuous" if not p["dt"] else f"discrete, dt = {p['dt']:g}"
        lines = [f"Plant: nx = {p['nx']}, nw = {p['nw']}, nu = {p['nu']}, nz = {p['nz']}, "
                 f"ny = {p['ny']} ({kind})", "",
                 "| method | gamma_opt | achieved gamma (verified) | gamma_design | closed loop stable "
                 "| time (s) | error |",
                 "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in self._rows():
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |")
        lines += ["", self._verdict(), ""]
        lines += [f"- {v}" for v in self.certifies().values()]
        return "\n".join(lines)

    def __repr__(self):
        lines = [f"CrosscheckReport({self._verdict()})"]
        for r in self._rows():
            m, gopt, g, gd, st, sec, err = r
            if err:
                lines.append(f"  {m:8s} FAILED after {sec} s: {err}")
            else:
                lines.append(f"  {m:8s} gamma_opt = {gopt}, achieved = {g} (design {gd}), "
                             f"stable: {st}, {sec} s")
        return "\n".join(lines)


def _run(P, method, settings):
    t0 = time.perf_counter()
    try:
        res = hinfsyn(P, method=method, settings=settings)
    except Exception as exc:  # recorded, not raised: the report says which method failed and why
        return MethodOutcome(method, False, seconds=time.perf_counter() - t0,
                             error=type(exc).__name__, message=str(exc))
    sec = time.perf_counter() - t0
    ver = res.verification
    stats = res.stats if isinstance(getattr(res, "stats", None), dict) else {}
    sdp = _stat(stats, "gamma_opt_sdp", "gamma_sdp") if method == "lmi" else None
    return MethodOutcome(method, bool(ver.passed), gamma_opt=float(res.gamma_opt), gamma=float(res.gamma),
                         gamma_design=float(res.gamma_design), stable=bool(ver.stable), seconds=sec,
                         gamma_sdp=sdp, gamma_lower=_stat(stats, "gamma_lower"),
                         gamma_upper=_stat(stats, "gamma_upper"), result=res)


def _stat(stats, *keys):
    """The first of ``keys`` in a result's stats that holds a finite number, else None.

    Read defensively: the stats schema is shared by the methods and may grow; a missing or
    non-numeric entry means "not reported", never an error of the crosscheck.
    """
    for k in keys:
        try:
            v = _num(stats.get(k))
        except (TypeError, ValueError):
            v = None
        if v is not None:
            return v
    return None


def crosscheck(P, nmeas=None, ncon=None, settings=None, *, rtol=CROSSCHECK_RTOL, atol=None):
    """Synthesize with both methods and compare.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or (A, B, C, D) tuple
        Continuous or discrete.
    nmeas, ncon : int, optional
        Needed when P is not a GeneralizedPlant (python-control convention).
    settings : Settings, optional
        Passed to both methods.
    rtol : float
        Relative tolerance of :attr:`CrosscheckReport.agree` (default
        :data:`CROSSCHECK_RTOL` = 1e-6).
    atol : float, optional
        Absolute tolerance; default ``CROSSCHECK_ATOL * P.scale()``.

    Returns
    -------
    CrosscheckReport
        Never raises for a failure of one method: the report records the exception's
        class and message (e.g. AssumptionError of the Riccati method on a singular
        plant, which the LMI method solves).
    """
    P = as_plant(P, nmeas, ncon)
    settings = DEFAULT_SETTINGS if settings is None else settings
    if atol is None:
        atol = CROSSCHECK_ATOL * P.scale()
    lmi = _run(P, "lmi", settings)
    ric = _run(P, "riccati", settings)
    gap = consistent = sdp_gap = None
    agree = False
    if lmi.ok and ric.ok:
        a, b = lmi.gamma_opt, ric.gamma_opt
        big = max(abs(a), abs(b))
        gap = abs(a - b) / big if big > 0 else 0.0
        if lmi.gamma_sdp is not None:
            big_s = max(abs(lmi.gamma_sdp), abs(b))
            sdp_gap = abs(lmi.gamma_sdp - b) / big_s if big_s > 0 else 0.0
        agree = abs(a - b) <= rtol * big + atol
        consistent = bool(lmi.gamma >= b * (1 - rtol) - atol and ric.gamma >= a * (1 - rtol) - atol)
    plant = dict(nx=P.nx, nw=P.nw, nu=P.nu, nz=P.nz, ny=P.ny, dt=P.dt)
    return CrosscheckReport(lmi=lmi, riccati=ric, gap=gap, rtol=float(rtol), atol=float(atol),
                            agree=bool(agree), consistent=consistent, plant=plant, sdp_gap=sdp_gap)
