r"""The generalized plant and the one place where the LFT sign convention is drawn.

The standard H-infinity configuration (Doyle, Glover, Khargonekar, Francis 1989; the
paper's Fig. 3 and eq. (5))::

              +-----------+
      w ----->|           |-----> z        exogenous input w (nw), regulated output z (nz)
              |     P     |
      u ----->|           |-----> y        control input u (nu), measured output y (ny)
          |   +-----------+   |
          |                   |
          |   +-----------+   |
          +---|     K     |<--+
              +-----------+

    dx/dt (or x[k+1]) = A  x + B1  w + B2  u
    z                 = C1 x + D11 w + D12 u
    y                 = C2 x + D21 w + D22 u

**Sign convention: u = +K y** (positive feedback, as in python-control's ``lft`` and
``hinfsyn``, MATLAB's ``lft`` and SLICOT). The closed loop ``Tzw`` is the lower linear
fractional transformation ``F_l(P, K)``. A controller designed by lmihinf is meant to be
connected exactly this way; for the paper's robot the measurement is ``y = theta_d -
theta - n`` (a tracking error), so ``u = K y`` is ordinary error feedback.

With a controller ``dxk = Ak xk + Bk y, u = Ck xk + Dk y`` the loop is well posed when
``[[I, -D22], [-Dk, I]]`` is invertible (equivalently ``I - D22 Dk``); :meth:`lft` checks
it with a scale-aware condition-number test.
"""

from __future__ import annotations

import numbers

import numpy as np

from ._errors import DimensionError
from ._norms import norm2

__all__ = ["GeneralizedPlant", "as_statespace_data", "normalize_dt"]

_BLOCKS = ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")


def normalize_dt(dt, name="dt"):
    """Map a python-control style ``dt`` to a float: 0.0 continuous, > 0 sampling time.

    ``None`` and ``0`` mean continuous time; ``True`` (python-control's "discrete, sampling
    time unspecified") is taken as 1.0.
    """
    if dt is None or dt is False:
        return 0.0
    if dt is True:
        return 1.0
    if not isinstance(dt, numbers.Real) or not np.isfinite(dt) or dt < 0:
        raise DimensionError(f"{name}: expected 0/None (continuous) or a sampling time > 0, found {dt!r}")
    return float(dt)


def _as_block(name, M):
    """Convert one block to a read-only, real, finite 2-D float array, naming it on error."""
    try:
        arr = np.asarray(M)
    except Exception as exc:  # pragma: no cover - numpy accepts nearly anything
        raise DimensionError(f"{name}: cannot be converted to an array ({exc})") from exc
    if arr.dtype == object:
        raise DimensionError(f"{name}: expected a numeric 2-D array, found an object array")
    if np.iscomplexobj(arr):
        if np.any(arr.imag != 0):
            raise DimensionError(f"{name}: expected a real matrix, found complex entries")
        arr = arr.real
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise DimensionError(f"{name}: expected a 2-D array, found {arr.ndim}-D array of shape {arr.shape}")
    try:
        arr = np.array(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DimensionError(f"{name}: expected a numeric 2-D array ({exc})") from exc
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise DimensionError(f"{name}: entries must be finite, found {arr[bad]} at index {bad}")
    arr.setflags(write=False)
    return arr


def _check_shape(name, arr, rows, cols, why):
    if arr.shape != (rows, cols):
        raise DimensionError(f"{name}: expected ({rows}, {cols}) {why}, found {arr.shape}")


def _is_static_gain(K):
    """A plain matrix (array, number or nested list of numbers), not an (A, B, C, D) list."""
    if isinstance(K, (np.ndarray, numbers.Real)):
        return True
    if isinstance(K, list):
        try:
            return np.asarray(K, dtype=float).ndim == 2
        except (TypeError, ValueError):  # ragged: a list of state-space blocks
            return False
    return False


def as_statespace_data(sys, name="sys"):
    """Return ``(A, B, C, D, dt)`` float arrays of a state-space model.

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction, GeneralizedPlant or tuple
        ``(A, B, C, D)`` or ``(A, B, C, D, dt)`` tuples are accepted too.
    name : str
        Used in error messages.
    """
    if isinstance(sys, GeneralizedPlant):
        ss = sys.to_statespace()
        return np.asarray(ss.A, float), np.asarray(ss.B, float), np.asarray(ss.C, float), np.asarray(ss.D, float), sys.dt
    if isinstance(sys, (tuple, list)):
        if len(sys) not in (4, 5):
            raise DimensionError(f"{name}: expected an (A, B, C, D) or (A, B, C, D, dt) tuple, found {len(sys)} items")
        A, B, C, D = (_as_block(n, M) for n, M in zip("ABCD", sys[:4]))
        dt = normalize_dt(sys[4] if len(sys) == 5 else 0.0)
    else:
        try:
            import control
        except ImportError:  # pragma: no cover - control is a core dependency
            control = None
        if control is not None and isinstance(sys, control.TransferFunction):
            sys = control.tf2ss(sys)
        try:
            A, B, C, D = sys.A, sys.B, sys.C, sys.D
        except AttributeError:
            raise DimensionError(
                f"{name}: expected a control.StateSpace, a GeneralizedPlant or an (A, B, C, D) tuple, "
                f"found {type(sys).__name__}"
            ) from None
        A, B, C, D = (_as_block(n, M) for n, M in zip("ABCD", (A, B, C, D)))
        dt = normalize_dt(getattr(sys, "dt", 0.0))
    n = A.shape[0]
    _check_shape("A", A, n, n, "(square)")
    if B.shape[0] != n:
        raise DimensionError(f"B: expected ({n}, {B.shape[1]}) rows matching A, found {B.shape}")
    if C.shape[1] != n:
        raise DimensionError(f"C: expected ({C.shape[0]}, {n}) columns matching A, found {C.shape}")
    _check_shape("D", D, C.shape[0], B.shape[1], "(rows of C, columns of B)")
    return A, B, C, D, dt


class GeneralizedPlant:
    """An immutable partitioned plant ``P = [[A, B1, B2], [C1, D11, D12], [C2, D21, D22]]``.

    Parameters
    ----------
    A : (nx, nx) array_like
    B1 : (nx, nw) array_like
        Exogenous input matrix.
    B2 : (nx, nu) array_like
        Control input matrix.
    C1 : (nz, nx) array_like
        Regulated output matrix.
    C2 : (ny, nx) array_like
        Measured output matrix.
    D11 : (nz, nw) array_like, optional
    D12 : (nz, nu) array_like, optional
    D21 : (ny, nw) array_like, optional
    D22 : (ny, nu) array_like, optional
        Missing D blocks are zeros of the right shape.
    dt : float or None, optional
        0 or None: continuous time; > 0: sampling time (python-control's convention;
        ``True`` is taken as 1).
    w_names, z_names, u_names, y_names : sequence of str, optional
        Channel names, carried into :meth:`to_statespace` and reports.

    Raises
    ------
    DimensionError
        A block is not a real, finite 2-D array, or its shape does not match the others;
        the message names the block, e.g. ``B1: expected (6, 3) rows matching A, found
        (5, 3)``.

    Notes
    -----
    The blocks are read-only arrays; "changing" a plant means building a new one (see
    :meth:`replace`). The sign convention of the feedback loop is ``u = +K y`` (see the
    module docstring).
    """

    __slots__ = ("_blocks", "_dt", "_names")

    def __init__(self, A, B1, B2, C1, C2, D11=None, D12=None, D21=None, D22=None, dt=0,
                 *, w_names=None, z_names=None, u_names=None, y_names=None):
        A = _as_block("A", A)
        if A.shape[0] != A.shape[1]:
            raise DimensionError(f"A: expected a square matrix, found {A.shape}")
        nx = A.shape[0]
        B1, B2, C1, C2 = (_as_block(n, M) for n, M in (("B1", B1), ("B2", B2), ("C1", C1), ("C2", C2)))
        for name, M in (("B1", B1), ("B2", B2)):
            if M.shape[0] != nx:
                raise DimensionError(f"{name}: expected ({nx}, {M.shape[1]}) rows matching A, found {M.shape}")
        for name, M in (("C1", C1), ("C2", C2)):
            if M.shape[1] != nx:
                raise DimensionError(f"{name}: expected ({M.shape[0]}, {nx}) columns matching A, found {M.shape}")
        nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
        for name, M, dim, what in (("B1", B1, "nw", "column"), ("B2", B2, "nu", "column"),
                                   ("C1", C1, "nz", "row"), ("C2", C2, "ny", "row")):
            if (M.shape[1] if what == "column" else M.shape[0]) < 1:
                raise DimensionError(f"{name}: expected at least one {what} ({dim} >= 1), found shape {M.shape}")
        D = {}
        for name, M, r, c, why in (
            ("D11", D11, nz, nw, "rows matching C1, columns matching B1"),
            ("D12", D12, nz, nu, "rows matching C1, columns matching B2"),
            ("D21", D21, ny, nw, "rows matching C2, columns matching B1"),
            ("D22", D22, ny, nu, "rows matching C2, columns matching B2"),
        ):
            if M is None:
                arr = np.zeros((r, c))
                arr.setflags(write=False)
            else:
                arr = _as_block(name, M)
                _check_shape(name, arr, r, c, why)
            D[name] = arr
        self._blocks = dict(A=A, B1=B1, B2=B2, C1=C1, C2=C2, **D)
        self._dt = normalize_dt(dt)
        self._names = {}
        for key, names, n in (("w", w_names, nw), ("z", z_names, nz), ("u", u_names, nu), ("y", y_names, ny)):
            if names is None:
                self._names[key] = None
                continue
            names = tuple(str(s) for s in names)
            if len(names) != n:
                raise DimensionError(f"{key}_names: expected {n} names (n{key} = {n}), found {len(names)}")
            self._names[key] = names

    # -- blocks and sizes -------------------------------------------------------------
    A = property(lambda self: self._blocks["A"], doc="(nx, nx) ndarray")
    B1 = property(lambda self: self._blocks["B1"], doc="(nx, nw) ndarray")
    B2 = property(lambda self: self._blocks["B2"], doc="(nx, nu) ndarray")
    C1 = property(lambda self: self._blocks["C1"], doc="(nz, nx) ndarray")
    C2 = property(lambda self: self._blocks["C2"], doc="(ny, nx) ndarray")
    D11 = property(lambda self: self._blocks["D11"], doc="(nz, nw) ndarray")
    D12 = property(lambda self: self._blocks["D12"], doc="(nz, nu) ndarray")
    D21 = property(lambda self: self._blocks["D21"], doc="(ny, nw) ndarray")
    D22 = property(lambda self: self._blocks["D22"], doc="(ny, nu) ndarray")
    nx = property(lambda self: self._blocks["A"].shape[0], doc="number of states")
    nw = property(lambda self: self._blocks["B1"].shape[1], doc="number of exogenous inputs")
    nu = property(lambda self: self._blocks["B2"].shape[1], doc="number of control inputs")
    nz = property(lambda self: self._blocks["C1"].shape[0], doc="number of regulated outputs")
    ny = property(lambda self: self._blocks["C2"].shape[0], doc="number of measured outputs")
    dt = property(lambda self: self._dt, doc="0.0 for continuous time, else the sampling time")
    w_names = property(lambda self: self._names["w"])
    z_names = property(lambda self: self._names["z"])
    u_names = property(lambda self: self._names["u"])
    y_names = property(lambda self: self._names["y"])

    @property
    def is_discrete(self):
        """True for a sampled-data (dt > 0) plant."""
        return self._dt > 0

    @property
    def blocks(self):
        """dict of the nine blocks by literature name (read-only arrays)."""
        return dict(self._blocks)

    def __iter__(self):
        """Iterate over ``A, B1, B2, C1, C2, D11, D12, D21, D22``."""
        return iter(self._blocks[k] for k in _BLOCKS)

    def replace(self, **changes):
        """Return a new plant with some blocks, ``dt`` or names replaced."""
        kw = dict(self._blocks)
        kw["dt"] = self._dt
        for key in "wzuy":
            kw[f"{key}_names"] = self._names[key]
        kw.update(changes)
        return GeneralizedPlant(**kw)

    def __repr__(self):
        kind = "continuous" if not self.is_discrete else f"discrete, dt={self._dt:g}"
        return (f"GeneralizedPlant(nx={self.nx}, nw={self.nw}, nu={self.nu}, "
                f"nz={self.nz}, ny={self.ny}, {kind})")

    def __eq__(self, other):
        if not isinstance(other, GeneralizedPlant):
            return NotImplemented
        return self._dt == other._dt and all(
            np.array_equal(self._blocks[k], other._blocks[k]) for k in _BLOCKS)

    __hash__ = None

    def scale(self):
        """A scalar measure of the data's magnitude: the largest 2-norm of the blocks."""
        return max([norm2(M) for M in self._blocks.values()] + [0.0])

    # -- conversions ------------------------------------------------------------------
    @classmethod
    def from_statespace(cls, sys, nmeas, ncon, **names):
        """Partition a state-space model into a generalized plant.

        Parameters
        ----------
        sys : control.StateSpace or tuple
            ``(A, B, C, D)`` (optionally with ``dt``). python-control's convention: the
            last ``nmeas`` outputs are the measurements y, the last ``ncon`` inputs are the
            controls u.
        nmeas : int
            Number of measured outputs, ``1 <= nmeas < outputs``.
        ncon : int
            Number of control inputs, ``1 <= ncon < inputs``.
        **names
            ``w_names``, ``z_names``, ... passed to the constructor.
        """
        A, B, C, D, dt = as_statespace_data(sys)
        p, m = C.shape[0], B.shape[1]
        for argname, val, total, what in (("nmeas", nmeas, p, "outputs"), ("ncon", ncon, m, "inputs")):
            if not isinstance(val, numbers.Integral) or isinstance(val, bool):
                raise DimensionError(f"{argname}: expected an integer, found {val!r}")
            if not 1 <= val < total:
                rest = "z" if argname == "nmeas" else "w"
                if total < 2:   # "1 <= nmeas <= 0" said nothing (a SISO system, review 2026-12-18)
                    raise DimensionError(
                        f"{argname}: the system has {total} {what[:-1] if total == 1 else what}, so {argname} = {val} "
                        f"leaves none for {rest}; a generalized plant needs at least 2 {what} "
                        f"(the performance {rest} and the {'measured y' if rest == 'z' else 'control u'})")
                raise DimensionError(
                    f"{argname}: expected 1 <= {argname} <= {total - 1} (the system has {total} {what}, "
                    f"and at least one must remain for {rest}), found {val}")
        nz, nw = p - nmeas, m - ncon
        if not isinstance(sys, (tuple, list, GeneralizedPlant)) and not names:
            in_labels = list(getattr(sys, "input_labels", []) or [])
            out_labels = list(getattr(sys, "output_labels", []) or [])
            if len(in_labels) == m and len(out_labels) == p:
                names = dict(w_names=in_labels[:nw], u_names=in_labels[nw:],
                             z_names=out_labels[:nz], y_names=out_labels[nz:])
        return cls(A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:],
                   D[nz:, :nw], D[nz:, nw:], dt=dt, **names)

    def to_statespace(self):
        """The plant as one ``control.StateSpace`` with inputs ``[w; u]``, outputs ``[z; y]``."""
        import control

        b = self._blocks
        kw = {}
        if all(self._names[k] is not None for k in "wzuy"):
            kw = dict(inputs=list(self._names["w"] + self._names["u"]),
                      outputs=list(self._names["z"] + self._names["y"]))
        return control.ss(b["A"], np.hstack([b["B1"], b["B2"]]), np.vstack([b["C1"], b["C2"]]),
                          np.block([[b["D11"], b["D12"]], [b["D21"], b["D22"]]]), self._dt, **kw)

    # -- interconnection --------------------------------------------------------------
    def lft(self, K, *, rcond=1e-12):
        """Close the loop ``u = K y``: the lower LFT ``F_l(P, K)`` from w to z.

        Parameters
        ----------
        K : control.StateSpace, (A, B, C, D) tuple, or (nu, ny) array_like
            The controller, with ny inputs and nu outputs; a plain matrix is a static gain.
            Its sampling time must match the plant's.
        rcond : float
            The loop is ill posed when the reciprocal condition number of
            ``[[I, -D22], [-Dk, I]]`` is below ``rcond``.

        Returns
        -------
        control.StateSpace
            The closed loop with ``nx + nk`` states, nw inputs and nz outputs; the state
            is ``[x; xk]``.

        Raises
        ------
        DimensionError
            K's shape does not match (nu outputs, ny inputs), or its dt differs.
        lmihinf.LmihinfError
            The interconnection is not well posed.
        """
        Ak, Bk, Ck, Dk, dtk = self._controller_data(K)
        A_cl, B_cl, C_cl, D_cl = self.closed_loop_matrices(Ak, Bk, Ck, Dk, rcond=rcond)
        import control

        kw = {}
        if self._names["w"] is not None and self._names["z"] is not None:
            kw = dict(inputs=list(self._names["w"]), outputs=list(self._names["z"]))
        return control.ss(A_cl, B_cl, C_cl, D_cl, self._dt, **kw)

    def _controller_data(self, K):
        if _is_static_gain(K):
            Dk = _as_block("K", K)
            Ak, Bk, Ck = np.zeros((0, 0)), np.zeros((0, Dk.shape[1])), np.zeros((Dk.shape[0], 0))
            dtk = self._dt
        else:
            Ak, Bk, Ck, Dk, dtk = as_statespace_data(K, name="K")
            # a 4-tuple carries no dt, and python-control's dt=None means "unspecified":
            # both adopt the plant's
            if (isinstance(K, (tuple, list)) and len(K) == 4) or (
                    not isinstance(K, (tuple, list)) and getattr(K, "dt", None) is None):
                dtk = self._dt
        if Dk.shape != (self.nu, self.ny):
            raise DimensionError(
                f"K: expected {self.nu} outputs and {self.ny} inputs (D of shape ({self.nu}, {self.ny})), "
                f"found {Dk.shape}")
        if dtk != self._dt:
            raise DimensionError(
                f"K: sampling time dt={dtk:g} does not match the plant's dt={self._dt:g} "
                "(a continuous controller for a discrete plant, or mixed sampling times)")
        return Ak, Bk, Ck, Dk, dtk

    def closed_loop_matrices(self, Ak, Bk, Ck, Dk, *, rcond=1e-12):
        """The closed-loop ``(A_cl, B_cl, C_cl, D_cl)`` of ``u = K y`` as plain arrays.

        The controller state-space data must already be shape-consistent; see :meth:`lft`.
        """
        from ._errors import WellPosednessError

        b = self._blocks
        nx, nk, ny, nu, nw = self.nx, Ak.shape[0], self.ny, self.nu, self.nw
        # y = C2 x + D21 w + D22 u and u = Ck xk + Dk y give (I - D22 Dk) y = C2 x + D22 Ck xk
        # + D21 w. Only I - D22 Dk decides well-posedness (a large Dk with D22 = 0 is fine).
        W = np.eye(ny) - b["D22"] @ Dk
        if ny and np.any(b["D22"]):
            rc = 1.0 / np.linalg.cond(W)
            if not rc >= rcond:
                raise WellPosednessError(
                    f"the loop u = K y is not well posed: I - D22 Dk (shape {W.shape}) is (nearly) "
                    f"singular (reciprocal condition number {rc:.2e} < {rcond:.0e})")
        rhs = np.hstack([b["C2"], b["D22"] @ Ck, b["D21"]])
        Yy = np.linalg.solve(W, rhs) if ny else rhs
        U = np.hstack([np.zeros((nu, nx)), Ck, np.zeros((nu, nw))]) + Dk @ Yy
        yu = np.vstack([Yy, U])
        Y, U = yu[:ny], yu[ny:]  # y and u as linear maps of [x; xk; w]
        Sx = np.hstack([np.eye(nx), np.zeros((nx, nk)), np.zeros((nx, nw))])
        Sk = np.hstack([np.zeros((nk, nx)), np.eye(nk), np.zeros((nk, nw))])
        Sw = np.hstack([np.zeros((nw, nx + nk)), np.eye(nw)])
        dx = b["A"] @ Sx + b["B1"] @ Sw + b["B2"] @ U
        dk = Ak @ Sk + Bk @ Y
        z = b["C1"] @ Sx + b["D11"] @ Sw + b["D12"] @ U
        top = np.vstack([dx, dk])
        n = nx + nk
        return top[:, :n], top[:, n:], z[:, :n], z[:, n:]

    # -- sampling -----------------------------------------------------------------------
    def sample(self, Ts, method="zoh"):
        """Discretize a continuous plant with sampling time ``Ts``.

        Parameters
        ----------
        Ts : float
            Sampling time, > 0.
        method : {"zoh", "foh", "bilinear", "euler", "backward_diff", "impulse"}
            As in :func:`scipy.signal.cont2discrete`. With ``"zoh"`` both w and u are held
            between samples (the usual sampled-data approximation of the exogenous input).

        Returns
        -------
        GeneralizedPlant
            The discrete plant with ``dt = Ts`` and the same channel names.
        """
        from scipy.signal import cont2discrete

        if self.is_discrete:
            raise DimensionError(f"sample: the plant is already discrete (dt={self._dt:g})")
        Ts = normalize_dt(Ts, "Ts")
        if Ts == 0:
            raise DimensionError("Ts: expected a sampling time > 0, found 0")
        b = self._blocks
        B = np.hstack([b["B1"], b["B2"]])
        C = np.vstack([b["C1"], b["C2"]])
        D = np.block([[b["D11"], b["D12"]], [b["D21"], b["D22"]]])
        Ad, Bd, Cd, Dd, _ = cont2discrete((b["A"], B, C, D), Ts, method=method)
        nw, nz = self.nw, self.nz
        return GeneralizedPlant(Ad, Bd[:, :nw], Bd[:, nw:], Cd[:nz], Cd[nz:], Dd[:nz, :nw], Dd[:nz, nw:],
                                Dd[nz:, :nw], Dd[nz:, nw:], dt=Ts, w_names=self._names["w"],
                                z_names=self._names["z"], u_names=self._names["u"], y_names=self._names["y"])
