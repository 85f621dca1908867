"""H-infinity synthesis and analysis by linear matrix inequalities (cvxpy + Clarabel).

The only part of lmihinf that imports cvxpy.

Public functions
----------------
synthesize              output-feedback synthesis (``lmihinf.hinfsyn(..., method="lmi")``)
hinfsyn_state_feedback  state-feedback synthesis, a static gain ``u = F x``
hinfnorm_lmi            bounded-real-lemma certificate of a system's H-infinity norm

The synthesis pipeline (one module per stage): ``_prepare`` (stabilizability,
scaling) -> ``_gamma_opt`` (elimination SDP, plain and scaled candidates, polish,
``_dual_bound``) -> ``_controller`` (continuous time: the most interior (R, S) at the
design level, ``_elimination.solve_center``, and the explicit formulas of ``_explicit``;
discrete time or on failure: one change-of-variables solve, then the Riccati
construction on regular plants; attempts chosen by the pure policy ``_policy``) ->
verification (:func:`lmihinf._result.verify_controller`).
Tuning constants: ``_tuning``. Building blocks for other LMI designs (multi-objective
synthesis): ``_change_of_variables.cov_lmis`` / ``solve_change_of_variables`` (the
Scherer-Gahinet-Chilali LMIs), ``_reconstruct.reconstruct`` / ``loop_shift``,
``_elimination.elimination_lmis`` / ``solve_elimination``, ``_bounded_real``,
``_solve.solve`` (the one call of Clarabel).
"""

from ._bounded_real import hinfnorm_lmi
from ._state_feedback import hinfsyn_state_feedback
from ._synthesize import synthesize

__all__ = ["synthesize", "hinfsyn_state_feedback", "hinfnorm_lmi"]
