"""The main job (``lmihinf manipulator``): a thin re-export of :mod:`lmihinf.study`.

The job lives in :mod:`lmihinf.study.manipulator` (the pipeline of named phases),
:mod:`lmihinf.study.design` (weights policy, design cross-checked by
:func:`lmihinf.crosscheck`, the loop around the linearized robot) and
:mod:`lmihinf.study.report` (JSON and Markdown); this module keeps the names it had.
"""

from .study.design import (DEFAULT_WEIGHTS, PAPER_WEIGHTS, THETA_STAR, WEIGHT_GROUPS, Design, design,
                           robot_loop_matrix)
from .study.design import check_weights as _check_weights  # noqa: F401
from .study.design import discrete_poles_table as _discrete_poles_table  # noqa: F401
from .study.design import manipulator_model as _robot  # noqa: F401
from .study.design import poles_table as _poles_table  # noqa: F401
from .study.design import result_summary as _result_dict  # noqa: F401
from .study.manipulator import SIM_ATOL, SIM_RATE_ATOL, SIM_RTOL, SIM_TOLERANCES, run_manipulator, sampling_study, simulate_job  # noqa: F401
from .study.report import render_markdown, sim_metrics  # noqa: F401
from .study.report import sim_metrics as _sim_metrics  # noqa: F401
from .study.report import write_json as _write_json  # noqa: F401

__all__ = ["run_manipulator", "sampling_study", "design", "robot_loop_matrix", "render_markdown",
           "DEFAULT_WEIGHTS", "PAPER_WEIGHTS", "THETA_STAR", "WEIGHT_GROUPS", "Design"]


def _simulate(robot, K, *, t_final, seed, progress, label):
    """The job's simulation with its own progress line (the earlier ``job._simulate``)."""
    from .study.manipulator import _sim_message

    sim = simulate_job(robot, K, t_final=t_final, seed=seed, progress=progress, label=label)
    progress.done(_sim_message(sim))
    return sim
