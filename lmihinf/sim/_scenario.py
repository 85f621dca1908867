"""The paper's simulation scenario (Section IV): references, initial state, noise.

The numbers are those of the paper (Khaksar et al., Section IV) as fixed in §12 of the
project's modelling note: references ``theta_1d = 0.2 sin(t/10)``, ``theta_2d = 0.1
sin(t/3)``, ``theta_3d = 0.3 cos(t/5)`` rad; initial joint angles ``(1.6, 0.5, 1.2)``
rad, modal coordinates ``(0.4, 0.2)``, rates ``(0.02, 0.04, 0)`` rad/s and ``(0.02,
-0.004)``; measurement noise of a Simulink "Band-Limited White Noise" block with power
1e-5 and sample time 0.1 s on each joint angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["paper_reference", "paper_initial_state", "BandLimitedNoise", "band_limited_noise",
           "SinusoidalReference", "PAPER_REFERENCE", "PAPER_NOISE_POWER", "PAPER_NOISE_SAMPLE_TIME"]

#: Noise power of the paper's band-limited white noise block (rad^2 s).
PAPER_NOISE_POWER = 1e-5
#: Sample time of the paper's noise block (s).
PAPER_NOISE_SAMPLE_TIME = 0.1

_THETA0 = (1.6, 0.5, 1.2)
_Q0 = (0.4, 0.2)
_DTHETA0 = (0.02, 0.04, 0.0)
_DQ0 = (0.02, -0.004)


def paper_reference(t):
    """The paper's joint references at time(s) ``t``.

    Parameters
    ----------
    t : float or (N,) array_like
        Time in seconds.

    Returns
    -------
    (3,) ndarray or (3, N) ndarray
        ``[0.2 sin(t/10), 0.1 sin(t/3), 0.3 cos(t/5)]`` in rad.
    """
    if np.ndim(t) == 0:
        t = float(t)
        return np.array([0.2 * math.sin(t / 10.0), 0.1 * math.sin(t / 3.0), 0.3 * math.cos(t / 5.0)])
    t = np.asarray(t, float)
    return np.vstack([0.2 * np.sin(t / 10.0), 0.1 * np.sin(t / 3.0), 0.3 * np.cos(t / 5.0)])


@dataclass(frozen=True)
class SinusoidalReference:
    """Joint references as sums of sinusoids, ``theta_d,i(t) = offset_i + sum a sin(w t + phi)``.

    A reference the compiled simulator (:mod:`lmihinf.sim._compiled`) represents exactly;
    any other callable makes ``simulate(method="auto")`` fall back to LSODA.

    Parameters
    ----------
    offset : (n_joints,) array_like
        Constant part of each reference, rad.
    terms : sequence of (joint, amplitude, omega, phase)
        One sinusoid ``amplitude sin(omega t + phase)`` added to reference ``joint``
        (rad, rad/s, rad).
    """

    offset: tuple
    terms: tuple = ()

    def __post_init__(self):
        off = np.asarray(self.offset, float).ravel()
        if off.size == 0 or not np.all(np.isfinite(off)):
            raise ValueError(f"offset: expected finite numbers, one per joint, found {self.offset!r}")
        terms = []
        for k, term in enumerate(self.terms):
            try:
                joint, amp, omega, phase = term
            except (TypeError, ValueError):
                raise ValueError(f"terms[{k}]: expected (joint, amplitude, omega, phase), found {term!r}") from None
            if int(joint) != joint or not 0 <= int(joint) < off.size:
                raise ValueError(f"terms[{k}]: joint index expected in 0..{off.size - 1}, found {joint!r}")
            vals = (float(amp), float(omega), float(phase))
            if not all(math.isfinite(v) for v in vals):
                raise ValueError(f"terms[{k}]: expected finite amplitude, omega and phase, found {term!r}")
            terms.append((int(joint),) + vals)
        object.__setattr__(self, "offset", tuple(off.tolist()))
        object.__setattr__(self, "terms", tuple(terms))

    def arrays(self):
        """(offset, joint, amplitude, omega, phase) as arrays (the compiled kernels' input)."""
        cols = list(zip(*self.terms)) if self.terms else [(), (), (), ()]
        return (np.array(self.offset, float), np.array(cols[0], np.int64), np.array(cols[1], float),
                np.array(cols[2], float), np.array(cols[3], float))

    def __call__(self, t):
        """The references at time(s) t: (n_joints,) for a scalar, (n_joints, N) for an array."""
        scalar = np.ndim(t) == 0
        tt = np.atleast_1d(np.asarray(t, float))
        out = np.repeat(np.array(self.offset, float)[:, None], tt.size, axis=1)
        for joint, amp, omega, phase in self.terms:
            out[joint] += amp * np.sin(omega * tt + phase)
        return out[:, 0] if scalar else out


#: :func:`paper_reference` as a :class:`SinusoidalReference` (equal to it to round-off:
#: ``cos x`` is written ``sin(x + pi/2)``); ``simulate`` uses it for ``paper_reference``.
PAPER_REFERENCE = SinusoidalReference((0.0, 0.0, 0.0), ((0, 0.2, 0.1, 0.0), (1, 0.1, 1.0 / 3.0, 0.0),
                                                        (2, 0.3, 0.2, math.pi / 2)))


def paper_initial_state(n_modes=2):
    """The paper's initial state ``x0 = [theta; q; dtheta; dq]`` for a model with n_modes.

    Parameters
    ----------
    n_modes : int
        Number of assumed modes of the simulated robot. Modes beyond the paper's two
        start at rest (the clamped-mass eigenfunctions do not depend on how many are
        kept, so q1, q2 mean the same in every model); with fewer than two the extra
        initial values are dropped.

    Returns
    -------
    (2 * (3 + n_modes),) ndarray
    """
    if not isinstance(n_modes, (int, np.integer)) or n_modes < 0:
        raise ValueError(f"n_modes: expected an integer >= 0, found {n_modes!r}")
    pad = lambda v: list(v[:n_modes]) + [0.0] * max(0, n_modes - len(v))  # noqa: E731
    return np.array(list(_THETA0) + pad(_Q0) + list(_DTHETA0) + pad(_DQ0), float)


@dataclass(frozen=True)
class BandLimitedNoise:
    """A zero-order-held Gaussian sequence, as Simulink's "Band-Limited White Noise".

    Attributes
    ----------
    sample_time : float
        Hold time Ts of each value (s).
    values : (N, n_channels) ndarray
        Value held on ``[k Ts, (k + 1) Ts)``; the last one is held beyond the end.
    power : float
        The block's noise power; the variance of each value is ``power / sample_time``.
    """

    sample_time: float
    values: np.ndarray
    power: float

    def __post_init__(self):
        values = np.asarray(self.values, float)
        if not (np.isfinite(self.sample_time) and self.sample_time > 0):
            raise ValueError(f"sample_time: expected a finite number > 0, found {self.sample_time!r}")
        if values.ndim != 2 or values.shape[0] == 0 or not np.all(np.isfinite(values)):
            raise ValueError(f"values: expected a non-empty (N, n_channels) array of finite numbers, found shape "
                             f"{values.shape}")

    def index(self, t):
        """Index of the value held at time t (t >= 0)."""
        k = int(math.floor(t / self.sample_time + 1e-9))
        return min(max(k, 0), self.values.shape[0] - 1)

    def __call__(self, t):
        """The noise at time(s) t: (n_channels,) for a scalar, (n_channels, N) for an array."""
        if np.ndim(t) == 0:
            return self.values[self.index(t)]
        k = np.clip(np.floor(np.asarray(t, float) / self.sample_time + 1e-9).astype(int), 0,
                    self.values.shape[0] - 1)
        return self.values[k].T


def band_limited_noise(t_final, *, power=PAPER_NOISE_POWER, sample_time=PAPER_NOISE_SAMPLE_TIME,
                       n_channels=3, seed=0):
    """Draw the measurement noise of the paper's scenario.

    Parameters
    ----------
    t_final : float
        Horizon (s); ``ceil(t_final / sample_time)`` values are drawn.
    power : float
        Noise power (the PSD height of the white noise being approximated), rad^2 s.
    sample_time : float
        Hold time (s). The held values have variance ``power / sample_time``, so the
        paper's 1e-5 and 0.1 s give a standard deviation of 0.01 rad.
    n_channels : int
        Number of measured signals (joint angles).
    seed : int or numpy.random.Generator
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    BandLimitedNoise
    """
    for name, v in (("t_final", t_final), ("sample_time", sample_time)):
        if not np.isfinite(v) or v <= 0:
            raise ValueError(f"{name}: expected a finite number > 0, found {v!r}")
    if not np.isfinite(power) or power < 0:
        raise ValueError(f"power: expected a finite number >= 0, found {power!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    n = max(1, int(math.ceil(t_final / sample_time - 1e-9)))
    values = math.sqrt(power / sample_time) * rng.standard_normal((n, n_channels))
    values.setflags(write=False)
    return BandLimitedNoise(float(sample_time), values, float(power))
