"""System analysis: H-infinity and H2 norms, and the standard assumptions of a plant.

Public functions
----------------
hinfnorm           H-infinity norm and peak frequency (Hamiltonian / symplectic iteration)
h2norm             H2 norm from a Gramian
check_assumptions  the standard H-infinity assumptions, one by one, in a report
"""

from __future__ import annotations

import numpy as np

from ._assumptions import AssumptionItem, AssumptionReport
from ._assumptions import check_assumptions as _check_assumptions
from ._h2 import h2norm_data
from ._hinfnorm import hinfnorm_data, is_stable_data
from .plant import as_statespace_data

__all__ = ["hinfnorm", "h2norm", "check_assumptions", "AssumptionReport", "AssumptionItem"]


def hinfnorm(sys, rtol=1e-10):
    r"""H-infinity norm of a stable system, and the frequency where it is attained.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, GeneralizedPlant or tuple
        ``(A, B, C, D)`` or ``(A, B, C, D, dt)``; ``dt = 0`` (or None) is continuous time,
        ``dt > 0`` a sampling time.
    rtol : float
        Relative accuracy: the returned value ``g`` is attained (``sigma_max(G) = g`` at
        ``omega_peak``, up to round-off) and the true norm is at most
        ``(1 + 2 rtol) g``.

    Returns
    -------
    norm : float
        ``sup_omega sigma_max(G(j omega))`` (``G(e^{j omega dt})`` for discrete time);
        ``inf`` when ``A`` has an eigenvalue on or beyond the stability boundary (within a
        round-off margin relative to ``||A||``), whether or not that mode is
        controllable and observable.
    omega_peak : float
        Peak frequency in rad/s (``inf`` when the peak is at infinite frequency, i.e. the
        norm is ``sigma_max(D)``; for discrete time ``angle / dt``, at most ``pi / dt``).
        For an unstable system, the frequency of the most unstable pole.

    Notes
    -----
    Level-set iteration of Bruinsma and Steinbuch (1990) / Boyd and Balakrishnan (1990):
    at a level ``gamma`` the frequencies where a singular value of ``G`` equals
    ``gamma`` are the imaginary-axis (unit-circle) eigenvalues of a Hamiltonian
    (symplectic) pencil, written here in the extended form with ``u`` kept as a variable
    so that no ``(D^T D - gamma^2 I)^{-1}`` is formed. The crossings are computed on a
    balanced real Schur realization with a scale-aware axis test; every value of
    ``sigma_max`` is evaluated on the data as given with iterative refinement in twice
    the precision (accurate on badly conditioned realizations); an independent pass at
    every pole's frequency window re-enters the iteration if it finds a higher value.
    ``norm`` equals ``sigma_max`` at ``omega_peak``. See :mod:`lmihinf._hinfnorm`; the
    accuracy against a 30-digit reference on a stress family of lightly damped, stiff,
    MIMO and discrete systems in badly conditioned realizations is in
    ``benchmarks/results/hinfnorm_speed.json``.

    References
    ----------
    N. A. Bruinsma and M. Steinbuch, Systems & Control Letters 14(4):287-293, 1990.
    doi:10.1016/0167-6911(90)90049-Z

    S. Boyd and V. Balakrishnan, Systems & Control Letters 15(1):1-7, 1990.
    doi:10.1016/0167-6911(90)90037-U
    """
    A, B, C, D, dt = as_statespace_data(sys)
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol: expected a number in (0, 1), found {rtol!r}")
    # Below a few ulps the stopping test cannot be met; clamp rather than loop.
    rtol = max(float(rtol), 10 * np.finfo(float).eps)
    return hinfnorm_data(A, B, C, D, dt, rtol)


def h2norm(sys):
    r"""H2 norm of a stable system from its controllability Gramian, accurate for the data.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, GeneralizedPlant or tuple
        As for :func:`hinfnorm`.

    Returns
    -------
    float
        Continuous time: ``sqrt(trace(C P C^T))`` with ``A P + P A^T + B B^T = 0``;
        ``inf`` if ``D != 0`` or ``A`` is not stable. Discrete time:
        ``sqrt(trace(C P C^T + D D^T))`` with ``A P A^T - P + B B^T = 0``; ``inf`` if ``A``
        is not stable.

    Notes
    -----
    The states are first balanced by an exact diagonal similarity (powers of 2, with B
    and C), and the Gramian is refined with residuals and the trace computed in twice
    the working precision (:mod:`lmihinf._h2`), so that the value does not depend on the
    realization beyond the conditioning of the data itself.

    References
    ----------
    K. Zhou, J. C. Doyle and K. Glover, Robust and Optimal Control, Prentice Hall, 1996,
    ch. 4 (Gramian formula of the H2 norm). ISBN 0-13-456567-3.
    """
    A, B, C, D, dt = as_statespace_data(sys)
    if dt == 0 and np.any(D != 0):
        return np.inf
    if not is_stable_data(A, dt)[0]:
        return np.inf
    return h2norm_data(A, B, C, D, dt)


def check_assumptions(P, nmeas=None, ncon=None, *, settings=None):
    """Test the standard H-infinity assumptions of a plant, one by one.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or tuple
        A :class:`GeneralizedPlant`, or a state-space model ``(A, B, C, D[, dt])`` with
        ``nmeas`` and ``ncon`` as for :func:`lmihinf.hinfsyn` (python-control's convention:
        the last ``nmeas`` outputs are y, the last ``ncon`` inputs are u).
    nmeas, ncon : int, optional
        Required unless P is a GeneralizedPlant (then they must match it when given).
    settings : Settings, optional
        ``rank_rtol`` (rank decisions) and ``axis_rtol`` (boundary decisions) are used.

    Returns
    -------
    AssumptionReport
        ``report.regular``: all standard Riccati assumptions hold;
        ``report.stabilizable_detectable``: a stabilizing controller exists;
        ``report.failures()``: the failing items; ``report["zeros_12"]`` etc. by key.

    Raises
    ------
    DimensionError
        P is not a plant, or nmeas/ncon are missing, out of range or do not match P.

    Notes
    -----
    (A1)-(A4) of Glover and Doyle (1988); see :mod:`lmihinf._assumptions` for the
    algorithms and their tolerances.
    """
    from ._errors import DimensionError
    from ._settings import Settings
    from .plant import GeneralizedPlant
    from .synthesis import as_plant

    if not isinstance(P, GeneralizedPlant) and nmeas is None and ncon is None:
        raise DimensionError(f"P: expected a GeneralizedPlant, or a state-space model with nmeas and ncon, "
                             f"found {type(P).__name__}")
    if settings is not None and not isinstance(settings, Settings):
        raise DimensionError(f"settings: expected a lmihinf.Settings, found {type(settings).__name__}")
    return _check_assumptions(as_plant(P, nmeas, ncon), settings=settings)

