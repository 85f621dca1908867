"""The one place the studies reach the manipulator job's pipeline.

Robustness and operating-point studies call the job's design, loop matrix, simulation
and metrics only through these names (from :mod:`lmihinf.study.design`,
:mod:`~lmihinf.study.manipulator` and :mod:`~lmihinf.study.report`).
"""

from __future__ import annotations

import functools

from .design import DEFAULT_WEIGHTS, THETA_STAR, design, poles_table, robot_loop_matrix
from .manipulator import SIM_ATOL, SIM_RATE_ATOL, SIM_RTOL, SIM_TOLERANCES
from .report import sim_metrics

__all__ = ["DEFAULT_WEIGHTS", "SIM_RTOL", "SIM_ATOL", "SIM_RATE_ATOL", "SIM_TOLERANCES", "THETA_STAR", "poles_table", "sim_metrics", "design",
           "robot_loop_matrix", "robot", "simulate_scenario"]


@functools.lru_cache(maxsize=8)
def robot(params, n_modes):
    """The manipulator with ``params`` (a hashable ManipulatorParams) and ``n_modes`` modes."""
    from ..models import MacroMicroManipulator

    return MacroMicroManipulator(params, n_modes=n_modes)


def simulate_scenario(robot, K, *, t_final, seed):
    """The paper's scenario on ``robot`` with controller ``K`` and noise seed ``seed``, silent,
    at the job's tolerances."""
    from ..sim import band_limited_noise, simulate

    noise = band_limited_noise(t_final, seed=seed, n_channels=robot.n_joints)
    return simulate(robot, K, t_final=t_final, noise=noise, method="auto", **SIM_TOLERANCES)
