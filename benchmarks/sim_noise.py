"""What sets the simulation's cost: the default loop with and without the measurement noise.

The job's scenario (the LMI controller of the default weights, the 4-mode robot, the
paper's reference and friction, the job's tolerances ``lmihinf.job.SIM_TOLERANCES``) is
simulated by the compiled integrator over ``--t-final`` seconds twice in one run: with the
paper's held noise (seed 0) and with the same noise at power 0 (the same 0.1 s segments,
so the same restarts). The step counts and evaluations say how much of the work the
noise-driven vibration causes.

Writes ``results/sim_noise.json``::

    {"machine": {...}, "date": "...Z", "config": {"t_final", "tolerances"},
     "rows": [{"noise": "paper" | "zero", "wall", "steps", "rejected", "nfev", "segments"}, ...],
     "summary": {"steps_ratio" (paper / zero), "nfev_ratio", "wall_ratio"}}

Usage::

    python benchmarks/sim_noise.py --t-final 20
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _runner  # noqa: E402  (first: it pins the BLAS threads before numpy loads)

RESULTS = HERE / "results"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-final", type=float, default=20.0)
    ap.add_argument("--out", type=Path, default=RESULTS / "sim_noise.json")
    args = ap.parse_args(argv)
    from lmihinf.job import SIM_TOLERANCES
    from lmihinf.sim import band_limited_noise, simulate
    from lmihinf.study.design import design, manipulator_model

    robot_d, robot_s = manipulator_model(2), manipulator_model(4)
    K = design(None, method="lmi", robot=robot_d, crosscheck=False, robot_check=robot_s).result.K
    simulate(robot_s, K, t_final=0.1, method="compiled", **SIM_TOLERANCES)  # load the kernels
    rows = []
    for label, power in (("paper", None), ("zero", 0.0)):
        kw = {} if power is None else dict(power=power)
        noise = band_limited_noise(args.t_final, seed=0, n_channels=3, **kw)
        t0 = time.perf_counter()
        sim = simulate(robot_s, K, t_final=args.t_final, noise=noise, method="compiled", **SIM_TOLERANCES)
        st = sim.stats
        rows.append(dict(noise=label, wall=time.perf_counter() - t0, steps=int(st["steps"]),
                         rejected=int(st["rejected"]), nfev=int(st["nfev"]), segments=int(st["segments"])))
        print(f"  noise {label}: {rows[-1]}", file=sys.stderr, flush=True)
    a, b = rows
    summary = dict(steps_ratio=a["steps"] / b["steps"], nfev_ratio=a["nfev"] / b["nfev"], wall_ratio=a["wall"] / b["wall"])
    _runner.write_json(args.out, {"machine": _runner.machine_info(), "date": _runner.utc_now(),
                                  "config": {"t_final": args.t_final, "tolerances": dict(SIM_TOLERANCES)},
                                  "rows": rows, "summary": summary})
    print(summary)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
