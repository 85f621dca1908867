"""Stage 1 of the LMI pipeline: what every later stage needs, computed once.

The input was validated at the public boundary (:func:`lmihinf.hinfsyn`); here the
stabilizability/detectability test (O(n^3), :mod:`lmihinf._stabilizability`), the
``D22 = 0`` blocks (``D22`` is restored by the loop shift afterwards) and the initial
scaling (:func:`lmihinf.lmi._scaling.initial_scaling`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._stabilizability import require_stabilizable_detectable
from ._polish import polishable
from ._scaling import Scaling, initial_scaling

__all__ = ["Prepared", "prepare"]


@dataclass(frozen=True)
class Prepared:
    """The plant as the LMI stages see it.

    Attributes
    ----------
    P : GeneralizedPlant
        The user's plant.
    dt : float
    b0 : dict
        The user's blocks with ``D22 = 0``.
    scaling : Scaling
        The initial scaling (balancing, input/output, exogenous, frequency).
    bs : dict
        ``scaling.apply(b0)``.
    regular : bool
        D12 full column rank and D21 full row rank (of the bilinear image for dt > 0):
        gamma_opt can be polished on the Riccati boundary.
    unit : float
        The gain level of the data, ``||D11|| + ||B1|| ||C1|| / ||A||`` (norms of the
        user's blocks): gamma_opt below ``_tuning.ZERO_GAMMA`` times it counts as zero.
    origin : GeneralizedPlant
        The plant whose optimum this one's equals, for the Riccati polish: P itself, or
        the discrete plant whose bilinear image P is (the Riccati method picks its own
        map, and its assumption report is the discrete plant's).
    """

    P: object
    dt: float
    b0: dict
    scaling: Scaling
    bs: dict
    regular: bool
    unit: float
    origin: object = None


def prepare(P, settings, origin=None):
    """Stage 1: stabilizability/detectability, D22 removed, initial scaling (``origin``:
    see :class:`Prepared`, default P)."""
    require_stabilizable_detectable(P, settings)
    b0 = P.blocks
    b0["D22"] = np.zeros_like(b0["D22"])
    sc = initial_scaling(b0, P.dt)
    nrm = lambda k: float(np.linalg.norm(b0[k], 2)) if b0[k].size else 0.0  # noqa: E731
    bc = nrm("B1") * nrm("C1")
    unit = nrm("D11") + bc / max(nrm("A"), 1e-12 * (1.0 + bc))
    return Prepared(P=P, dt=P.dt, b0=b0, scaling=sc, bs=sc.apply(b0),
                    regular=bool(polishable(b0, P.dt, settings)), unit=unit,
                    origin=P if origin is None else origin)
