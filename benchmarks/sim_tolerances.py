"""The job's simulation tolerances: steps against accuracy (the choice of ``lmihinf.job.SIM_TOLERANCES``).

Designs the default controller (by the Riccati method, as ``benchmarks/sim_speed.py``),
simulates the first ``--t-final`` seconds of the paper's scenario (4 modes, friction,
noise seed 0) by the compiled integrator at each candidate ``(rtol, atol, rate_atol)``
and compares it with LSODA at rtol 1e-10, atol 1e-12: per candidate the max |theta|,
|q| and |tau| errors (over the run, and over its second half: the steady state, where the
report's RMS figures are taken), the accepted and rejected steps, the right-hand sides and the wall time (in
one run; the machine's load average is recorded). Writes
``benchmarks/results/sim_tolerances.json``.

Usage::

    python benchmarks/sim_tolerances.py [--t-final 5] [--out FILE]
"""

import argparse
import json
import os
import pathlib

import numpy as np

#: (rtol, atol, rate_atol / atol): the former job tolerances first, then the candidates;
#: a pair of factors is (joint rates, modal rates): ``simulate(rate_atol=)`` per coordinate,
#: to loosen only the joint rate that limits the step (see lmihinf.job.SIM_TOLERANCES)
CANDIDATES = ((3e-5, 3e-7, 1), (1e-5, 3e-7, 1), (1e-5, 3e-7, 10), (1e-5, 3e-7, 30), (1.2e-5, 3e-7, 30),
              (1.5e-5, 3e-7, 30), (1e-5, 3e-7, 50), (1e-5, 3e-7, 100), (5e-6, 3e-7, 100), (2e-6, 3e-7, 100),
              (1e-5, 3e-7, 1000), (1e-5, 3e-7, (300, 30)), (3e-6, 3e-7, (1000, 10)), (2e-6, 3e-7, (200, 30)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=5.0)
    ap.add_argument("--out", default=str(pathlib.Path(__file__).parent / "results" / "sim_tolerances.json"))
    args = ap.parse_args()

    import lmihinf
    from lmihinf.job import DEFAULT_WEIGHTS, SIM_TOLERANCES, THETA_STAR, _robot
    from lmihinf.models import paper_plant
    from lmihinf.sim import band_limited_noise, simulate

    robot_d, robot_s = _robot(2), _robot(4)
    K = lmihinf.hinfsyn(paper_plant(robot_d, theta0=THETA_STAR, weights=DEFAULT_WEIGHTS), method="riccati").K
    kw = dict(t_final=args.t_final, noise=band_limited_noise(100.0, seed=0))
    ref = simulate(robot_s, K, method="LSODA", rtol=1e-10, atol=1e-12, **kw)
    rows = []
    nj, nm = robot_s.n_joints, robot_s.n_modes
    for rtol, atol, factor in CANDIDATES:
        fj, fm = factor if isinstance(factor, tuple) else (factor, factor)
        rate_atol = fj * atol if fj == fm else np.r_[np.full(nj, fj * atol), np.full(nm, fm * atol)]
        sim = simulate(robot_s, K, method="compiled", rtol=rtol, atol=atol, rate_atol=rate_atol, **kw)
        st = sim.stats
        tail = sim.t >= 0.5 * args.t_final   # the steady state, where the RMS metrics are taken
        row = dict(rtol=rtol, atol=atol, rate_atol=st["rate_atol"], rate_atol_factor=factor,
                   max_abs_theta_error=float(np.abs(sim.theta - ref.theta).max()),
                   max_abs_q_error=float(np.abs(sim.q - ref.q).max()),
                   max_abs_tau_error=float(np.abs(sim.tau - ref.tau).max()),
                   max_abs_theta_error_second_half=float(np.abs(sim.theta - ref.theta)[tail].max()),
                   max_abs_q_error_second_half=float(np.abs(sim.q - ref.q)[tail].max()),
                   steps=st["steps"], rejected=st["rejected"], nfev=st["nfev"],
                   wall_time=st["wall_time"] - st["compile_time"],
                   job=bool(rtol == SIM_TOLERANCES["rtol"] and atol == SIM_TOLERANCES["atol"]
                            and fj == fm and fj * atol == SIM_TOLERANCES["rate_atol"]))
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(dict(t_final=args.t_final, reference="LSODA rtol 1e-10 atol 1e-12",
                                   reference_wall_time=ref.stats["wall_time"], rows=rows,
                                   loadavg_1_5_15min=list(os.getloadavg())), indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
