"""The LMI method's tuning constants, in one place (tolerances are Settings fields).

Each constant says why it has its value; measured values cite a result file.
"""

# A scaled elimination solve replaces the plain one only when it is lower by more than
# this (relative): the plain formulation is the floor the method must never be worse
# than (issue 14), and a scaled solve within round-off of it brings nothing.
TAKE_SCALED_RTOL = 1e-9

# The scaled candidate is skipped when the plain solve ended 'optimal' with a certified
# dual bound this close (relative) to its value: no formulation can then be lower by
# more than this, so a second solve could only confirm it (measured: the job's default
# plant, where the scaled solve also ends 'optimal' but 50 % above, costs a solve).
DUAL_GAP_RTOL = 1e-6

# A polished gamma_opt (Riccati boundary, regular plants) is taken only when it is not
# above the best SDP value by more than this (relative): never worse than the plain SDP.
POLISH_ABOVE_RTOL = 1e-6

# A scaled solve whose value is within this of the best one normalizes the controller
# stage; without one, the best certificates are re-scaled and solved again.
NEAR_RTOL = 1e-3

# Eigenvalue floor (relative to the largest) of the certificates used to normalize the
# change-of-variables unknowns (an SDP that ended above the optimum leaves near-singular
# R, S: Skogestad-Postlethwaite Ex. 2.11, R from 3e-6 to 3e5).
WEIGHT_FLOOR = 1e-6

# Bound on trace(Xt + Yt) of the normalized change-of-variables unknowns, per state
# (the margin problem needs a bounded feasible set); the controller variables are
# bounded by CONTROLLER_BOUND times that (it bounds ||D_K|| and the controller's scale,
# the role of MATLAB's LimitGain).
TRACE_BOUND = 1e3
CONTROLLER_BOUND = 10.0

# Backoff escalation of the recovery policy (multiples of Settings.lmi_backoff).
BACKOFF_FACTORS = (1.0, 4.0, 16.0, 64.0, 256.0)

# gamma_opt counts as zero below this fraction of the data's unit level (the SDP's
# accuracy); the backoff then has an additive part, this fraction of the unit level.
ZERO_GAMMA = 1e-6
# A requested gamma above this many times gamma_opt (or the ZERO_GAMMA level) is designed
# at that level: every controller below it is below the request, and far above the
# optimum the center and change-of-variables SDPs were unbounded (sp211 at gamma = 1e100:
# status 'unbounded' three times, Clarabel panicking on stderr, the Glover-Doyle
# fallback taken; review of 2026-12-18).
REQUEST_CAP = 1e3

# An SDP value this far (relative) from the polished one is noted in stats["gamma_opt_notes"].
POLISH_WARN = 1e-3


# Clarabel tolerance (eps_abs = eps_rel) of the most-interior-point (margin) problems of
# the multi-objective and multi-model designs and of the controller stage's center
# (lmi/_elimination.solve_center): their point need only be strictly feasible, and every
# objective is verified afterwards.
MARGIN_EPS = 1e-6

# Margin (relative to the normalization of the unknowns) of every LMI in the strict
# optimum of the multi-objective design (lmi/_mixed.py, _strict_design), the one solve
# its controller comes from. Measured on the paper plant with Sector(0.1) & Disk(0, 2e3)
# (benchmarks/mixed.py), the most-interior point at 2 % above the optimum had a margin
# of 4e-4 to 7e-4 (and none at 0.5 % and 1 %). On eight region designs (random plants,
# sb10fd, SGC97 Ex. 7) at 1e-4 the LMI's bound was up to 25 % above that of the optimum
# and most-interior-point pair (verified norms as good or better); at 1e-5 within 2.5 %
# of it, the verified norms within 0.05 % or better (tests/test_mixed.py compares the
# two on one of them).
STRICT_MARGIN = 1e-5
