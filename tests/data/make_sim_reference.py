"""Record the simulator's outputs as a regression fixture (``sim_reference.npz``).

Provenance: run once on git commit 97e759c (before the Scenario / Integrator
restructuring of issue 17) with ``python tests/data/make_sim_reference.py``; the
restructured simulator must reproduce these trajectories (tests/test_sim_regression.py).
The compiled cases were re-recorded once since, by ``validate_sim_reference.py --write``
on branch h17-speed: compiling the kernels without LLVM's loop vectorizer
(``lmihinf.sim._jit_cache.compiling``) changes the order of a few sums, which moved the
step sequences (9563 -> 9390 steps in ``compiled_cont_4``) and the trajectories by
integration error (up to 4.8e-6 rad); against LSODA at rtol 1e-10 the new trajectories
are as accurate as the recorded ones (``sim_reference_validation.json``: theta errors
7.7e-5 against 7.9e-5, 7.0e-5 against 6.8e-5, 1.0e-4 against 1.0e-4 rad). The LSODA
cases are those of 97e759c.
The cases are the manipulator itself (2 and 4 assumed modes, friction, the paper's
references and initial state, band-limited noise) under a fixed analytic filtered-PD
controller (``test_sim.pd_controller``, continuous and Tustin-discretized at 0.05 s), so
the fixture does not depend on the synthesis code; each runs by the compiled integrator at
the job's tolerances and by LSODA.
"""

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from test_sim import pd_controller  # noqa: E402

from lmihinf.models import MacroMicroManipulator  # noqa: E402
from lmihinf.sim import band_limited_noise, simulate  # noqa: E402

#: (name, n_modes, sample time of the controller (0: continuous), method, t_final)
CASES = (("compiled_cont_4", 4, 0.0, "compiled", 3.0), ("compiled_disc_4", 4, 0.05, "compiled", 3.0),
         ("compiled_cont_2", 2, 0.0, "compiled", 3.0),
         ("lsoda_cont_2", 2, 0.0, "LSODA", 0.6), ("lsoda_disc_2", 2, 0.05, "LSODA", 0.6))
RTOL, ATOL = 3e-5, 3e-7  # the job's tolerances at the time of recording
FIELDS = ("t", "theta", "q", "dtheta", "dq", "tau", "theta_ref", "noise")
COUNTS = ("nfev", "njev", "segments", "steps", "rejected")


def run_case(n_modes, dt, method, t_final):
    robot = MacroMicroManipulator(n_modes=n_modes)
    noise = band_limited_noise(t_final, seed=11, n_channels=3)
    return simulate(robot, pd_controller(dt), t_final=t_final, noise=noise, method=method, rtol=RTOL, atol=ATOL)


def main():
    out = {}
    for name, n_modes, dt, method, t_final in CASES:
        sim = run_case(n_modes, dt, method, t_final)
        for f in FIELDS:
            out[f"{name}/{f}"] = getattr(sim, f)
        for c in COUNTS:
            if c in sim.stats:
                out[f"{name}/stats_{c}"] = np.asarray(sim.stats[c])
        print(name, sim.stats["method"], sim.t.size, sim.stats.get("steps"), sim.stats["nfev"])
    np.savez_compressed(HERE / "sim_reference.npz", **out)


if __name__ == "__main__":
    main()
