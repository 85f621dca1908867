"""Python side of the compiled simulator: availability, argument packing, the JIT call.

This module does not import numba; :func:`load` imports :mod:`lmihinf.sim._compiled`
(which does) on demand, after pointing numba's cache to the user cache directory
(:mod:`lmihinf.sim._jit_cache`), so ``simulate`` works without numba.

When the compiled path applies (``simulate(method="auto")`` picks it, ``"compiled"``
requires it):

* numba is importable;
* the robot exposes its chain data (``robot.dynamics_data()``, as
  :class:`lmihinf.models.SerialChain` does);
* the reference is a :class:`SinusoidalReference` or :func:`paper_reference` itself (taken
  as :data:`PAPER_REFERENCE`, equal to round-off) -- an arbitrary callable cannot be
  evaluated inside compiled code without losing either speed or exactness, so it is not
  approximated: "auto" falls back to LSODA;
* the Jacobian option is None or "fd" (the compiled path differentiates its own compiled
  dynamics).
"""

from __future__ import annotations

import importlib
import time

import numpy as np

from . import _jit_cache
from ._scenario import PAPER_REFERENCE, SinusoidalReference, paper_reference

__all__ = ["load", "unsupported_reason", "pack", "run", "compile_kernels"]


def load():
    """The :mod:`lmihinf.sim._compiled` module, or None when numba is not importable."""
    if "lmihinf.sim._compiled" not in __import__("sys").modules:
        _jit_cache.configure()
    try:
        return importlib.import_module("lmihinf.sim._compiled")
    except ImportError:
        return None


def _sinusoids(reference):
    if reference is paper_reference:
        return PAPER_REFERENCE
    return reference if isinstance(reference, SinusoidalReference) else None


def unsupported_reason(robot, reference, jacobian, n_joints):
    """Why the compiled path cannot run this simulation (a sentence), or None if it can."""
    if not callable(getattr(robot, "dynamics_data", None)):
        return f"robot {type(robot).__name__} does not expose dynamics_data() (chain arrays)"
    ref = _sinusoids(reference)
    if ref is None:
        return ("reference is an arbitrary callable; only SinusoidalReference (or paper_reference) is "
                "represented exactly in compiled code")
    if len(ref.offset) != n_joints:
        return f"reference has {len(ref.offset)} joints, the robot {n_joints}"
    if jacobian not in (None, "fd"):
        return f"jacobian={jacobian!r}: the compiled path uses forward differences of its own dynamics ('fd')"
    if load() is None:
        return "numba is not importable (it is a dependency of lmihinf: pip install numba)"
    return None


def _chain(data):
    """The chain's arrays as the kernels read them: ``Cm``'s lower triangle compressed by monomial.

    Entries ``(q, j, v)``: ``M[low_i[q], low_j[q]] += v basis_j``, in ``m_ptr[j]:m_ptr[j +
    1]``. The Coriolis term needs no ``Cd``: the kernel differentiates the monomials
    themselves (see :func:`lmihinf.sim._compiled._chain_accel`).
    """
    nd = int(data["ndof"])
    flat, col, val = data["m_flat"], data["m_col"], data["m_val"]
    i, j = np.divmod(flat, nd)
    lower = i >= j
    pairs, q = np.unique(flat[lower], return_inverse=True)
    low_i, low_j = np.divmod(pairs, nd)
    col, val = col[lower], val[lower]
    order = np.lexsort((q, col))
    n_basis = data["picks"].shape[1]
    ptr = np.searchsorted(col[order], np.arange(n_basis + 1))
    return dict(lang=data["lang"], qgen=data["qgen"], picks=data["picks"], m_ptr=ptr, m_row=q[order],
                m_val=val[order], low_i=low_i, low_j=low_j, Kq=data["Kq"], Kt=data["Kt"], Fc=data["Fc"],
                Dq=data["Dq"], eps=float(data["eps"]), n_joints=int(data["n_joints"]), ndof=nd)


def pack(chain, reference, ctrl, slots):
    """The kernels' packed arguments ``(fp, ip)`` of a chain, reference and controller.

    Parameters
    ----------
    chain : dict
        :func:`_chain` of the robot's ``dynamics_data()``.
    reference : tuple
        :meth:`SinusoidalReference.arrays`.
    ctrl : tuple of ndarray
        ``(Ak, Bk, Ck, Dk)``.
    slots : sequence of str
        The header's slot names in order (:data:`lmihinf.sim._compiled.HEADER_SLOTS`).

    Returns
    -------
    fp : (nf,) float ndarray
    ip : (ni,) int64 ndarray
        The header (sizes and offsets, one per slot), then the integer parts.
    """
    nd, nj = chain["ndof"], chain["n_joints"]
    off, joint, amp, omega, phase = reference
    Ak = ctrl[0]
    na, nq = chain["lang"].shape[0], chain["qgen"].size
    deg, nb = chain["picks"].shape
    n_low, ng = chain["low_i"].size, 2 * na + nq + 1
    head = dict(ND=nd, NJ=nj, NA=na, NQ=nq, NB=nb, DEG=deg, NLOW=n_low, NREF=amp.size, NK=Ak.shape[0])

    def lay_out(parts, start):
        """Offsets of the named parts placed one after the other from ``start``; the end."""
        for name, size in parts:
            head[name] = start
            start += size
        return start

    ints = [("I_QGEN", chain["qgen"]), ("I_PICKS", chain["picks"]), ("I_MPTR", chain["m_ptr"]),
            ("I_MROW", chain["m_row"]), ("I_LOWI", chain["low_i"]), ("I_LOWJ", chain["low_j"]), ("I_RJ", joint)]
    floats = [("F_LANG", chain["lang"]), ("F_MVAL", chain["m_val"]), ("F_KQ", chain["Kq"]), ("F_KT", chain["Kt"]),
              ("F_FC", chain["Fc"]), ("F_DQ", chain["Dq"]), ("F_EPS", chain["eps"]), ("F_ROFF", off),
              ("F_RAMP", amp), ("F_ROM", omega), ("F_RPH", phase)] + list(zip(("F_AK", "F_BK", "F_CK", "F_DK"), ctrl))
    scratch = [("W_G", ng), ("W_GD", ng), ("W_BAS", nb), ("W_BASD", nb), ("W_MD", 2 * n_low), ("W_WQ", n_low),
               ("W_SQ", nb), ("W_GG", ng), ("W_L", nd * nd), ("W_TAU", nj), ("W_TAU0", nj), ("W_TAUH", nj),
               ("W_NOISE", nj), ("W_E", nj), ("W_DE", nj), ("W_THD", nj)]
    lay_out([(name, np.size(v)) for name, v in ints], len(slots))
    lay_out([(name, np.size(v)) for name, v in floats], 0)
    head["W_SIZE"] = lay_out(scratch, 0)
    ip = np.concatenate([np.array([head[name] for name in slots], np.int64)]
                        + [np.ravel(v).astype(np.int64) for _, v in ints])
    fp = np.concatenate([np.ravel(v).astype(float) for _, v in floats])
    return fp, ip


# compiled calls per simulation at most: the progress display's resolution (one call
# costs ~1 us of overhead; the 100 s default job is 1000 segments)
_CHUNKS = 100


def run(robot, reference, *, z0, xk0, ctrl, continuous, bounds, seg_noise, seg_ctrl_sample, seg_out_end,
        t_grid, friction, rtol, atol_z, max_state, max_step, h0, jac_age, on_chunk=None,
        chunks=_CHUNKS):
    """Integrate all segments by compiled calls, ``chunks`` of them at most.

    The horizon is cut at segment ends into at most ``chunks`` runs of the compiled
    integrator, which carries its state, step size and discrete-controller state from
    one to the next (the result does not depend on the cut: each segment starts afresh),
    so that ``on_chunk(t)`` can report progress in between.

    Returns
    -------
    X_out, tau_out : ndarray
        Robot states and torques on the output grid (rows beyond ``n_written`` unset).
    info : dict
        ``status`` ("ok", "diverged", "step_underflow"), ``t_end``, ``h_next``,
        ``n_written``, the counts (``nfev, njev, nlu, steps, rejected``) and
        ``compile_time``: the wall time of the JIT compilation, or of loading the
        compiled code from numba's disk cache (a zero-length run of the same kernel).
    """
    comp = load()
    if comp is None:
        raise ImportError("numba is not importable")
    chain = _chain(robot.dynamics_data())
    ndof, nj = chain["ndof"], chain["n_joints"]
    f = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
    fp, ip = pack(chain, _sinusoids(reference).arrays(), tuple(f(M) for M in ctrl), comp.HEADER_SLOTS)
    args = dict(friction=bool(friction), fp=fp, ip=ip, continuous=bool(continuous), coef=comp.ROS34PW2,
                rtol=float(rtol), atol_z=f(atol_z), max_state=float(max_state), max_step=float(max_step),
                h0=float(h0), jac_age=int(jac_age))
    z0 = f(z0)
    X_out = np.zeros((t_grid.size, 2 * ndof))
    tau_out = np.zeros((t_grid.size, nj))
    compile_time = _first_call(comp, z0, f(xk0), f(bounds[:1]), f(t_grid[:1]), ndof, nj, args)
    counts = np.zeros(6, np.int64)
    z, xk, tau_held = z0.copy(), f(xk0).copy(), np.zeros(nj)
    bounds, seg_noise, t_grid = f(bounds), f(seg_noise), f(t_grid)
    seg_ctrl_sample = np.ascontiguousarray(seg_ctrl_sample, np.bool_)
    seg_out_end = np.ascontiguousarray(seg_out_end, np.int64)
    n_seg = bounds.size - 1
    per = max(1, -(-n_seg // max(1, int(chunks))))
    status, t_end, h_next = comp.OK, float(bounds[0]), float(h0)
    for s0 in range(0, n_seg, per):
        s1 = min(n_seg, s0 + per)
        j0 = int(counts[5])
        status, t_end, h_next = comp.integrate(
            z, xk, tau_held, bounds[s0:s1 + 1], seg_noise[s0:s1], seg_ctrl_sample[s0:s1], seg_out_end[s0:s1] - j0,
            t_grid[j0:], X_out=X_out[j0:], tau_out=tau_out[j0:], counts=counts, **dict(args, h0=h_next))
        if status != comp.OK:
            break
        if on_chunk is not None:
            on_chunk(float(t_end))
    names = {comp.OK: "ok", comp.DIVERGED: "diverged", comp.STEP_UNDERFLOW: "step_underflow"}
    info = dict(status=names[int(status)], t_end=float(t_end), h_next=float(h_next), n_written=int(counts[5]),
                compile_time=compile_time)
    info.update({k: int(v) for k, v in zip(("nfev", "njev", "nlu", "steps", "rejected"), counts[:5])})
    return X_out, tau_out, info


def _first_call(comp, z0, xk0, bounds0, t0_grid, ndof, nj, args):
    """Seconds of the JIT compilation (or of the load from numba's disk cache).

    It happens on the first call with these argument types: a call on an empty horizon
    (no segment) triggers it without integrating anything.
    """
    t0 = time.perf_counter()
    with _jit_cache.compiling():
        comp.integrate(z0.copy(), xk0.copy(), np.zeros(nj), bounds0, np.zeros((0, nj)), np.zeros(0, np.bool_),
                       np.zeros(0, np.int64), t0_grid, X_out=np.zeros((1, 2 * ndof)), tau_out=np.zeros((1, nj)),
                       counts=np.zeros(6, np.int64), **args)
    return time.perf_counter() - t0


class _StandIn:
    """The smallest chain (one joint, one monomial): what the warm-up compiles with."""

    n_joints, n_modes = 1, 0

    @staticmethod
    def dynamics_data():
        one_int = np.zeros(1, np.int64)
        return dict(lang=np.zeros((0, 1)), qgen=np.zeros(0, np.int64), picks=np.zeros((1, 1), np.int64),
                    m_flat=one_int, m_col=one_int, m_val=np.ones(1), Kq=np.zeros((0, 0)), Kt=np.zeros(1),
                    Fc=np.zeros(1), Dq=np.zeros(0), eps=1e-3, n_joints=1, ndof=1)


def compile_kernels():
    """Compile (or load) the kernels; the seconds it took.

    Used by the warm-up process (:mod:`lmihinf.sim._warmup`): numba's signatures hold the
    arguments' types, not their sizes or values, and :func:`run` passes the same types for
    every chain, controller, reference, noise and output grid, so a one-joint stand-in
    chain (no model to derive or load) fills numba's disk cache for any simulation.
    """
    one = np.ones((1, 1))
    X, tau, info = run(_StandIn(), SinusoidalReference((0.0,)), z0=np.zeros(3), xk0=np.zeros(1),
                       ctrl=(one, one, one, one), continuous=True, bounds=np.array([0.0]), seg_noise=np.zeros((0, 1)),
                       seg_ctrl_sample=np.zeros(0, bool), seg_out_end=np.zeros(0, np.int64), t_grid=np.array([0.0]),
                       friction=True, rtol=1e-5, atol_z=np.full(3, 1e-7),
                       max_state=1e3, max_step=np.inf, h0=1e-3, jac_age=30)
    return info["compile_time"]
