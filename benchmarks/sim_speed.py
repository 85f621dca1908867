"""Speed of the nonlinear closed-loop simulation (issue 6 target: 100 s simulated in < 10 s wall).

Designs the default controller (:data:`lmihinf.job.DEFAULT_WEIGHTS`; by the Riccati method so
that the benchmark measures the simulator, not the LMI solver -- the two controllers solve
the same problem to the same gamma), then simulates the paper's scenario (friction, noise
seed 0) with each requested method in the same run and prints, per method, the wall time
(total, and without the JIT compile or cache load of "compiled", reported separately as
``compile_time``) and the CPU time of the simulating thread, the right-hand-side evaluations, Jacobians, segments and the steps,
rejected steps and LU factorizations or matrix exponentials where the method counts them,
the cost of one ``forward_dynamics`` call measured in the same run, the maximum |theta|
and |q| difference to the first method over the common horizon, and the wall-time ratio
of every method to the first one (per simulated second: the first method may run on a
shorter horizon, ``--ref-t-final``; its wall time is then scaled by the horizons' ratio and
the ratio flagged so).

A method ``M@job`` runs at the main job's tolerances (``lmihinf.job.SIM_TOLERANCES``: rtol,
atol and the rates' atol) instead of ``--rtol``, ``--atol``.

Accuracy (``--accuracy-t-final T``, 0 to skip): every method is also run over the first T
seconds and compared with LSODA at rtol 1e-10, atol 1e-12 (max |theta| and |q| errors).
Compile (``--compile-runs K``, 0 to skip): the simulator's kernels are compiled K times in a
fresh process on an empty numba cache (a temporary ``LMIHINF_CACHE_DIR``), then loaded once
from the filled cache; wall and CPU seconds of each (CPU time is less sensitive to the shared
machine's load), and the load average at each run.
Writes ``benchmarks/results/sim_speed.json``.

Usage::

    python benchmarks/sim_speed.py [--t-final 100] [--modes 4] [--methods LSODA compiled compiled@job]
        [--ref-t-final T] [--accuracy-t-final 5] [--compile-runs 2] [--rtol R] [--atol A] [--out FILE]
"""

import argparse
import json
import os
import pathlib
import time

import numpy as np


def _plain(x):
    """numpy scalars (e.g. solve_ivp's int32 counts) as Python numbers for json."""
    return x.item()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-final", type=float, default=100.0)
    ap.add_argument("--modes", type=int, default=4)
    ap.add_argument("--methods", nargs="+", default=["LSODA", "compiled", "compiled@job"],
                    help="simulate methods; the first is the reference of the ratios")
    ap.add_argument("--ref-t-final", type=float, default=None,
                    help="run the first method on this shorter horizon (its wall time scaled)")
    ap.add_argument("--accuracy-t-final", type=float, default=5.0,
                    help="horizon of the accuracy check against LSODA at rtol 1e-10 (0: skip)")
    ap.add_argument("--compile-runs", type=int, default=2,
                    help="cold compiles of the kernels, each in a fresh process on an empty cache (0: skip)")
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--atol", type=float, default=1e-7)
    ap.add_argument("--out", default=str(pathlib.Path(__file__).parent / "results" / "sim_speed.json"))
    args = ap.parse_args()

    import lmihinf
    from lmihinf.job import DEFAULT_WEIGHTS, THETA_STAR, _robot
    from lmihinf.models import paper_plant
    from lmihinf.sim import band_limited_noise, paper_initial_state, simulate

    t0 = time.perf_counter()
    robot_d, robot_s = _robot(2), _robot(args.modes)
    t_model = time.perf_counter() - t0
    K = lmihinf.hinfsyn(paper_plant(robot_d, theta0=THETA_STAR, weights=DEFAULT_WEIGHTS), method="riccati").K
    x = paper_initial_state(args.modes)
    n_calls = 200
    t0 = time.perf_counter()
    for _ in range(n_calls):
        robot_s.forward_dynamics(x, np.zeros(3))
    t_call = (time.perf_counter() - t0) / n_calls
    rows, first = [], None
    for i, spec in enumerate(args.methods):
        method, tol = _tolerances(spec, args)
        T = args.ref_t_final if (i == 0 and args.ref_t_final) else args.t_final
        cpu0 = time.thread_time()
        sim = simulate(robot_s, K, t_final=T, noise=band_limited_noise(args.t_final, seed=0), method=method, **tol)
        cpu = time.thread_time() - cpu0
        st = sim.stats
        compile_time = st.get("compile_time", 0.0)
        row = dict(method=spec, method_run=st["method"], t_final=T, modes=args.modes, wall_time=st["wall_time"],
                   wall_per_simulated_s=st["wall_time"] / T, target_wall_per_simulated_s=0.1,
                   # CPU seconds of this thread (the integration runs in it): less sensitive
                   # to the shared machine's load than the wall time
                   cpu_time=cpu, loadavg_1min=os.getloadavg()[0],
                   compile_time=compile_time, wall_time_excluding_compile=st["wall_time"] - compile_time,
                   **{k: st[k] for k in ("integrator", "nfev", "njev", "nlu", "segments", "steps", "rejected", "nexpm",
                                         "jacobian", "jac_age", "rtol", "atol", "rate_atol")
                                      if k in st},
                   forward_dynamics_us=t_call * 1e6,
                   # the Python forward_dynamics; the compiled path evaluates its own kernel
                   fraction_in_forward_dynamics=None if st["method"] == "compiled" else st["nfev"] * t_call / st["wall_time"],
                   diverged=sim.diverged, rms_error=sim.rms_error().tolist())
        if first is None:
            first = sim
        else:
            n = min(sim.t.size, first.t.size)
            row["max_abs_theta_diff_to_first"] = float(np.abs(sim.theta[:n] - first.theta[:n]).max())
            row["max_abs_q_diff_to_first"] = float(np.abs(sim.q[:n] - first.q[:n]).max())
            row["wall_ratio_to_first"] = row["wall_per_simulated_s"] / rows[0]["wall_per_simulated_s"]
            row["wall_ratio_to_first_excluding_compile"] = (row["wall_time_excluding_compile"] / T) / (
                rows[0]["wall_time_excluding_compile"] / rows[0]["t_final"])
            row["ratio_scaled_from_shorter_horizon"] = T != rows[0]["t_final"]
        rows.append(row)
        print(json.dumps(row, default=_plain), flush=True)
    accuracy = None
    if args.accuracy_t_final > 0:
        Ta = args.accuracy_t_final
        kw = dict(t_final=Ta, noise=band_limited_noise(args.t_final, seed=0))
        ref = simulate(robot_s, K, method="LSODA", rtol=1e-10, atol=1e-12, **kw)
        accuracy = dict(t_final=Ta, reference="LSODA rtol 1e-10 atol 1e-12", reference_wall_time=ref.stats["wall_time"],
                        runs=[])
        for spec in args.methods:
            method, tol = _tolerances(spec, args)
            sim = simulate(robot_s, K, method=method, **tol, **kw)
            accuracy["runs"].append(dict(method=spec, **tol, steps=sim.stats.get("steps"), max_abs_theta_error=float(np.abs(sim.theta - ref.theta).max()),
                                         max_abs_q_error=float(np.abs(sim.q - ref.q).max()),
                                         wall_time=sim.stats["wall_time"]))
        print(json.dumps(accuracy, default=_plain), flush=True)
    compile_ = _compile_runs(args.compile_runs) if args.compile_runs > 0 else None
    if compile_ is not None:
        print(json.dumps(compile_), flush=True)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # the shared machine's load (1, 5, 15 min) when the runs ended: absolute times scale with it
    out.write_text(json.dumps(dict(model_load_s=t_model, runs=rows, accuracy=accuracy, compile=compile_,
                                   loadavg_1_5_15min=list(os.getloadavg())), indent=1, default=_plain)
                   + "\n", encoding="utf-8")


def _compile_once(cache):
    """Wall and CPU seconds of one child process compiling (or loading) the kernels."""
    import resource
    import subprocess
    import sys

    env = dict(os.environ, LMIHINF_CACHE_DIR=str(cache))
    env.pop("NUMBA_CACHE_DIR", None)
    code = (f"import sys; sys.path.insert(0, {str(pathlib.Path(__file__).resolve().parents[1])!r}); "
            "import time; from lmihinf.sim._compiled_setup import compile_kernels; c0 = time.process_time(); "
            "s = compile_kernels(); print(s, time.process_time() - c0)")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    wall, cpu = (float(v) for v in done.stdout.split()[-2:])
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return dict(wall_s=wall, cpu_s=cpu, process_cpu_s=after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime,
                loadavg_1min=os.getloadavg()[0])


def _compile_runs(k):
    """``k`` cold compiles (each on an empty cache) and one load from the filled cache.

    The kernels are those of every robot (their types do not depend on it; the warm-up
    compiles them with a stand-in chain)."""
    import shutil
    import tempfile

    cold = []
    for _ in range(k):
        cache = pathlib.Path(tempfile.mkdtemp(prefix="lmihinf-compile-"))
        try:
            cold.append(_compile_once(cache))
            warm = _compile_once(cache)
        finally:
            shutil.rmtree(cache, ignore_errors=True)
    return dict(cold=cold, warm_last=warm, cold_cpu_min_s=min(c["cpu_s"] for c in cold),
                cold_wall_min_s=min(c["wall_s"] for c in cold))


def _tolerances(spec, args):
    """``(method, simulate's tolerance keywords)``: ``"method"`` at ``--rtol/--atol``, or
    ``"method@job"`` at the job's tolerances (:data:`lmihinf.job.SIM_TOLERANCES`)."""
    from lmihinf.job import SIM_TOLERANCES

    method, _, tol = spec.partition("@")
    if tol not in ("", "job"):
        raise SystemExit(f"--methods: {spec!r}: expected METHOD or METHOD@job")
    return (method, dict(SIM_TOLERANCES)) if tol == "job" else (method, dict(rtol=args.rtol, atol=args.atol))


if __name__ == "__main__":
    main()
