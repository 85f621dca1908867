r"""Singular plants: upper bounds on gamma* and controllers from regularized Riccati designs.

For a plant whose D12 or D21 is rank deficient the elimination SDP's value is only as good
as the solver's accuracy at a boundary that is not attained: on ``singular_d12_plant`` it
ended ``optimal`` at 0.590954 where a verified controller achieves 0.586959 (an independent
review, 2026-12-18, by a Tustin-image design). The regularized plant

    z_eps = [z; eps u],   y = C2 x + D21 w + eps v,   w_eps = [w; v]

(``D12 -> [D12; eps I]``, ``D21 -> [D21, eps I]``) is regular, and every controller's loop
on P is a sub-block of its loop on it: ``gamma*(eps) >= gamma*`` for every ``eps``, and a
controller with ``||F_l(P_eps, K)|| < gamma`` has ``||F_l(P, K)|| < gamma``. Its optimum
from the Riccati method (accurate for the cheap-control data through the extended pencil,
:mod:`lmihinf.riccati._pencil`) is therefore an upper bound on gamma*, and its central
controller a verified candidate for the controller stage. ``gamma*(eps) - gamma*`` falls
like ``sqrt(eps)`` on that plant (7.2e-4 from 1e-6 to 1e-7), so ``eps`` goes down to 1e-10
of the data's scale.
"""

from __future__ import annotations

import warnings

import numpy as np

from .._errors import LmihinfError, NumericalWarning
from ..plant import GeneralizedPlant

__all__ = ["EPSILONS", "regularized", "upper_bound", "design"]

#: The regularizations tried, relative to the plant's scale (``P.scale()``), largest first.
EPSILONS = (1e-4, 1e-6, 1e-8, 1e-10)
# the regularized controller is designed this far (relative) above the regularized optimum
_CLOSE = 1e-5


def regularized(P, eps):
    """The regular plant ``P_eps`` of the module docstring (continuous or discrete)."""
    b = P.blocks
    n, nz, nw, nu, ny = P.nx, P.nz, P.nw, P.nu, P.ny
    D11 = np.zeros((nz + nu, nw + ny))
    D11[:nz, :nw] = b["D11"]
    return GeneralizedPlant(b["A"], np.hstack([b["B1"], np.zeros((n, ny))]), b["B2"],
                            np.vstack([b["C1"], np.zeros((nu, n))]), b["C2"], D11,
                            np.vstack([b["D12"], eps * np.eye(nu)]), np.hstack([b["D21"], eps * np.eye(ny)]),
                            b["D22"], dt=P.dt)


def _riccati(name, *args, **kwargs):
    from .. import riccati  # the Riccati method is independent of this package

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumericalWarning)
        return getattr(riccati, name)(*args, **kwargs)


def upper_bound(P, settings, stats):
    """``((eps, achieved, K), ...)``: for each regularization the Riccati method designs
    (its optimum, then a controller 1e-5 above it, else at its default backoff), the
    controller and its verified norm on P itself -- an achieved level, so an upper bound
    on gamma* whatever the accuracy of the regularized optimum (on COMPleib IH the
    optimum at 2e-8 of the scale came out 20.8 after 3.5e-3 at 2e-6). Stops when a smaller
    ``eps`` achieves no better. Each run recorded in ``stats["solves"]``."""
    from .._result import verify_controller

    scale = max(P.scale(), np.finfo(float).tiny)
    out = []
    for rel in EPSILONS:
        eps = rel * scale
        Pe = regularized(P, eps)
        try:
            g = float(_riccati("optimum", Pe, settings)[0])
            try:
                K = _riccati("synthesize", Pe, gamma=g * (1.0 + _CLOSE), settings=settings).K
            except LmihinfError:
                K = _riccati("synthesize", Pe, settings=settings).K
        except LmihinfError as exc:
            stats["solves"].append(dict(phase="regularized", eps=eps, status=type(exc).__name__))
            continue
        _, ver, _ = verify_controller(P, K, np.inf, settings)
        achieved = float(ver.hinf_norm) if ver.stable else np.inf
        stats["solves"].append(dict(phase="regularized", eps=eps, status="verified" if ver.stable else "unstable",
                                    gamma=g, achieved=achieved))
        if out and not achieved < min(a for _, a, _ in out):
            break
        if np.isfinite(achieved):
            out.append((eps, achieved, K))
    return tuple(out)


def design(bounds, gamma_design):
    """The controller of the largest regularization (``bounds`` from :func:`upper_bound`)
    whose verified norm on P is below ``gamma_design``: ``(K, eps)``; LmihinfError when
    none is."""
    for eps, achieved, K in bounds:
        if achieved < gamma_design:
            return K, eps
    best = min((a for _, a, _ in bounds), default=np.inf)
    raise LmihinfError(f"no regularized design below gamma_design={gamma_design:.10g} (best {best:.10g})")
