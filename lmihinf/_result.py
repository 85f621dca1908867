"""The synthesis result and its independent verification.

Both synthesis methods (LMI and Riccati) return the same :class:`HinfResult`, and both
call :func:`verify_controller` before returning: the closed loop is rebuilt from the
plant and the controller through :meth:`GeneralizedPlant.lft`, its poles are computed,
and its H-infinity norm is computed by :func:`lmihinf.hinfnorm` (a Hamiltonian /
symplectic-pencil iteration that shares no code with either synthesis method).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._settings import DEFAULT_SETTINGS
from ._balance import balance_exact

__all__ = ["HinfResult", "Verification", "verify_controller"]


@dataclass(frozen=True)
class Verification:
    """What was checked about a controller, independently of how it was computed.

    Attributes
    ----------
    stable : bool
        All closed-loop poles strictly inside the stability region (with the margin of
        ``Settings.stability_rtol``).
    spectral_abscissa : float
        max Re(pole) for continuous time; for discrete time ``max |pole| - 1``.
        Negative means stable in both cases.
    hinf_norm : float
        The closed-loop H-infinity norm computed by :func:`lmihinf.hinfnorm` (inf if
        unstable).
    omega_peak : float
        Frequency of the peak (rad/s, or rad/sample times 1/dt for discrete time).
    gamma_bound : float
        The bound the norm was checked against.
    norm_ok : bool
        ``hinf_norm <= gamma_bound * (1 + Settings.verify_rtol)``.
    lmi_margins : dict or None
        For the LMI method: the minimum eigenvalue margins of the solved LMIs.
    riccati_checks : dict or None
        For the Riccati method: the residuals and conditions checked.
    notes : tuple of str
        Human-readable remarks (recoveries performed, warnings).
    dt : float
        Sampling time of the closed loop (0: continuous); :meth:`summary` reports the
        spectral radius ``1 + spectral_abscissa`` for discrete time.
    """

    stable: bool
    spectral_abscissa: float
    hinf_norm: float
    omega_peak: float
    gamma_bound: float
    norm_ok: bool
    lmi_margins: dict | None = None
    riccati_checks: dict | None = None
    notes: tuple = ()
    dt: float = 0.0

    @property
    def passed(self):
        """True when the closed loop is stable and its norm is within ``gamma_bound``."""
        return bool(self.stable and self.norm_ok)

    def summary(self):
        """One line saying what was verified."""
        state = "PASSED" if self.passed else "FAILED"
        if self.stable:
            loop = "stable"
        elif self.spectral_abscissa < 0:
            # inside the boundary, but not by more than the stability test's margin (the
            # round-off level of a high-gain loop, or stability_rtol): not shown unstable
            loop = "NOT certified stable (an eigenvalue within the stability margin of the boundary)"
        else:
            loop = "UNSTABLE"
        return (f"verification {state}: closed loop {loop} "
                + (f"(spectral radius {1.0 + self.spectral_abscissa:.6g})" if self.dt
                   else f"(spectral abscissa {self.spectral_abscissa:.3e})")
                + f", ||Tzw||_inf = {self.hinf_norm:.10g} "
                f"{'<=' if self.norm_ok else '>'} bound {self.gamma_bound:.10g}")


@dataclass(frozen=True)
class HinfResult:
    """The outcome of :func:`lmihinf.hinfsyn`.

    Attributes
    ----------
    K : control.StateSpace
        The controller, to be connected as ``u = K y`` (see :mod:`lmihinf.plant`).
    gamma : float
        The closed-loop H-infinity norm achieved by ``K``, computed independently by
        :func:`lmihinf.hinfnorm` on the closed loop.
    gamma_opt : float
        The optimal (infimal) gamma found by the method: the certificate's value.
    closed_loop : control.StateSpace
        ``F_l(P, K)`` from w to z.
    method : str
        ``"lmi"`` or ``"riccati"``.
    certificate : dict
        The matrices proving the result: ``R``, ``S`` (elimination LMI at gamma_opt) and
        ``X``, ``Y`` (change-of-variables LMI at the controller's gamma) for the LMI
        method; ``X``, ``Y`` (stabilizing Riccati solutions X_inf, Y_inf) for Riccati.
    verification : Verification
    stats : dict
        Solver status, iteration counts, times per phase in seconds, etc.
    plant : GeneralizedPlant
    gamma_design : float
        The gamma at which the controller was built (``(1 + backoff) * gamma_opt`` or the
        requested gamma).
    gamma_lower : float or None
        A certified lower bound on the optimum gamma* (LMI method: from the elimination
        SDP's dual, see :mod:`lmihinf.lmi._dual_bound`); None when not available.
    """

    K: Any
    gamma: float
    gamma_opt: float
    closed_loop: Any
    method: str
    certificate: dict
    verification: Verification
    stats: dict = field(default_factory=dict)
    plant: Any = None
    gamma_design: float = float("nan")
    gamma_lower: float | None = None

    @property
    def gamma_upper(self):
        """Upper bound on gamma*: the verified closed-loop norm (= :attr:`gamma`)."""
        return self.gamma

    @property
    def X(self):
        """Certificate matrix X (see :attr:`certificate`)."""
        return self.certificate.get("X")

    @property
    def Y(self):
        """Certificate matrix Y (see :attr:`certificate`)."""
        return self.certificate.get("Y")

    @property
    def R(self):
        """Certificate matrix R of the elimination LMI (LMI method only)."""
        return self.certificate.get("R")

    @property
    def S(self):
        """Certificate matrix S of the elimination LMI (LMI method only)."""
        return self.certificate.get("S")

    @property
    def info(self):
        """dict with gamma_opt, gamma_design, method, verification and stats."""
        return dict(gamma_opt=self.gamma_opt, gamma_design=self.gamma_design, method=self.method,
                    verification=self.verification, stats=self.stats)

    def __iter__(self):
        """Unpack like python-control: ``K, CL, gamma, info = hinfsyn(...)``."""
        return iter((self.K, self.closed_loop, self.gamma, self.info))

    def __repr__(self):
        nk = self.K.nstates
        return (f"HinfResult(method={self.method!r}, gamma={self.gamma:.8g}, gamma_opt={self.gamma_opt:.8g}, "
                f"controller order {nk}, {self.verification.summary()})")


def stability_measure(A_cl, dt):
    """Spectral abscissa (continuous) or spectral radius minus one (discrete) of A_cl."""
    if A_cl.size == 0:
        return -np.inf
    ev = np.linalg.eigvals(A_cl)
    return float(np.max(np.abs(ev)) - 1.0) if dt > 0 else float(np.max(ev.real))


def is_stable(A_cl, dt, settings=DEFAULT_SETTINGS):
    """Scale-aware strict stability test used by every verification.

    Every eigenvalue's distance from the boundary must exceed ``stability_rtol`` times
    its own modulus (continuous: a damping ratio) or its distance from 1 (discrete),
    plus the round-off level ``100 n eps ||A_b||`` of the closed loop balanced by an
    exact power-of-2 similarity. A margin relative to ``||A_cl||`` would call a weight's
    pole at -2e-7 (present in every closed loop) unstable next to a fast controller,
    and an unbalanced norm would make the verdict depend on the state units.
    """
    if A_cl.size == 0:
        return True
    Ab = balance_exact(np.asarray(A_cl, float))[0]
    ev = np.linalg.eigvals(Ab)
    rnd = 100 * Ab.shape[0] * np.finfo(float).eps * max(1.0, np.linalg.norm(Ab, 1))
    if dt > 0:
        return bool(np.all(1.0 - np.abs(ev) > settings.stability_rtol * np.abs(1.0 - ev) + rnd))
    return bool(np.all(-ev.real > settings.stability_rtol * np.abs(ev) + rnd))


def verify_controller(P, K, gamma_bound, settings=DEFAULT_SETTINGS, *, lmi_margins=None,
                      riccati_checks=None, notes=()):
    """Close the loop and verify it independently.

    Parameters
    ----------
    P : GeneralizedPlant
    K : control.StateSpace
    gamma_bound : float
        The norm the closed loop must not exceed (up to ``settings.verify_rtol``).
    settings : Settings

    Returns
    -------
    closed_loop : control.StateSpace
    verification : Verification
    seconds : float
        Time spent.
    """
    from .analysis import hinfnorm

    t0 = time.perf_counter()
    CL = P.lft(K)
    A_cl = np.asarray(CL.A, float)
    measure = stability_measure(A_cl, P.dt)
    stable = is_stable(A_cl, P.dt, settings)
    if stable:
        norm, wpk = hinfnorm(CL, rtol=settings.hinfnorm_rtol)
    else:
        norm, wpk = float("inf"), float("nan")
    ok = bool(np.isfinite(norm) and norm <= gamma_bound * (1.0 + settings.verify_rtol))
    ver = Verification(stable=bool(stable), spectral_abscissa=measure,
                       hinf_norm=float(norm), omega_peak=float(wpk), gamma_bound=float(gamma_bound),
                       norm_ok=ok, lmi_margins=lmi_margins, riccati_checks=riccati_checks,
                       notes=tuple(notes), dt=float(P.dt or 0.0))
    return CL, ver, time.perf_counter() - t0
