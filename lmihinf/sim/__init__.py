"""Closed-loop nonlinear simulation of the macro-micro manipulator (the paper's Section IV).

Public API
----------
simulate             the nonlinear robot in closed loop with a linear (continuous or
                     discrete, held) controller, segment by segment between noise samples;
                     compiled (numba) when it applies, else LSODA
SimulationResult     trajectories on a uniform grid, with RMS/peak metrics and ``to_arrays``
SimulationError      integrator failure or bad input
paper_reference      the paper's joint references theta_d(t)
paper_initial_state  the paper's initial state, padded for any number of modes
band_limited_noise   Simulink-style band-limited white noise (ZOH Gaussian sequence)
BandLimitedNoise     the drawn sequence, callable at t
SinusoidalReference  references as sums of sinusoids (what the compiled simulator runs)
PAPER_REFERENCE      paper_reference as a SinusoidalReference
Progress             the one-line stderr progress display of the long steps

This package imports neither matplotlib nor sympy, and numba only when the compiled
simulator runs; the robot model is passed in.
"""

from ._closed_loop import SimulationError, SimulationResult, simulate
from .._progress import Progress
from ._scenario import (PAPER_NOISE_POWER, PAPER_NOISE_SAMPLE_TIME, PAPER_REFERENCE, BandLimitedNoise,
                        SinusoidalReference, band_limited_noise, paper_initial_state, paper_reference)

__all__ = ["simulate", "SimulationResult", "SimulationError", "paper_reference", "paper_initial_state",
           "band_limited_noise", "BandLimitedNoise", "Progress", "SinusoidalReference", "PAPER_REFERENCE", "PAPER_NOISE_POWER",
           "PAPER_NOISE_SAMPLE_TIME"]
