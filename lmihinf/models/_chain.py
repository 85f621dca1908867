r"""A planar serial chain of rigid and flexible links (the paper's Remark 1), numerically.

Equations of motion (the paper's eq. (1), modelling note section 5)::

    M(x) ddx + C(x, dx) dx + K x = [tau; 0] - D dx - F(dx)

with the configuration ``x = [theta (n_joints); q (n_modes)]``, ``M`` the Hessian of the
kinetic energy in the rates (derived symbolically, ``_lagrangian``), ``C`` from the
Christoffel symbols of the first kind

    C_ij = 1/2 sum_k (dM_ij/dx_k + dM_ik/dx_j - dM_jk/dx_i) dx_k,

so that ``dM/dt - 2 C`` is skew-symmetric, ``K = blkdiag(0, EI_1 K_e1, ...)``,
``D = blkdiag(K_theta, 2 zeta_i omega_i)`` and ``F = [F_c tanh(dtheta / eps); 0]``.
No gravity (horizontal plane).

Flexible links use the clamped-mass modes (``_modes``) whose tip body is the rest of the
chain lumped in its straight configuration (De Luca & Siciliano 1991), chosen by
``tip_body``; the Lagrangian itself always carries the exact kinematics of the
outboard links.

Evaluation: ``M`` and every ``dM/dx_k`` are exact polynomials (from ``_lagrangian``) in a
few dozen monomials of ``[cos b; sin b; q]`` (b the relative joint angles), so
``vec(M) = Cm @ basis``, ``vec(dM) = Cd @ basis`` with parameter-dependent matrices
computed once (``_codegen``). C is assembled from ``dM`` by the formula above (no
numerical differentiation anywhere); the Coriolis vector is ``C dx = dM/dt dx - 1/2
grad_x(dx^T M dx)``.

References
----------
De Luca, A., Siciliano, B. (1991). Closed-form dynamic model of planar multilink
lightweight robots. IEEE Trans. Systems, Man, and Cybernetics 21(4), 826-839.
doi:10.1109/21.108300
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.linalg.lapack import dposv as _dposv

from ._codegen import chain_functions
from ._modes import clamped_mass_modes

__all__ = ["RigidLink", "FlexibleLink", "SerialChain"]

_TIP_BODIES = ("lumped", "offset", "mass", "none")


@dataclass(frozen=True)
class RigidLink:
    """A rigid link driven by a revolute joint at its proximal end.

    Parameters
    ----------
    length : float
        Joint-to-joint length, m.
    mass : float
        Mass, kg (motor included).
    inertia : float
        Centroidal moment of inertia, kg m^2.
    com : float or None
        CoM distance from the proximal joint along the link axis, m; None = mid-length.
    """

    length: float
    mass: float
    inertia: float
    com: float | None = None

    def __post_init__(self):
        for name in ("length", "mass", "inertia"):
            v = getattr(self, name)
            if not np.isfinite(v) or v < 0 or (name == "length" and v == 0):
                raise ValueError(f"RigidLink.{name}: expected a finite number {'> 0' if name == 'length' else '>= 0'}, "
                                 f"found {v!r}")

    @property
    def com_(self):
        """CoM distance from the proximal joint, m."""
        return self.length / 2 if self.com is None else float(self.com)

    def structure(self):
        """The structural key of the link (what the symbolic derivation depends on)."""
        return ("rigid",)


@dataclass(frozen=True)
class FlexibleLink:
    """A uniform Euler--Bernoulli link clamped to a hub at its proximal joint.

    Parameters
    ----------
    length : float
        Length, m.
    rho : float
        Mass per unit length, kg/m.
    EI : float
        Flexural rigidity, N m^2.
    n_modes : int
        Number of assumed (clamped-mass) modes.
    hub_inertia : float
        Inertia of the hub rotating with the link base, kg m^2.
    hub_mass : float
        Hub mass at the joint, kg (enters only when the joint moves).
    tip_body : {"lumped", "offset", "mass", "none"}
        Tip body of the boundary-value problem: the outboard chain (straight) as mass and
        inertia about the tip with CoM offset 0 ("lumped") or its true offset ("offset"),
        mass only ("mass"), or nothing ("none", clamped-free).
    next_joint_reference : {"deformed", "undeformed"}
        The next joint angle is measured from the deformed tip tangent or the undeformed
        link axis.
    zeta : float or sequence
        Modal damping ratios (``K_q = diag(2 zeta_i omega_i)``).
    tip_mass, tip_inertia, tip_offset : float or None
        Explicit tip body for the boundary-value problem, overriding ``tip_body``.
    """

    length: float
    rho: float
    EI: float
    n_modes: int = 2
    hub_inertia: float = 0.0
    hub_mass: float = 0.0
    tip_body: str = "lumped"
    next_joint_reference: str = "deformed"
    zeta: float | tuple = 0.0
    tip_mass: float | None = None
    tip_inertia: float | None = None
    tip_offset: float | None = None

    def __post_init__(self):
        if int(self.n_modes) != self.n_modes or self.n_modes < 1:
            raise ValueError(f"FlexibleLink.n_modes: expected an integer >= 1, found {self.n_modes!r}")
        if self.tip_body not in _TIP_BODIES:
            raise ValueError(f"FlexibleLink.tip_body: expected one of {_TIP_BODIES}, found {self.tip_body!r}")
        for name in ("length", "rho", "EI"):
            v = getattr(self, name)
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"FlexibleLink.{name}: expected a finite number > 0, found {v!r}")
        if self.next_joint_reference not in ("deformed", "undeformed"):
            raise ValueError("FlexibleLink.next_joint_reference: expected 'deformed' or 'undeformed', "
                             f"found {self.next_joint_reference!r}")

    def structure(self):
        """The structural key of the link (what the symbolic derivation depends on)."""
        return ("flexible", int(self.n_modes), self.next_joint_reference)


def _outboard_body(links):
    """Mass, first moment and inertia about the proximal point of a straight sub-chain."""
    M = S = J = 0.0
    s0 = 0.0
    for link in links:
        if isinstance(link, RigidLink):
            r = s0 + link.com_
            M, S, J = M + link.mass, S + link.mass * r, J + link.inertia + link.mass * r * r
        else:
            m, r = link.rho * link.length, s0 + link.length / 2
            M += link.hub_mass + m
            S += link.hub_mass * s0 + m * r
            J += link.hub_inertia + link.hub_mass * s0**2 + m * link.length**2 / 12 + m * r * r
        s0 += link.length
    return M, S, J


class SerialChain:
    """Dynamics of a planar serial chain of rigid and flexible links.

    Parameters
    ----------
    links : sequence of RigidLink or FlexibleLink
        From the base; link k is driven by joint k at its proximal end.
    joint_viscous : float or (n_joints,) array_like
        Viscous joint friction K_theta, N m s/rad.
    joint_coulomb : float or (n_joints,) array_like
        Coulomb joint friction levels F_c, N m.
    coulomb_eps : float
        Velocity width of ``F_c tanh(dtheta / eps)``, rad/s.
    use_cache : bool
        Use (and fill) the in-process and on-disk caches of the generated code.
    cache_dir : path-like, optional
        Cache directory (default ``$LMIHINF_CACHE_DIR`` or ``~/.cache/lmihinf``).

    Attributes
    ----------
    n_joints, n_modes, ndof : int
        Joints, modal coordinates (all flexible links), ``n_joints + n_modes``.
    modes : list of BeamModes
        The modes of each flexible link, in link order.
    params_vector : ndarray
        The numeric values of the symbolic parameters (order ``functions.param_names``).
    functions : ChainFunctions
        The generated numeric code.
    """

    def __init__(self, links, *, joint_viscous=0.0, joint_coulomb=0.0, coulomb_eps=1e-3,
                 use_cache=True, cache_dir=None):
        self.links = tuple(links)
        if not self.links:
            raise ValueError("links: expected at least one link, found none")
        for i, link in enumerate(self.links):
            if not isinstance(link, (RigidLink, FlexibleLink)):
                raise TypeError(f"links[{i}]: expected RigidLink or FlexibleLink, found {type(link).__name__}")
        self.n_joints = len(self.links)
        self.structure = tuple(link.structure() for link in self.links)
        self.functions = chain_functions(self.structure, use_cache=use_cache, directory=cache_dir)
        self.modes = []
        values = []
        mode_slices = []
        offset = self.n_joints
        for k, link in enumerate(self.links):
            if isinstance(link, RigidLink):
                values += [link.mass, link.inertia, link.com_, link.length]
                continue
            Mo, So, Jo = _outboard_body(self.links[k + 1:])
            body = {"lumped": (Mo, Jo, 0.0), "offset": (Mo, Jo, So / Mo if Mo > 0 else 0.0),
                    "mass": (Mo, 0.0, 0.0), "none": (0.0, 0.0, 0.0)}[link.tip_body]
            tm = body[0] if link.tip_mass is None else link.tip_mass
            ti = body[1] if link.tip_inertia is None else link.tip_inertia
            to = body[2] if link.tip_offset is None else link.tip_offset
            md = clamped_mass_modes(link.n_modes, link.length, link.rho, link.EI, tm, ti, to)
            self.modes.append(md)
            L, rho = link.length, link.rho
            values += [link.hub_inertia, link.hub_mass, rho * L, rho * L**2 / 2, rho * L**3 / 3, L]
            values += list(md.a) + list(md.v) + list(md.phi_l) + list(md.dphi_l)
            values += [md.Mb[i, j] for i in range(md.n) for j in range(i, md.n)]
            mode_slices.append(slice(offset, offset + md.n))
            offset += md.n
        self.params_vector = np.array(values, float)
        self.n_modes = offset - self.n_joints
        self.ndof = offset
        if self.functions.ndof != self.ndof or len(self.functions.param_names) != self.params_vector.size:
            raise RuntimeError("generated chain code does not match the chain (stale cache?)")
        self._mode_slices = mode_slices
        nj, nd = self.n_joints, self.ndof
        self._K = np.zeros((nd, nd))
        self._D = np.zeros((nd, nd))
        self._D[:nj, :nj] = np.diag(self._per_joint("joint_viscous", joint_viscous))
        self._Fc = self._per_joint("joint_coulomb", joint_coulomb)
        if not (np.isfinite(coulomb_eps) and coulomb_eps > 0):
            raise ValueError(f"coulomb_eps: expected a number > 0, found {coulomb_eps!r}")
        self._eps = float(coulomb_eps)
        flex = [lk for lk in self.links if isinstance(lk, FlexibleLink)]
        for sl, md, link in zip(mode_slices, self.modes, flex):
            Ke = md.EI * md.Ke
            self._K[sl, sl] = (Ke + Ke.T) / 2
            z = np.atleast_1d(np.asarray(link.zeta, float))
            z = np.concatenate([z[:md.n], np.full(max(0, md.n - z.size), z[-1])])
            self._D[sl, sl] = np.diag(2 * z * md.omega)
        self._K.setflags(write=False)
        self._D.setflags(write=False)
        self._Kq = self._K[nj:, nj:].copy()
        self._Dq = np.diag(self._D)[nj:].copy()
        self._Kt = np.diag(self._D)[:nj].copy()
        self._p = self.params_vector
        Cm, Cd, Lb = self.functions.coefficients(self._p.tolist())
        kinds = self.functions.gen_kinds
        ang = [k for kind, k in kinds if kind == "cos"]
        self._Cm, self._Cd = Cm, Cd
        self._Lang = Lb[ang] if ang else np.zeros((0, nd))
        self._qgen = np.array([k for kind, k in kinds if kind == "q"], int)
        E = self.functions.exponents.astype(int)
        ng = E.shape[1]
        # each monomial as a product of `degree` generator picks; index ng is the constant 1
        degree = max(int(E.sum(axis=1).max()), 1) if E.size else 1
        picks = np.full((degree, E.shape[0]), ng, int)
        for col, row in enumerate(E):
            idx = np.repeat(np.arange(ng), row)
            picks[:idx.size, col] = idx
        self._picks = picks
        self._ng, self._na = ng, len(ang)

    def _basis(self, c):
        """Monomials of the generators [cos b; sin b; q] at c ((ndof,) or (ndof, k))."""
        na, ng = self._na, self._ng
        b = self._Lang @ c
        g = np.empty((ng + 1,) + c.shape[1:], dtype=np.result_type(c.dtype, float))
        g[:na] = np.cos(b)
        g[na:2 * na] = np.sin(b)
        g[2 * na:ng] = c[self._qgen]
        g[ng] = 1.0
        picks = self._picks
        out = g[picks[0]]
        for row in picks[1:]:
            out = out * g[row]
        return out

    def _mass(self, c):
        nd = self.ndof
        return (self._Cm @ self._basis(c)).reshape((nd, nd) + c.shape[1:])

    def _mass_dmass(self, c):
        nd = self.ndof
        basis = self._basis(c)
        return ((self._Cm @ basis).reshape((nd, nd) + c.shape[1:]),
                (self._Cd @ basis).reshape((nd, nd, nd) + c.shape[1:]))

    def _per_joint(self, name, value):
        arr = np.asarray(value, float)
        arr = np.full(self.n_joints, float(arr)) if arr.ndim == 0 else arr
        if arr.shape != (self.n_joints,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
            raise ValueError(f"{name}: expected a number or {self.n_joints} numbers >= 0, found shape "
                             f"{np.shape(value)} / values {value!r}")
        return arr.copy()

    # -- argument handling ------------------------------------------------------------
    def _vec(self, name, v, n):
        arr = np.asarray(v, float)
        if arr.shape != (n,):
            raise ValueError(f"{name}: expected shape ({n},), found {arr.shape}")
        return arr

    def _config(self, theta, q):
        return np.concatenate([self._vec("theta", theta, self.n_joints), self._vec("q", q, self.n_modes)])

    def _state(self, x):
        x = np.asarray(x, float)
        if x.shape[:1] != (2 * self.ndof,) or x.ndim > 2:
            raise ValueError(f"x: expected shape ({2 * self.ndof},) or ({2 * self.ndof}, k) "
                             f"([theta; q; dtheta; dq]), found {x.shape}")
        return x

    @property
    def joint_viscous(self):
        """Viscous joint friction K_theta, (n_joints,) N m s/rad."""
        return self._Kt.copy()

    @property
    def joint_coulomb(self):
        """Coulomb joint friction levels F_c, (n_joints,) N m."""
        return self._Fc.copy()

    @property
    def coulomb_eps(self):
        """Velocity width of the smoothed Coulomb law, rad/s."""
        return self._eps

    @property
    def mode_frequencies(self):
        """The basis (clamped-mass BVP) frequencies of every flexible link, (n_modes,) rad/s."""
        return np.concatenate([md.omega for md in self.modes]) if self.modes else np.zeros(0)

    # -- matrices ---------------------------------------------------------------------
    def mass_matrix(self, theta, q):
        """The mass matrix ``M(theta, q)``.

        Parameters
        ----------
        theta : (n_joints,) array_like
            Joint angles, rad.
        q : (n_modes,) array_like
            Modal coordinates.

        Returns
        -------
        (ndof, ndof) ndarray
            Symmetric positive definite.
        """
        return self._mass(self._config(theta, q))

    def mass_derivatives(self, theta, q):
        """``(M, dM)`` with ``dM[i, j, k] = d M_ij / d x_k``, shapes (ndof, ndof), (ndof,)*3."""
        return self._mass_dmass(self._config(theta, q))

    def coriolis_matrix(self, theta, q, dtheta, dq):
        """The Coriolis/centrifugal matrix from the Christoffel symbols.

        Returns
        -------
        (ndof, ndof) ndarray
            ``C`` with ``C @ [dtheta; dq]`` the Coriolis/centrifugal vector and
            ``dM/dt - 2 C`` skew-symmetric.
        """
        _, dM = self._mass_dmass(self._config(theta, q))
        r = np.concatenate([self._vec("dtheta", dtheta, self.n_joints), self._vec("dq", dq, self.n_modes)])
        return self._christoffel(dM, r)

    @staticmethod
    def _christoffel(dM, r):
        """``C_ij = 1/2 sum_k (dM_ij/dx_k + dM_ik/dx_j - dM_jk/dx_i) r_k`` from ``dM[i, j, k]``."""
        return 0.5 * (dM @ r + dM.transpose(0, 2, 1) @ r - dM.transpose(2, 0, 1) @ r)

    def stiffness_matrix(self):
        """``K = blkdiag(0_{n_joints}, EI K_e)``, (ndof, ndof) ndarray (read-only)."""
        return self._K

    def damping_matrix(self):
        """Viscous ``D = blkdiag(K_theta, diag(2 zeta_i omega_i))``, (ndof, ndof) (read-only)."""
        return self._D

    def friction(self, dtheta, dq):
        """Generalized friction force ``D [dtheta; dq] + [F_c tanh(dtheta / eps); 0]``.

        It enters the equations of motion with a minus sign.

        Returns
        -------
        (ndof,) ndarray
        """
        dth = self._vec("dtheta", dtheta, self.n_joints)
        dq = self._vec("dq", dq, self.n_modes)
        return np.concatenate([self._Kt * dth + self._Fc * np.tanh(dth / self._eps), self._Dq * dq])

    # -- dynamics ---------------------------------------------------------------------
    def forward_dynamics(self, x, tau, friction=True):
        """State derivative of the nonlinear model.

        Parameters
        ----------
        x : (2 ndof,) or (2 ndof, k) array_like
            ``[theta; q; dtheta; dq]`` (a batch along the second axis is allowed).
        tau : (n_joints,) or (n_joints, k) array_like
            Joint torques, N m.
        friction : bool
            Include all dissipation (viscous joint friction, modal damping and smoothed
            Coulomb friction); False gives the conservative model.

        Returns
        -------
        ndarray, shape of ``x``
            ``[dtheta; dq; ddtheta; ddq]``.
        """
        x = self._state(x)
        if x.ndim == 2:
            return self._forward_batch(x, tau, friction)
        nd, nj = self.ndof, self.n_joints
        c, r = x[:nd], x[nd:]
        tau = np.asarray(tau, float)
        if tau.shape != (nj,):
            raise ValueError(f"tau: expected shape ({nj},), found {tau.shape}")
        basis = self._basis(c)
        M = (self._Cm @ basis).reshape(nd, nd)
        dM = self._Cd @ basis
        # Coriolis vector C r = dM/dt r - 1/2 grad_x (r^T M r), from vec(dM) (Christoffel)
        rr = np.outer(r, r).ravel()
        Q = 0.5 * (rr @ dM.reshape(nd * nd, nd)) - dM.reshape(nd, nd * nd) @ rr
        Q[nj:] -= self._Kq @ c[nj:]
        Q[:nj] += tau
        if friction:
            dth = r[:nj]
            Q[:nj] -= self._Kt * dth + self._Fc * np.tanh(dth / self._eps)
            Q[nj:] -= self._Dq * r[nj:]
        _, acc, info = _dposv(M, Q)
        if info != 0:  # M is positive definite for every configuration; guard round-off anyway
            acc = np.linalg.solve(M, Q)
        return np.concatenate([r, acc])

    def jacobian(self, x, tau, friction=True):
        """Jacobians of :meth:`forward_dynamics` with respect to the state and the torques.

        For stiff integrators (``solve_ivp(..., jac=...)``): one call instead of
        ``2 ndof + n_joints`` finite differences.

        Parameters
        ----------
        x : (2 ndof,) array_like
        tau : (n_joints,) array_like
        friction : bool
            As in :meth:`forward_dynamics`.

        Returns
        -------
        Jx : (2 ndof, 2 ndof) ndarray
            ``d f / d x``.
        Ju : (2 ndof, n_joints) ndarray
            ``d f / d tau``.

        Notes
        -----
        With ``f = [r; a]``, ``M a = Q(c, r) = [tau; 0] - h - K c - F(r)`` and
        ``h = C(c, r) r``: ``da/dr = -M^-1 (2 C + dF/dr)`` (``dh/dr = 2 C`` by the symmetry
        of the Christoffel symbols) and ``da/dc_m = M^-1 (dQ/dc_m - dM/dc_m a)``. The
        derivative of the Coriolis vector in the configuration is taken by the complex
        step (the monomial basis is analytic in c), exact to round-off.
        """
        x = self._state(x)
        if x.ndim != 1:
            raise ValueError(f"x: expected shape ({2 * self.ndof},) for the Jacobian, found {x.shape}")
        nd, nj = self.ndof, self.n_joints
        tau = self._vec("tau", tau, nj)
        c, r = x[:nd], x[nd:]
        basis = self._basis(c)
        M = (self._Cm @ basis).reshape(nd, nd)
        dM = (self._Cd @ basis).reshape(nd, nd, nd)
        rr = np.outer(r, r).ravel()
        D2 = dM.reshape(nd, nd * nd)
        h = D2 @ rr - 0.5 * (rr @ dM.reshape(nd * nd, nd))
        Q = -h
        Q[nj:] -= self._Kq @ c[nj:]
        Q[:nj] += tau
        dFdr = np.zeros(nd)
        if friction:
            dth = r[:nj]
            Q[:nj] -= self._Kt * dth + self._Fc * np.tanh(dth / self._eps)
            Q[nj:] -= self._Dq * r[nj:]
            dFdr[:nj] = self._Kt + self._Fc / self._eps * (1.0 - np.tanh(dth / self._eps) ** 2)
            dFdr[nj:] = self._Dq
        acc = np.linalg.solve(M, Q)
        C = self._christoffel(dM, r)
        # complex step in every configuration direction at once: dh/dc
        step = 1e-30
        dbasis = self._basis(c[:, None] + 1j * step * np.eye(nd)).imag / step  # (nb, nd): d basis / dc
        # h is linear in vec(dM): dh/dc_m is h evaluated on d vec(dM) / dc_m = Cd @ dbasis[:, m]
        Dc = self._Cd @ dbasis  # [(i j k), m]
        dh_dc = (rr @ Dc.reshape(nd, nd * nd, nd).transpose(1, 0, 2).reshape(nd * nd, nd * nd)).reshape(nd, nd) \
            - 0.5 * (rr @ Dc.reshape(nd * nd, nd * nd)).reshape(nd, nd)
        dQ_dc = -dh_dc
        dQ_dc[nj:, nj:] -= self._Kq
        rhs = np.hstack([dQ_dc - dM.transpose(0, 2, 1) @ acc, -(2 * C + np.diag(dFdr)), np.eye(nd)[:, :nj]])
        sol = np.linalg.solve(M, rhs)
        Jx = np.zeros((2 * nd, 2 * nd))
        Jx[:nd, nd:] = np.eye(nd)
        Jx[nd:, :nd] = sol[:, :nd]
        Jx[nd:, nd:] = sol[:, nd:2 * nd]
        Ju = np.zeros((2 * nd, nj))
        Ju[nd:] = sol[:, 2 * nd:]
        return Jx, Ju

    def _forward_batch(self, x, tau, friction):
        nd, nj = self.ndof, self.n_joints
        k = x.shape[1]
        tau = np.asarray(tau, float)
        if tau.shape == (nj,):
            tau = np.broadcast_to(tau[:, None], (nj, k))
        if tau.shape != (nj, k):
            raise ValueError(f"tau: expected shape ({nj},) or ({nj}, {k}), found {np.shape(tau)}")
        c, r = x[:nd], x[nd:]
        M, dM = self._mass_dmass(c)
        M = np.moveaxis(M, -1, 0)
        dM = np.moveaxis(dM, -1, 0)
        rt = r.T
        h = np.einsum("bijk,bj,bk->bi", dM, rt, rt) - 0.5 * np.einsum("bjki,bj,bk->bi", dM, rt, rt)
        Q = -h
        Q[:, nj:] -= c[nj:].T @ self._Kq.T
        Q[:, :nj] += tau.T
        if friction:
            dth = rt[:, :nj]
            Q[:, :nj] -= self._Kt * dth + self._Fc * np.tanh(dth / self._eps)
            Q[:, nj:] -= self._Dq * rt[:, nj:]
        acc = np.linalg.solve(M, Q[..., None])[..., 0]
        return np.vstack([r, acc.T])

    def dynamics_data(self):
        """The arrays that define :meth:`forward_dynamics`, for compiled kernels.

        The compiled simulator (:mod:`lmihinf.sim._compiled`) evaluates the model from
        these, so one kernel serves every chain. ``Cm`` is given as coordinate triplets of
        its nonzeros; ``Cd`` is not needed there (the kernel differentiates the monomials).

        Returns
        -------
        dict
            ``lang`` (n_angles, ndof): the relative angles ``b = lang @ c``; ``qgen``:
            indices in ``c`` of the modal generators; ``picks`` (degree, n_basis):
            generator indices of each monomial of ``g = [cos b; sin b; c[qgen]; 1]``
            (index ``len(g) - 1`` is the constant 1); ``m_flat, m_col, m_val``: the
            nonzeros of ``Cm`` (row ``i * ndof + j`` of ``vec(M)``, monomial, value);
            ``Kq`` modal stiffness, ``Kt`` viscous joint friction, ``Fc`` Coulomb levels,
            ``Dq`` modal damping (``2 zeta omega``), ``eps`` the Coulomb width;
            ``n_joints``, ``ndof``.
        """
        mr, mc = np.nonzero(self._Cm)
        as_int = lambda v: np.ascontiguousarray(v, dtype=np.int64)  # noqa: E731
        as_float = lambda v: np.ascontiguousarray(v, dtype=float)  # noqa: E731
        return dict(lang=as_float(self._Lang), qgen=as_int(self._qgen), picks=as_int(self._picks),
                    m_flat=as_int(mr), m_col=as_int(mc), m_val=as_float(self._Cm[mr, mc]),
                    Kq=as_float(self._Kq), Kt=as_float(self._Kt), Fc=as_float(self._Fc), Dq=as_float(self._Dq),
                    eps=float(self._eps), n_joints=int(self.n_joints), ndof=int(self.ndof))

    def rhs(self, t, x, tau, friction=True):
        """``solve_ivp`` right-hand side: ``tau`` is an array or ``tau(t, x)``.

        Accepts the batch shape of ``vectorized=True`` (``x`` of shape (2 ndof, k)).
        """
        return self.forward_dynamics(x, tau(t, x) if callable(tau) else tau, friction=friction)

    def energy(self, x):
        """Total mechanical energy ``T + U = 1/2 dx^T M dx + 1/2 x^T K x`` (J) at state x."""
        x = self._state(x)
        nd = self.ndof
        c, r = x[:nd], x[nd:]
        if x.ndim == 2:
            M = self._mass(c)
            return 0.5 * np.einsum("ib,ijb,jb->b", r, M, r) + 0.5 * np.einsum("ib,ij,jb->b", c, self._K, c)
        return 0.5 * r @ self._mass(c) @ r + 0.5 * c @ self._K @ c

    def joint_positions(self, x):
        """World positions of the joints and the end effector, ``(n_joints + 1, 2)`` (m)."""
        x = self._state(x)
        return self.functions.points(x[:self.ndof], self._p)

    def end_effector(self, x):
        """World position of the end effector, (2,) ndarray (m)."""
        return self.joint_positions(x)[-1]

    # -- linear analysis --------------------------------------------------------------
    def linearize(self, theta0, damping=False):
        """Linearization at the equilibrium ``(theta0, q = 0)``, zero rates and torques.

        The paper's eq. (2) "without considering the friction terms": Coulomb friction is
        never included (non-smooth); the viscous terms ``D`` only with ``damping=True``.

        Parameters
        ----------
        theta0 : (n_joints,) array_like
            Joint angles of the operating point, rad.
        damping : bool
            Include the viscous joint friction and modal damping ``-M^-1 D``.

        Returns
        -------
        A_L : (2 ndof, 2 ndof) ndarray
            ``[[0, I], [-M*^-1 K, -M*^-1 D]]`` (D = 0 unless ``damping``).
        B_L : (2 ndof, n_joints) ndarray
            ``[0; M*^-1 [I; 0]]``.
        C_L : (n_joints, 2 ndof) ndarray
            ``[I 0 0 0]`` (y_L = theta).
        D_L : (n_joints, n_joints) ndarray
            Zeros.

        Notes
        -----
        At an equilibrium the Coriolis term (quadratic in the rates) and ``dM/dx ddx``
        vanish, so this is exact (modelling note section 6).
        """
        nd, nj = self.ndof, self.n_joints
        M = self.mass_matrix(theta0, np.zeros(self.n_modes))
        rhs = np.hstack([self._K, self._D if damping else np.zeros((nd, nd)), np.eye(nd)[:, :nj]])
        sol = scipy.linalg.solve(M, rhs, assume_a="pos")
        A = np.zeros((2 * nd, 2 * nd))
        A[:nd, nd:] = np.eye(nd)
        A[nd:, :nd] = -sol[:, :nd]
        A[nd:, nd:] = -sol[:, nd:2 * nd]
        B = np.zeros((2 * nd, nj))
        B[nd:] = sol[:, 2 * nd:]
        C = np.zeros((nj, 2 * nd))
        C[:, :nj] = np.eye(nj)
        return A, B, C, np.zeros((nj, nj))

    def natural_frequencies(self, theta=None, free=None):
        """Undamped natural frequencies of the flexible motion, rad/s, ascending.

        Parameters
        ----------
        theta : (n_joints,) array_like, optional
            Configuration (q = 0); default all zeros.
        free : sequence of int, optional
            Indices of the joints left free (torque-free); the others are locked. Default:
            all joints free (the robot with zero torques). ``free=()`` locks every joint.

        Returns
        -------
        (n_modes,) ndarray
            The nonzero frequencies: ``K_qq v = omega^2 S v`` with ``S`` the Schur
            complement of the free-joint block in ``M`` (the free joints' rigid-body modes
            at zero frequency are excluded).
        """
        nj = self.n_joints
        theta = np.zeros(nj) if theta is None else theta
        M = self.mass_matrix(theta, np.zeros(self.n_modes))
        free = list(range(nj)) if free is None else [int(i) for i in free]
        if any(not 0 <= i < nj for i in free) or len(set(free)) != len(free):
            raise ValueError(f"free: expected distinct joint indices in 0..{nj - 1}, found {free!r}")
        qi = np.arange(nj, self.ndof)
        S = M[np.ix_(qi, qi)]
        if free:
            Mfq = M[np.ix_(free, qi)]
            S = S - Mfq.T @ np.linalg.solve(M[np.ix_(free, free)], Mfq)
        lam = scipy.linalg.eigh(self._Kq, (S + S.T) / 2, eigvals_only=True)
        return np.sqrt(np.clip(lam, 0.0, None))
