r"""Multi-objective output feedback: mixed H2/H-infinity with LMI pole regions.

One Lyapunov pair ``(X, Y)`` for every objective (Scherer, Gahinet and Chilali 1997,
Sec. IV): the closed-loop matrices after the change of variables of SGC97 eq. (29)
(:mod:`lmihinf.lmi._region_lmi`, ``XY, AA, BB, CC, DD``) enter

* the H-infinity channel ``w[wi] -> z[zi]`` at level ``gamma``, ``g = gamma^2``: the
  bounded-real inequality in the form with the blocks ``-I`` (w) and ``-g I`` (z), the
  congruence of ``[[He(X_cl A), X_cl B, C^T], [*, -I, D^T], [*, *, -g I]] < 0``
  (SGC97 Sec. IV-A up to the scaling ``X_cl -> X_cl / gamma``), continuous and
  discrete (ibid. Sec. VI):

  .. math::

      \begin{bmatrix} \mathrm{He}\,\mathcal{A} & \mathcal{B} & \mathcal{C}^T \\
        * & -I & \mathcal{D}^T \\ * & * & -g I \end{bmatrix} < 0, \qquad
      \begin{bmatrix} \mathcal{X} & \mathcal{A} & \mathcal{B} & 0 \\
        * & \mathcal{X} & 0 & \mathcal{C}^T \\ * & * & I & \mathcal{D}^T \\
        * & * & * & g I \end{bmatrix} > 0 .

  Alone, every form of the lemma is exact; shared with the H2 inequality (whose
  ``X_cl B B^T X_cl`` term has weight 1) the forms differ. In this one the quadratic
  term has weight 1 too, so ``X_cl^{-1}`` plays the role of a controllability Gramian
  in both, and the mixed problem is invariant under the scalings ``w -> cw w``,
  ``z -> cz z`` (both certificates map as ``X_cl -> X_cl / cw^2``). With the
  ``-gamma I, -gamma I`` form of :mod:`lmihinf.lmi._change_of_variables` a common
  ``X_cl`` must serve ``X_cl / gamma`` in one and ``X_cl`` in the other: on SGC97 Ex. 7
  the mixed optimum came out 10x the single-objective optima;
* the H2 channel, ``nu^2 < trace(Q)`` (SGC97 Sec. IV-B; the auxiliary ``Q``):
  continuous ``[[He AA, BB], [*, -I]] < 0``, ``[[XY, CC^T], [*, Q]] > 0`` and
  ``DD = 0`` (a nonzero direct feedthrough makes the continuous H2 norm infinite:
  ``D11 + D12 D_K D21 = 0`` is imposed on ``D_K``, and when no ``D_K`` achieves it an
  :class:`InfeasibleError` says so); discrete (ibid. Sec. VI)
  ``[[XY, AA, BB], [*, XY, 0], [*, *, I]] > 0``, ``[[Q, CC, DD], [*, XY, 0], [*, *, I]] > 0``;
* the pole region, ``L (x) XY + M (x) AA + M^T (x) AA^T < 0`` per characteristic block
  (Chilali and Gahinet 1996, Theorem 2.2; SGC97 Sec. IV-C).

``minimize alpha g + beta trace(Q)`` (the ``objective=(alpha, beta)``) subject to the
bounds is one SDP; its value is an infimum (at the optimum ``I - X Y`` is singular), so
the controller is taken, as in :func:`lmihinf.hinfsyn`, from the most interior point of
the LMIs with the objective at ``(1 + lmi_backoff)`` times the optimum (the margin
relative to the optimum's ``X, Y``), and verified independently
(:func:`lmihinf.hinfnorm`, :func:`lmihinf.h2norm`, the closed-loop eigenvalues against
the region's ``f_D``).

With an H-infinity channel and no H2 channel (the pole-placement designs) one SDP
replaces that pair: the strict optimum, ``minimize alpha g`` with every LMI at least
``_tuning.STRICT_MARGIN`` inside, relative to the normalization by the channel's
certificates at its optimum without the region (:func:`_engine_start`); its point is
strictly feasible by construction, and the controller from it is verified the same way.
Only when that SDP has no usable point or its controller fails verification does the
optimum and most-interior-point pair follow (:func:`_strict_design`).

Cost. Each channel enters the LMIs reduced to the directions that reach the loop
(:mod:`lmihinf.lmi._channel`: an orthogonal congruence, exact), which shrinks the
bounded-real block of the wide weighted plants, and with it Clarabel's KKT
factorization. With an H-infinity channel and no H2 channel the SDPs start from the
coordinates and normalization of that channel's certificates at its unconstrained
optimum: on continuous regular plants from the Riccati solutions of the gamma-iteration
(no SDP), else from the H-infinity engine's gamma-optimal stage; the optimum SDP is
re-scaled only when it did not end ``optimal``. Otherwise the optimum SDP starts from
the initial scaling, with ``Settings.lmi_rescale_passes`` re-scaled passes.

Engine pieces used (stable building blocks of :mod:`lmihinf.lmi`): ``initial_scaling``
and ``certificate_scaling`` (``_scaling``), ``prepare`` and ``gamma_optimal`` (the
engine's first two stages), ``solve`` (``_solve``), ``reconstruct`` and ``loop_shift``
(``_reconstruct``), ``verify_controller`` (:mod:`lmihinf._result`); of the Riccati method
:func:`lmihinf.riccati.optimum_certificates`.

References
----------
C. Scherer, P. Gahinet and M. Chilali, "Multiobjective output-feedback control via LMI
optimization", IEEE Trans. Automatic Control 42(7):896-911, 1997. doi:10.1109/9.599969

M. Chilali and P. Gahinet, "H-infinity design with pole placement constraints: an LMI
approach", IEEE Trans. Automatic Control 41(3):358-367, 1996. doi:10.1109/9.486637
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg as sla
from scipy import sparse

from .._errors import DimensionError, InfeasibleError, LmihinfError, NumericalWarning, SolverError, VerificationError
from .._result import HinfResult, Verification, verify_controller
from .._settings import DEFAULT_SETTINGS, Settings
from ..regions import as_region
from ._channel import channel_blocks
from ._linalg import min_eig, null_basis
from ._reconstruct import loop_shift, reconstruct
from ._region_lmi import closed_loop_terms, region_lmis
from ._scaling import certificate_scaling, initial_scaling
from ._solve import solve
from ._tuning import MARGIN_EPS, STRICT_MARGIN

__all__ = ["mixed_syn", "MixedResult"]

# Backoffs (units of Settings.lmi_backoff) tried in turn when the margin SDP fails or the
# controller fails verification (same policy as the state-feedback LMI).
_BACKOFF_ESCALATION = (1.0, 4.0, 16.0, 64.0)
# Bound per state on trace(Xt + Yt) of the normalized margin problem (the engine's first
# rung, lmihinf.lmi._synthesize._RHO_LADDER). At 10 the paper plant's margin problem had
# no interior point (t < 0) at any backoff up to 0.32.
_RHO = 1e3


@dataclass(frozen=True)
class MixedResult:
    """The outcome of :func:`mixed_syn`.

    Attributes
    ----------
    K : control.StateSpace
        The controller (``u = K y``).
    closed_loop : control.StateSpace
        ``F_l(P, K)``, all channels.
    objectives : dict
        ``"hinf"``: ``bound_opt`` (the SDP's optimal gamma; from the strict optimum,
        see the module notes, the channel's H-infinity optimum without the region,
        which no controller meeting the region beats), ``bound`` (the gamma certified
        by the LMI at the controller), ``value`` (``hinfnorm`` of the channel's closed
        loop), ``ok``; ``"h2"`` likewise with ``h2norm``; ``"region"``: ``name``,
        ``worst_pole``, ``value`` (``max lambda_max f_D`` over the poles, < 0 inside),
        ``ok``. Only the requested ones.
    verification : Verification
        Of the H-infinity channel when there is one (else of stability only).
    certificate : dict
        ``X``, ``Y``: the common Lyapunov pair in the plant's units (the closed-loop
        Lyapunov matrix of the ``-g I, -I`` inequalities has ``X`` as its leading block
        and ``Y`` as that of its inverse). With the H-infinity objective alone (solved by
        :func:`lmihinf.lmi.synthesize`): that engine's ``R, S, X, Y``.
    stats : dict
    plant : GeneralizedPlant
    passed : bool
        Every requested objective verified.
    """

    K: Any
    closed_loop: Any
    objectives: dict
    verification: Verification
    certificate: dict
    stats: dict = field(default_factory=dict)
    plant: Any = None

    @property
    def passed(self):
        return bool(self.verification.stable and all(o["ok"] for o in self.objectives.values()))

    def as_hinf_result(self):
        """A :class:`lmihinf.HinfResult` of the H-infinity channel (as ``hinfsyn`` returns)."""
        if "hinf" not in self.objectives:
            raise DimensionError("as_hinf_result: the design has no H-infinity objective (pass hinf=...)")
        h = self.objectives["hinf"]
        return HinfResult(K=self.K, gamma=h["value"], gamma_opt=h["bound_opt"], closed_loop=self.closed_loop,
                          method="lmi", certificate=self.certificate, verification=self.verification,
                          stats=self.stats, plant=self.plant, gamma_design=h["bound"])

    def __repr__(self):
        parts = [f"{k}: " + (f"bound {v['bound']:.8g}, verified {v['value']:.8g}" if k != "region"
                             else f"{v['name']}, worst value {v['value']:.3g}") for k, v in self.objectives.items()]
        return f"MixedResult(order {self.K.nstates}, {'; '.join(parts)}, passed={self.passed})"


# ------------------------------------------------------------------------------------ validation
def _channel(P, spec, name):
    """(zi, wi) index arrays from ``(z_rows, w_cols)``; None entries mean all; names allowed."""
    if not isinstance(spec, (tuple, list)) or len(spec) != 2:
        raise DimensionError(f"{name}: expected a pair (z_rows, w_cols), found {spec!r}")
    out = []
    for part, size, names, what in ((spec[0], P.nz, P.z_names, "z"), (spec[1], P.nw, P.w_names, "w")):
        if part is None:
            out.append(np.arange(size))
            continue
        idx = []
        for item in np.atleast_1d(np.asarray(part, dtype=object)).tolist():
            if isinstance(item, str):
                if names is None or item not in list(names):
                    raise DimensionError(f"{name}: {what} channel {item!r} is not a name of the plant")
                idx.append(list(names).index(item))
            elif isinstance(item, (int, np.integer)) and not isinstance(item, bool) and 0 <= item < size:
                idx.append(int(item))
            else:
                raise DimensionError(f"{name}: {what} index {item!r} out of range 0..{size - 1}")
        if not idx or len(set(idx)) != len(idx):
            raise DimensionError(f"{name}: {what} channels must be a nonempty list without repeats, found {part!r}")
        out.append(np.asarray(idx))
    return tuple(out)


def _check(P, hinf, h2, objective, hinf_max, h2_max, region, dk_max, settings):
    if not isinstance(settings, Settings):
        raise DimensionError(f"settings: expected a lmihinf.Settings, found {type(settings).__name__}")
    if P.nx == 0:
        raise DimensionError("A: mixed synthesis needs at least one state, found a static plant")
    if hinf is None and h2 is None and region is None:
        hinf = (None, None)
    spec = dict(hinf=None if hinf is None else _channel(P, hinf, "hinf"),
                h2=None if h2 is None else _channel(P, h2, "h2"),
                region=None if region is None else as_region(region))
    if not isinstance(objective, (tuple, list)) or len(objective) != 2 or not all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
            and np.isfinite(v) and v >= 0 for v in objective):
        raise DimensionError(f"objective: expected (alpha, beta), two finite numbers >= 0, found {objective!r}")
    for nm, val in (("hinf_max", hinf_max), ("h2_max", h2_max), ("dk_max", dk_max)):
        if val is not None and (isinstance(val, bool) or not isinstance(val, (int, float, np.integer, np.floating))
                                or not np.isfinite(val) or val < 0 or (val == 0 and nm != "dk_max")):
            raise DimensionError(f"{nm}: expected None or a finite number > 0{' (or 0)' if nm == 'dk_max' else ''}, "
                                 f"found {val!r}")
    for ch, w, mx in (("hinf", objective[0], hinf_max), ("h2", objective[1], h2_max)):
        if spec[ch] is None and mx is not None:
            raise DimensionError(f"{ch}_max: given without a {ch} channel")
        if spec[ch] is not None and w == 0 and mx is None:
            raise DimensionError(f"{ch}: weight 0 in objective and no {ch}_max: the channel constrains nothing")
    spec.update(alpha=float(objective[0]), beta=float(objective[1]), hinf_max=hinf_max, h2_max=h2_max,
                dk_max=dk_max)
    return spec


def _h2_feedthrough(P, zi, wi, rank_rtol):
    """Continuous H2: raise unless some D_K makes ``D11 + D12 D_K D21 = 0`` on the channel."""
    D11, D12, D21 = P.D11[np.ix_(zi, wi)], P.D12[zi], P.D21[:, wi]
    if not np.any(D11):
        return
    scale = max(1.0, np.abs(D11).max())
    R = D11 - D12 @ np.linalg.pinv(D12, rcond=rank_rtol) @ D11 @ np.linalg.pinv(D21, rcond=rank_rtol) @ D21
    if np.abs(R).max() > 1e3 * rank_rtol * scale:
        raise InfeasibleError(
            "h2: the H2 norm cannot be finite: no controller feedthrough D_K makes D11 + D12 D_K D21 = 0 on "
            f"the H2 channel (residual {np.abs(R).max():.3e}); a continuous-time H2 norm needs a strictly "
            "proper closed loop")


# ------------------------------------------------------------------------------------ the LMIs
def _feedthrough(bs, spec, dt, rank_rtol):
    """``D_K`` as an affine expression, and whether it is free at all.

    Continuous H2 needs ``D11 + D12 D_K D21 = 0`` on its channel. With ``P``, ``Q`` the
    projections onto the row space of ``D12`` and the range of ``D21``, every solution is
    ``D_K = D_p + N12 Z1 + Z2 N21^T`` (``D_p = -D12^+ D11 D21^+``, ``N12``, ``N21``
    orthonormal bases of ``ker D12`` and ``ker D21^T``): parametrized so, the closed
    loop's feedthrough vanishes exactly when ``D_p = 0`` (D11 = 0; in particular
    ``D_K = 0`` exactly when D12 has full column rank or D21 full row rank), where an
    equality constraint would leave a round-off feedthrough and an infinite H2 norm.
    """
    nu, ny = bs["B2"].shape[1], bs["C2"].shape[0]
    if spec["dk_max"] == 0:
        return cp.Constant(np.zeros((nu, ny))), False
    if spec["h2"] is None or dt > 0:
        return cp.Variable((nu, ny)), True
    zi, wi = spec["h2"]
    D11, D12, D21 = bs["D11"][np.ix_(zi, wi)], bs["D12"][zi], bs["D21"][:, wi]
    Dp = -np.linalg.pinv(D12, rcond=rank_rtol) @ D11 @ np.linalg.pinv(D21, rcond=rank_rtol)
    N12, N21 = null_basis(D12, rank_rtol), null_basis(D21.T, rank_rtol)
    expr, free = cp.Constant(Dp), False
    if N12.shape[1]:
        expr, free = expr + N12 @ cp.Variable((N12.shape[1], ny)), True
    if N21.shape[1]:
        expr, free = expr + cp.Variable((nu, N21.shape[1])) @ N21.T, True
    return expr, free


def _variables(n, Dh, weights):
    nu, ny = Dh.shape
    v = dict(Xt=cp.Variable((n, n), symmetric=True), Yt=cp.Variable((n, n), symmetric=True),
             At=cp.Variable((n, n)), Bt=cp.Variable((n, ny)), Ct=cp.Variable((nu, n)),
             Dh=Dh, g=cp.Variable(), q=None)
    v.update(_denormalized(v, weights))
    return v


def _denormalized(v, weights):
    """``X, Y, Ah, Bh, Ch`` from the normalized unknowns (cvxpy expressions or ndarrays)."""
    Lr, Ls = weights
    return dict(X=Ls @ v["Xt"] @ Ls.T, Y=Lr @ v["Yt"] @ Lr.T, Ah=Ls @ v["At"] @ Lr.T, Bh=Ls @ v["Bt"],
                Ch=v["Ct"] @ Lr.T)


# the unknowns the LMIs are affine in, in the order of _affine_lmis's vector
_UNKNOWNS = ("Xt", "Yt", "At", "Bt", "Ct", "Dh", "g", "q")


def _affine_lmis(bs, dt, channels, region_blocks, v, weights, Tc):
    """The LMIs of :func:`_lmis` (symmetrized, the congruence ``Tc`` applied when given)
    as ``(expression, sense)``, each expression one affine map of one vector of unknowns.

    The maps are evaluated in floating point on the unit vectors (the LMIs are affine in
    the unknowns, so this is exact up to rounding). Why: cvxpy compiles a few nodes with
    a sparse coefficient matrix much faster than the expression tree of products, Kronecker
    products and block matrices (benchmarks/results/mixed.json, ``build`` of the strict
    SDP; the tree took 0.13 s to compile on the same machine).
    """
    keys = [k for k in _UNKNOWNS if v[k] is not None]
    shapes = [(1, 1) if k == "g" else v[k].shape for k in keys]
    sizes = [r * c for r, c in shapes]
    # the unknowns at 0 and at each unit vector: one stack of N + 1 points
    points = np.vstack([np.zeros(sum(sizes)), np.eye(sum(sizes))])
    num = {k: _tr(p.reshape((-1, c, r))) for k, p, (r, c) in zip(keys, np.split(points, np.cumsum(sizes)[:-1], axis=1),
                                                               shapes)}
    num.setdefault("q", None)
    num.update(_denormalized(num, weights))
    vec = cp.hstack([cp.reshape(v[k], (1,), order="F") if k == "g" else cp.vec(v[k], order="F") for k in keys])
    out = []
    for E, sense, layout in _lmis(bs, dt, channels, region_blocks, num):
        E = _congruence(E, layout, Tc) if Tc is not None else E
        E = 0.5 * (E + _tr(E))
        # column i: vec(E(e_i)) - vec(E(0)), vec stacking columns (cvxpy's order "F")
        F = _tr(E[1:] - E[0]).reshape(E.shape[0] - 1, -1).T
        expr = cp.reshape(sparse.csc_matrix(F) @ vec + _tr(E[0]).ravel(), E.shape[1:], order="F")
        out.append((expr, sense))
    return out


def _lmis(bs, dt, channels, region_blocks, v):
    """The constraints as ``(matrix, sense, layout)`` triples, at numeric unknowns ``v``
    (each unknown an array, or a stack of them along a leading axis: one stack of
    matrices per constraint).

    sense -1: ``< 0``, +1: ``> 0``; layout: the diagonal blocks, ``"x"`` for one of the
    size ``2 n`` of ``[[Y, I], [I, X]]`` (the congruence of the relative margin acts on
    those, see :func:`_sdp`), an int for the size of another.

    ``channels``: the reduced blocks (:func:`lmihinf.lmi._channel.channel_blocks`) of the
    ``"hinf"`` and ``"h2"`` channels, None for a channel not requested."""
    X, Y, Ah, Bh, Ch, Dh = v["X"], v["Y"], v["Ah"], v["Bh"], v["Ch"], v["Dh"]
    n = bs["A"].shape[0]
    z = np.zeros
    XY, AA, _, _, _ = closed_loop_terms(bs, X, Y, Ah, Bh, Ch, Dh, None, _block)
    out = [(XY, +1, ("x",))]
    if channels["hinf"] is not None:  # bounded-real lemma, blocks -I (w) and -g I (z), g = gamma^2
        _, _, BB, CC, DD = closed_loop_terms(bs, X, Y, Ah, Bh, Ch, Dh, channels["hinf"], _block)
        nz, nw = DD.shape[-2:]
        if dt > 0:
            out.append((_block([[XY, AA, BB, z((2 * n, nz))], [_tr(AA), XY, z((2 * n, nw)), _tr(CC)],
                              [_tr(BB), z((nw, 2 * n)), np.eye(nw), _tr(DD)],
                              [z((nz, 2 * n)), CC, DD, v["g"] * np.eye(nz)]]), +1, ("x", "x", nw, nz)))
        else:
            out.append((_block([[AA + _tr(AA), BB, _tr(CC)], [_tr(BB), -np.eye(nw), _tr(DD)],
                              [CC, DD, -v["g"] * np.eye(nz)]]), -1, ("x", nw, nz)))
    if channels["h2"] is not None:  # H2 with the auxiliary Q, nu^2 < trace(Q)
        _, _, BB, CC, DD = closed_loop_terms(bs, X, Y, Ah, Bh, Ch, Dh, channels["h2"], _block)
        nz, nw = DD.shape[-2:]
        Q = v["q"]
        if dt > 0:
            out.append((_block([[XY, AA, BB], [_tr(AA), XY, z((2 * n, nw))],
                                [_tr(BB), z((nw, 2 * n)), np.eye(nw)]]), +1,
                        ("x", "x", nw)))
            out.append((_block([[Q, CC, DD], [_tr(CC), XY, z((2 * n, nw))], [_tr(DD), z((nw, 2 * n)), np.eye(nw)]]), +1,
                        (nz, "x", nw)))
        else:
            out.append((_block([[AA + _tr(AA), BB], [_tr(BB), -np.eye(nw)]]), -1, ("x", nw)))
            out.append((_block([[XY, _tr(CC)], [CC, Q]]), +1, ("x", nz)))
            # DD = 0 holds by the parametrization of D_K (see _feedthrough)
    if channels["hinf"] is None and channels["h2"] is None:  # stability (Lyapunov) when no norm implies it
        out.append((_block([[XY, AA], [_tr(AA), XY]]), +1, ("x", "x")) if dt > 0 else (AA + _tr(AA), -1, ("x",)))
    if region_blocks:
        out += [(E, -1, ("x",) * L.shape[0]) for E, (L, _) in zip(region_lmis(region_blocks, XY, AA), region_blocks)]
    return out


def _tr(M):
    """The transpose of a matrix or of each matrix of a stack."""
    return np.swapaxes(M, -1, -2)


def _block(rows):
    """``np.block`` of matrices and stacks of matrices (the matrices broadcast to the stacks)."""
    lead = np.broadcast_shapes(*[np.shape(B)[:-2] for row in rows for B in row])
    return np.block([[np.broadcast_to(B, lead + np.shape(B)[-2:]) for B in row] for row in rows])


def _congruence(E, layout, Tc):
    """``T E T^T`` with ``T`` block diagonal: ``Tc`` on the ``"x"`` blocks of ``layout``, I elsewhere."""
    T = sla.block_diag(*[Tc if b == "x" else np.eye(b) for b in layout])
    return T @ E @ T.T


def _sdp(bs, dt, spec, region_blocks, settings, sc, *, level=None, margin=None, weights=None, rho=None,
         chordal=False):
    """One SDP of the mixed LMIs, in one of three forms.

    * the optimum (``level`` and ``margin`` None): minimize ``alpha g + beta trace Q``;
    * the most interior point (``level``): maximize the margin ``t`` with the objective
      at most ``level``;
    * the strict optimum (``margin``): minimize the objective with every LMI at least
      ``margin`` inside.

    The last two measure margins relative to the normalization ``weights`` and bound the
    normalized unknowns (``rho``), and are solved at the looser ``MARGIN_EPS``: their
    point need only be strictly feasible, every objective is verified afterwards.
    ``chordal``: Clarabel's chordal decomposition (ignored with an H2 channel).
    """
    t0 = time.perf_counter()
    n = bs["A"].shape[0]
    weights = weights or (np.eye(n), np.eye(n))
    Dh, dk_free = _feedthrough(bs, spec, dt, settings.rank_rtol)
    v = _variables(n, Dh, weights)
    channels = {k: None if spec[k] is None else channel_blocks(bs, *spec[k], settings.rank_rtol)
                for k in ("hinf", "h2")}
    if channels["h2"] is not None:
        nq = channels["h2"]["C1"].shape[0]
        v["q"] = cp.Variable((nq, nq), symmetric=True)
    normalized = level is not None or margin is not None
    t = cp.Variable() if level is not None else margin if margin is not None else 0.0
    # the margin relative to the normalization: the congruence diag(Lr^-1, Ls^-1) on each
    # [[Y, I], [I, X]]-sized block (as the engine's change of variables, see
    # lmi/_change_of_variables.py)
    Tc = sla.block_diag(*[np.linalg.solve(L, np.eye(n)) for L in weights]) if normalized else None
    lmis = _affine_lmis(bs, dt, channels, region_blocks, v, weights, Tc)
    cons = [E >> t * np.eye(E.shape[0]) if s > 0 else E << -t * np.eye(E.shape[0]) for E, s in lmis]
    # in the scaled units gamma_s = gf gamma, nu_s = gf nu / sqrt(alpha): the user's
    # alpha gamma^2 + beta nu^2 is (alpha g + beta alpha_s trace Q) / gf^2
    gf = sc.gamma_factor
    J = 0
    if spec["hinf"] is not None:
        J = J + spec["alpha"] * v["g"]
        if spec["hinf_max"] is not None:
            cons.append(v["g"] <= spec["hinf_max"] ** 2 * gf ** 2)
    else:
        cons.append(v["g"] == 0)
    if spec["h2"] is not None:
        J = J + spec["beta"] * sc.alpha * cp.trace(v["q"])
        if spec["h2_max"] is not None:
            cons.append(cp.trace(v["q"]) <= spec["h2_max"] ** 2 * gf ** 2 / sc.alpha)
    if spec["dk_max"]:
        cons.append(cp.sigma_max(np.diag(sc.du) @ v["Dh"] @ np.diag(1.0 / sc.dy)) <= spec["dk_max"])
    if normalized:   # a bounded feasible set: a maximizer of the margin, a minimizer at finite unknowns
        ctrl = cp.hstack([cp.vec(v[k], order="F") for k in ("At", "Bt", "Ct")]
                         + ([cp.vec(v["Dh"], order="F")] if dk_free else []))
        cons += [cp.trace(v["Xt"]) + cp.trace(v["Yt"]) <= rho, cp.norm(ctrl, 2) <= 10.0 * rho]
    if level is not None:
        if not isinstance(J, int):
            cons.append(J <= level)
        prob = cp.Problem(cp.Maximize(t), cons + [t <= 1.0])
    else:
        prob = cp.Problem(cp.Minimize(J) if not isinstance(J, int) else cp.Minimize(0), cons)
    info = solve(prob, settings.replace(lmi_eps=MARGIN_EPS) if normalized else settings,
                 build_time=time.perf_counter() - t0, chordal=chordal and spec["h2"] is None)
    if v["Xt"].value is None:
        return None, info
    val = lambda e: np.asarray(e.value, float)  # noqa: E731
    sym = lambda E: 0.5 * (E + E.T)  # noqa: E731
    out = dict(X=sym(val(v["X"])), Y=sym(val(v["Y"])), Ahat=val(v["Ah"]), Bhat=val(v["Bh"]), Chat=val(v["Ch"]),
               Dhat=val(v["Dh"]), g=float(v["g"].value), t=float(t.value) if level is not None else float(t),
               J=float(J.value) if not isinstance(J, int) else 0.0,
               trQ=float(np.trace(val(v["q"]))) if v["q"] is not None else 0.0)
    return out, info


# ------------------------------------------------------------------------------------ the pipeline
def _controller(P, bs, sc, vals, settings):
    """Reconstruction (SGC97 eq. (29) inverted), back to the plant's units, D22 loop shift."""
    import control

    Ak, Bk, Ck, Dk, cond = reconstruct(bs, vals["X"], vals["Y"], vals["Ahat"], vals["Bhat"], vals["Chat"],
                                       vals["Dhat"])
    Ak, Bk, Ck, Dk = sc.controller_back(Ak, Bk, Ck, Dk)
    Ak, Bk, Ck, Dk = loop_shift(P.D22, Ak, Bk, Ck, Dk, settings.rank_rtol)
    return control.ss(Ak, Bk, Ck, Dk, P.dt), cond


def _subplant(P, zi, wi):
    b = P.blocks
    return P.replace(B1=b["B1"][:, wi], C1=b["C1"][zi], D11=b["D11"][np.ix_(zi, wi)], D12=b["D12"][zi],
                     D21=b["D21"][:, wi], w_names=None, z_names=None)


def _verify(P, K, spec, region, bounds, settings, margins, notes):
    """Every objective checked independently of the LMIs: hinfnorm, h2norm, eigenvalues."""
    from ..analysis import h2norm

    objectives = {}
    zi, wi = spec["hinf"] if spec["hinf"] is not None else (np.arange(P.nz), np.arange(P.nw))
    _, ver, _ = verify_controller(_subplant(P, zi, wi), K, bounds.get("hinf", np.inf), settings,
                                  lmi_margins=margins, notes=tuple(notes))
    CL = P.lft(K)
    if spec["hinf"] is not None:
        objectives["hinf"] = dict(bound_opt=bounds["hinf_opt"], bound=bounds["hinf"], value=ver.hinf_norm,
                                  ok=ver.passed)
    if spec["h2"] is not None:
        zi, wi = spec["h2"]
        nu = h2norm(_subplant(P, zi, wi).lft(K)) if ver.stable else np.inf
        objectives["h2"] = dict(bound_opt=bounds["h2_opt"], bound=bounds["h2"], value=float(nu),
                                ok=bool(np.isfinite(nu) and nu <= bounds["h2"] * (1.0 + settings.verify_rtol)))
    if region is not None:
        w = region.worst(np.linalg.eigvals(np.asarray(CL.A, float)))
        objectives["region"] = dict(name=region.name, worst_pole=w["pole"], value=w["value"], ok=w["inside"])
    return CL, ver, objectives


def mixed_syn(P, nmeas=None, ncon=None, *, hinf=None, h2=None, objective=(1.0, 1.0), hinf_max=None, h2_max=None,
              region=None, dk_max=None, settings=None):
    r"""Multi-objective output-feedback synthesis: H-infinity, H2 and pole region, one LMI.

    Minimizes ``alpha gamma^2 + beta nu^2`` over controllers of the plant's order, where
    ``gamma`` bounds the H-infinity norm of the ``hinf`` channel and ``nu`` the H2 norm
    of the ``h2`` channel, subject to ``gamma <= hinf_max``, ``nu <= h2_max``, all
    closed-loop poles in ``region`` and ``||D_K||_2 <= dk_max``, with one Lyapunov pair
    for all constraints (SGC97).

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or (A, B, C, D) tuple
        Continuous or discrete time.
    nmeas, ncon : int, optional
        Needed when P is not a GeneralizedPlant (python-control's convention).
    hinf, h2 : (z_rows, w_cols) or None
        The channels: index lists (or the plant's channel names) of z and w; ``None``
        inside the pair means all. With neither and no region, ``hinf=(None, None)``.
    objective : (alpha, beta)
        Weights of ``gamma^2`` and ``nu^2``; a zero weight turns a channel into a pure
        constraint (then its ``*_max`` is required).
    hinf_max, h2_max : float, optional
        Upper bounds on ``gamma`` and ``nu``.
    region : lmihinf.regions.Region or (L, M), optional
        Closed-loop pole region (a z-plane set for a discrete plant).
    dk_max : float, optional
        Bound on the spectral norm of the controller's feedthrough (of the design for
        ``D22 = 0``); ``0`` forces a strictly proper controller.
    settings : Settings, optional

    Returns
    -------
    MixedResult

    Raises
    ------
    DimensionError
        Bad arguments (named).
    InfeasibleError
        The constraints admit no controller (the message names the region and the
        bounds), or the H2 norm cannot be finite.
    SolverError, VerificationError

    Notes
    -----
    The H-infinity objective alone (no H2 channel, no region, no ``dk_max``) is solved by
    the single-objective engine, :func:`lmihinf.lmi.synthesize`, on that channel.
    With one objective the LMI is exact (no conservatism: its optimum is the optimal
    H-infinity level, resp. the optimal H2 cost); with several, or with a region, the
    common Lyapunov pair makes it an upper bound (SGC97 Sec. IV). The H2 LMI is that of
    continuous time when ``P.dt == 0`` (needs ``DD = 0``, imposed), else the discrete one.

    References
    ----------
    Scherer, Gahinet, Chilali 1997, doi:10.1109/9.599969; Chilali, Gahinet 1996,
    doi:10.1109/9.486637.
    """
    from ..synthesis import as_plant

    t_start = time.perf_counter()
    P = as_plant(P, nmeas, ncon)
    settings = DEFAULT_SETTINGS if settings is None else settings
    spec = _check(P, hinf, h2, objective, hinf_max, h2_max, region, dk_max, settings)
    if spec["h2"] is None and spec["dk_max"] is None and (spec["region"] is None
                                                          or _is_stability_region(spec["region"], P.dt)):
        return _hinf_by_engine(P, spec, settings, t_start)
    if spec["h2"] is not None and P.dt == 0:
        _h2_feedthrough(P, *spec["h2"], settings.rank_rtol)
    reg = spec["region"]
    stats = dict(method="lmi_mixed", solves=[])
    notes, start = [], None
    if spec["hinf"] is not None and spec["h2"] is None:
        start = _engine_start(P, spec, settings, stats)
        # the Riccati start first (no SDP); when its strict SDP fails, the engine's SDP
        # certificates (the modal design plant of lmihinf.study.damping: X_inf nearly
        # singular in the flexible modes' directions, both SDPs from the Riccati start
        # ended 'solver_error', from the engine's certificates the design succeeded); the
        # switch is the normal path, not a recovery: in stats["start_fallback"] only
        while start is not None:
            stats["start"] = start[3]
            done, why = _strict_design(P, spec, *start[:3], settings, stats, t_start)
            if done is not None:
                return done
            if start[3] != "riccati":
                notes.append(why)
                break
            stats["start_fallback"] = why
            start = _engine_start(P, spec, settings, stats, False)
    # the optimum (an infimum); from the initial scaling, when its solve gives no point and
    # no infeasibility certificate, once more with the states balanced by A alone: the
    # balancing is not unique, and Clarabel ended 'solver_error' in one and 'optimal' in
    # the other on exact rescalings of SGC97 Ex. 7 (tests/test_mixed.py)
    for io in (True, False) if start is None else (None,):
        sc, weights = start[:2] if start is not None else (initial_scaling(P.blocks, P.dt, io=io), None)
        bs = sc.apply(P.blocks)
        blocks = reg.scaled(sc.alpha).blocks if reg is not None else ()
        vals, info = _sdp(bs, P.dt, spec, blocks, settings, sc, weights=weights)
        stats["solves"].append(dict(phase="optimum", status=info.status, iterations=info.iterations,
                                    build=info.build_time, solve=info.solve_time))
        if vals is not None or info.infeasible:
            break
    if vals is None or info.infeasible:
        what = [f"region {reg.name}" if reg is not None else None,
                f"hinf_max={hinf_max:g}" if hinf_max is not None else None,
                f"h2_max={h2_max:g}" if h2_max is not None else None,
                f"dk_max={dk_max:g}" if dk_max is not None else None]
        what = ", ".join(w for w in what if w) or "no extra constraint"
        if info.infeasible:
            raise InfeasibleError(f"mixed synthesis is infeasible with {what} (SDP status {info.status!r})")
        proof = _infeasibility_proof(P, spec, settings)
        if proof is not None:
            raise InfeasibleError(f"mixed synthesis is infeasible with {what}: {proof} (the SDP ended "
                                  f"{info.status!r} without a certificate)")
        raise SolverError(f"the mixed-synthesis SDP with {what} returned no solution (status {info.status!r}; "
                          "the constraints may be infeasible)", status=info.status)
    # Re-scaled passes (the engine's certificate_scaling: diagonal state scaling from the
    # certificates' diagonals, exogenous scaling bringing the level near 1; the mixed
    # problem is invariant under both). The optimum is degenerate (I - X Y singular) and
    # the solver gets closer in unit-size variables. From the initial scaling they are
    # always run (on the paper plant of benchmarks/mixed.py its first solve ended
    # 'optimal' at a level far above the optimum); from the engine's certificates only
    # when the solve did not end 'optimal' (Settings.lmi_rescale_passes).
    for _ in range(settings.lmi_rescale_passes if start is None or not info.ok else 0):
        g_s = max(vals["g"], vals["trQ"] * sc.alpha, 1e-300)
        sc2 = sc.then(certificate_scaling(vals["Y"], vals["X"], np.sqrt(g_s), P.nu, P.ny))
        bs2 = sc2.apply(P.blocks)
        again, info2 = _sdp(bs2, P.dt, spec, reg.scaled(sc2.alpha).blocks if reg is not None else (), settings, sc2)
        stats["solves"].append(dict(phase="optimum_rescaled", status=info2.status, iterations=info2.iterations,
                                    build=info2.build_time, solve=info2.solve_time))
        if again is None:
            break
        vals, info, sc, bs = again, info2, sc2, bs2
    notes += [] if info.ok else [f"the optimum is an estimate: the SDP ended {info.status!r}"]
    blocks = reg.scaled(sc.alpha).blocks if reg is not None else ()
    return _design(P, spec, sc, bs, blocks, vals, settings, stats, notes, t_start)


def _infeasibility_proof(P, spec, settings):
    """Why no controller can meet the constraints, when the optimum SDP ended without a
    point or a certificate (Clarabel's 'solver_error' on infeasible mixed problems whose
    H-infinity-only or region-only versions it certifies; review of 2026-12-18), or None.

    Two reasons: a mode of A that no controller moves (uncontrollable from u or
    unobservable from y: a PBH rank test at the data's precision) outside the region (a
    proof); an ``hinf_max`` below a certified lower bound on the channel's own optimum
    (the LMI method's ``gamma_lower``, a dual point checked feasible: a proof) or below
    its optimum ``gamma_opt`` (the test the H-infinity-only design applies).
    """
    reg = spec["region"]
    A, B2, C2 = P.blocks["A"], P.blocks["B2"], P.blocks["C2"]
    n = A.shape[0]
    if reg is not None and n:
        lam = np.linalg.eigvals(A)
        scale = max(np.linalg.norm(A, 2), np.linalg.norm(B2, 2), np.linalg.norm(C2, 2), 1e-300)
        tol = settings.rank_rtol * scale
        for mu in lam[reg.value(lam) >= 0]:
            for M, what in ((np.hstack([A - mu * np.eye(n), B2]), "uncontrollable from u"),
                            (np.vstack([A - mu * np.eye(n), C2]), "unobservable from y")):
                if np.linalg.svd(M, compute_uv=False)[-1] <= tol:
                    return (f"the mode at {complex(mu):.6g} is {what} (a fixed mode) and lies outside "
                            f"region {reg.name}")
    cap = spec["hinf_max"]
    if cap is not None and spec["hinf"] is not None:
        from ._synthesize import synthesize

        try:
            res = synthesize(_subplant(P, *spec["hinf"]), settings=settings)
        except LmihinfError:   # no proof from a failed design: the SolverError stands
            return None
        low = res.gamma_lower if res.gamma_lower is not None and np.isfinite(res.gamma_lower) else 0.0
        if cap < low:
            return (f"hinf_max={cap:g} is below the H-infinity channel's certified lower bound "
                    f"{low:.10g} (a dual point of its elimination SDP)")
        if cap < res.gamma_opt * (1.0 - 1e-6):   # the H-infinity-only design's own test, with room
            return (f"hinf_max={cap:g} is below the H-infinity channel's optimum {res.gamma_opt:.10g} "
                    "(the H-infinity-only design's test)")
    return None


def _engine_start(P, spec, settings, stats, riccati_start=True):
    """``(scaling, weights, gamma_opt, source)`` for the SDPs from the unconstrained
    H-infinity optimum; ``source`` is ``"riccati"`` or ``"engine"``.

    Certificates ``R, S`` of the H-infinity channel at its optimum without the region
    (Gahinet-Apkarian form, the user's units): on a continuous regular plant from the
    Riccati method's gamma-iteration (:func:`_riccati_certificates`, no SDP), else from
    the engine's gamma-optimal stage (:func:`lmihinf.lmi._gamma_opt.gamma_optimal`).
    :func:`certificate_scaling` of them balances the states and brings the level near 1,
    and their square-root factors normalize the unknowns (``Y`` is like ``g R``, ``X``
    like ``S / g`` in the ``-I, -g I`` form, ``g = gamma^2``). ``gamma_opt`` is that
    optimum (user's units): no controller meeting the region does better. The solves
    are recorded in ``stats``. None when neither gives certificates (the optimum SDP then
    starts from the initial scaling).
    """
    from ._gamma_opt import gamma_optimal
    from ._prepare import prepare

    prep = prepare(_subplant(P, *spec["hinf"]), settings)
    got = _riccati_certificates(prep, settings, stats) if riccati_start and P.dt == 0 and prep.regular else None
    if got is not None:
        gamma_opt, R, S = got
        base = prep.scaling
        Rw, Sw = base.certificate_to(R, "R"), base.certificate_to(S, "S")
    else:
        gopt = gamma_optimal(prep, settings, stats)
        if gopt is None:
            return None
        gamma_opt, base, Rw, Sw = gopt.gamma_opt, gopt.scaling, gopt.Rw, gopt.Sw
    gamma = gamma_opt * base.gamma_factor
    more = certificate_scaling(Rw, Sw, gamma, P.nu, P.ny)
    gamma *= more.gamma_factor
    R, S = more.certificate_to(Rw, "R"), more.certificate_to(Sw, "S")
    return base.then(more), _weights(S / gamma, R * gamma), float(gamma_opt), "riccati" if got else "engine"


def _riccati_certificates(prep, settings, stats):
    """``(gamma_opt, R, S)`` from the Riccati method, or None.

    At the gamma-iteration's best level the elimination LMI's certificates are
    ``R = gamma X_inf^{-1}``, ``S = gamma Y_inf^{-1}`` (the correspondence of the two
    characterizations at the same level; checked against the elimination SDP's R, S in
    tests/test_mixed.py). None when the method refuses the plant, or when ``X_inf`` or
    ``Y_inf`` is singular to ``Settings.rank_rtol`` (states that do not reach z, or that
    w does not reach: no finite R or S; floored inverses normalized the SDPs so badly that
    Clarabel failed on a random plant of 4 states). Measured: the gamma-iteration costs a
    fraction of the elimination SDP it replaces (benchmarks/results/mixed.json, solves).
    """
    from ._gamma_opt import riccati_call

    t0 = time.perf_counter()
    got = riccati_call("optimum_certificates", prep, settings, stats, "gamma_opt")
    if got is None:
        return None
    gamma, Xi, Yi = got
    eigs = [np.linalg.eigh(0.5 * (M + M.T)) for M in (Xi, Yi)]
    regular = all(w[0] > settings.rank_rtol * w[-1] for w, _ in eigs)
    stats["solves"].append(dict(phase="gamma_opt", source="riccati_method", gamma=gamma,
                                status="converged" if regular else "singular_certificates",
                                solve=time.perf_counter() - t0))
    if not regular:
        return None
    R, S = ((V * (gamma / w)[None, :]) @ V.T for w, V in eigs)
    return gamma, R, S


def _strict_design(P, spec, sc, weights, gamma_opt, settings, stats, t_start):
    """The controller from one SDP: the strict optimum, reconstructed and verified.

    The strict optimum (:func:`_sdp` with ``margin=STRICT_MARGIN``) is a point at a
    known distance inside every LMI, so no most-interior-point solve follows. Used from
    the unconstrained optimum's normalization (:func:`_engine_start`); ``bound_opt`` is
    then that optimum. Returns ``(result, None)``, or ``(None, why)`` when the SDP has no
    usable point or the controller fails verification: the caller then takes the optimum
    and most-interior-point path (:func:`_design`), which also names an infeasible
    problem, and notes ``why``.
    """
    reg = spec["region"]
    bs = sc.apply(P.blocks)
    blocks = reg.scaled(sc.alpha).blocks if reg is not None else ()
    vals, info = _sdp(bs, P.dt, spec, blocks, settings, sc, margin=STRICT_MARGIN, weights=weights,
                      rho=_RHO * P.nx)
    stats["solves"].append(dict(phase="strict", status=info.status, iterations=info.iterations,
                                build=info.build_time, solve=info.solve_time, margin=STRICT_MARGIN))
    if vals is None or info.status not in ("optimal", "optimal_inaccurate"):
        return None, f"the strict SDP ended {info.status!r}" + (" without a point" if vals is None else "")
    bounds = dict(hinf_opt=gamma_opt, hinf=np.sqrt(vals["g"]) / sc.gamma_factor)
    K, CL, ver, objectives, ok = _verified(P, bs, sc, vals, spec, bounds, settings, stats, [])
    if not ok:
        return None, f"the strict SDP's controller failed verification: {objectives}"
    return _result(P, K, CL, ver, objectives, sc, vals, stats, [], t_start), None


def _is_stability_region(region, dt):
    """Whether ``region`` is the stability region itself (``HalfPlane(0)`` in continuous,
    the unit disk in discrete time): the H-infinity objective already implies it."""
    if len(region.blocks) != 1:
        return False
    L, M = (np.asarray(X, float) for X in region.blocks[0])
    if dt > 0:
        return L.shape == (2, 2) and np.array_equal(L, -np.eye(2)) and np.array_equal(M, [[0.0, 1.0], [0.0, 0.0]])
    return L.shape == (1, 1) and L[0, 0] == 0.0 and M[0, 0] > 0


def _hinf_by_engine(P, spec, settings, t_start):
    """The H-infinity objective alone (no region, or the stability region):
    :func:`lmihinf.lmi.synthesize` on the channel.

    With one objective and no region nothing couples the channels' certificates, and the
    single-objective engine (elimination SDP, Riccati-boundary polish, explicit controller)
    is the exact and the cheaper formulation; the change of variables here left its optimum
    1e-5 .. 2e-2 above the Riccati optimum on sb10fd, sb10dd and sp211
    (``tests/test_mixed.py``). ``hinf_max`` caps the design level.
    """
    from ._synthesize import synthesize

    zi, wi = spec["hinf"]
    Ps = _subplant(P, zi, wi)
    res = synthesize(Ps, settings=settings)
    cap = spec["hinf_max"]
    if cap is not None:
        if not res.gamma_opt < cap:
            raise InfeasibleError(f"mixed synthesis is infeasible with hinf_max={cap:g}: the channel's "
                                  f"H-infinity optimum is {res.gamma_opt:.10g}")
        if res.gamma_design > cap:
            res = synthesize(Ps, gamma=cap, settings=settings)
    objectives = dict(hinf=dict(bound_opt=float(res.gamma_opt), bound=float(res.gamma_design),
                                value=float(res.gamma), ok=bool(res.verification.passed)))
    CL = P.lft(res.K)
    region = spec["region"]
    if region is not None:   # the stability region: reported like any (the verification implies it)
        w = region.worst(np.linalg.eigvals(np.asarray(CL.A, float)))
        objectives["region"] = dict(name=region.name, worst_pole=w["pole"], value=w["value"], ok=w["inside"])
    stats = dict(res.stats, method="lmi_mixed", engine="lmi.synthesize (one H-infinity objective, no region)",
                 total=time.perf_counter() - t_start)
    return MixedResult(K=res.K, closed_loop=CL, objectives=objectives, verification=res.verification,
                       certificate=dict(res.certificate), stats=stats, plant=P)


def _weights(X, Y):
    """Square-root factors ``(Lr, Ls)`` of ``(Y, X)``, eigenvalues floored: they normalize the SDPs' unknowns."""
    out = []
    for M in (Y, X):
        w, V = np.linalg.eigh(0.5 * (M + M.T))
        w = np.maximum(w, 1e-6 * max(w.max(), 1e-300))
        out.append(V * np.sqrt(w)[None, :])
    return tuple(out)


def _design(P, spec, sc, bs, blocks, opt, settings, stats, notes, t_start):
    """Back off from the optimum, take the most interior point, reconstruct, verify."""
    gf = sc.gamma_factor
    J_opt = max(opt["J"], 0.0)
    bounds_opt = dict(hinf_opt=np.sqrt(max(opt["g"], 0.0)) / gf,
                      h2_opt=np.sqrt(max(opt["trQ"], 0.0) * sc.alpha) / gf)
    n = P.nx
    weights = _weights(opt["X"], opt["Y"])
    last = None
    for f in _BACKOFF_ESCALATION:
        level = (1.0 + f * settings.lmi_backoff) * J_opt if J_opt > 0 else f * settings.lmi_backoff
        # an interior point only (the controller is verified): Clarabel's chordal
        # decomposition, 2-3x faster here, costs digits only of an optimum (2e-6 on the
        # H-infinity optimum of SGC97 Ex. 7, 2-3 digits on its H2 channel)
        vals, info = _sdp(bs, P.dt, spec, blocks, settings, sc, level=level, weights=weights, rho=_RHO * n,
                          chordal=True)
        stats["solves"].append(dict(phase="margin", status=info.status, iterations=info.iterations,
                                    build=info.build_time, solve=info.solve_time, level=level))
        if vals is None or info.status not in ("optimal", "optimal_inaccurate") or not vals["t"] > 0:
            notes.append(f"margin SDP at backoff {f * settings.lmi_backoff:.3g}: {info.status}"
                         + (f", margin t = {vals['t']:.2e}" if vals is not None else ""))
            why = (f"found no interior point (status {info.status!r}, margin t = {vals['t']:.2e} <= 0)"
                   if vals is not None and info.status in ("optimal", "optimal_inaccurate") else
                   f"ended {info.status!r}")
            last = SolverError(f"the mixed-synthesis margin SDP {why}", status=info.status)
            continue
        bounds = dict(bounds_opt, hinf=np.sqrt(vals["g"]) / gf if spec["hinf"] is not None else np.inf,
                      h2=np.sqrt(vals["trQ"] * sc.alpha) / gf)
        K, CL, ver, objectives, ok = _verified(P, bs, sc, vals, spec, bounds, settings, stats, notes)
        if ok:
            return _result(P, K, CL, ver, objectives, sc, vals, stats, notes, t_start)
        last = VerificationError(f"the mixed controller failed verification: {objectives}", ver)
        notes.append(f"verification failed at backoff {f * settings.lmi_backoff:.3g}")
    raise last


def _verified(P, bs, sc, vals, spec, bounds, settings, stats, notes):
    """The controller of an SDP point, reconstructed and verified independently:
    ``(K, CL, ver, objectives, ok)``; the verification's time added to ``stats``."""
    K, cond = _controller(P, bs, sc, vals, settings)
    margins = dict(t=vals["t"], cond_I_minus_XY=cond, min_eig_XY=min_eig(
        np.block([[vals["Y"], np.eye(P.nx)], [np.eye(P.nx), vals["X"]]])))
    t0 = time.perf_counter()
    CL, ver, objectives = _verify(P, K, spec, spec["region"], bounds, settings, margins, notes)
    stats["verify"] = stats.get("verify", 0.0) + time.perf_counter() - t0
    return K, CL, ver, objectives, bool(ver.stable and all(o["ok"] for o in objectives.values()))


def _result(P, K, CL, ver, objectives, sc, vals, stats, notes, t_start):
    T = sc.T
    Ti = np.linalg.inv(T)
    # X_cl = cw^2 T^-T Xs T^-1 (congruence of the -I-weighted forms, see the module docs;
    # the frequency scaling cancels)
    c = sc.cw ** 2
    certificate = dict(X=c * Ti.T @ vals["X"] @ Ti, Y=T @ vals["Y"] @ T.T / c)
    stats.update(build=sum(s.get("build") or 0.0 for s in stats["solves"]),
                 solve=sum(s.get("solve") or 0.0 for s in stats["solves"]),
                 iterations=sum(s.get("iterations") or 0 for s in stats["solves"]), status="optimal",
                 total=time.perf_counter() - t_start, notes=list(notes))
    if notes:
        warnings.warn("mixed synthesis recovered: " + "; ".join(notes), NumericalWarning, stacklevel=3)
    return MixedResult(K=K, closed_loop=CL, objectives=objectives, verification=ver, certificate=certificate,
                       stats=stats, plant=P)
