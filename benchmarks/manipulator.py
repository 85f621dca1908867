"""The main job's phases, timed one by one, with peak memory.

Each phase runs in a fresh interpreter (``spawn``), so its ``ru_maxrss`` is the peak
resident memory of that phase alone (plus the interpreter and imports, measured by the
``imports`` phase as a baseline):

- ``imports``: ``import lmihinf, lmihinf.models, lmihinf.sim`` (baseline memory)
- ``derivation_cold``: the symbolic derivation and code generation of the 2-mode design
  model and of the simulation model, with an empty cache (``LMIHINF_CACHE_DIR`` points to
  a new temporary directory)
- ``derivation_warm``: the same constructions again, from that cache
- ``synthesis``: the paper's plant with the default weights, ``hinfsyn`` by each method
  (and with the paper's unit weights)
- ``crosscheck``: ``lmihinf.crosscheck`` on the default plant
- ``compile_cold`` / ``compile_warm``: the simulator's numba kernels compiled into an
  empty cache, then loaded from it (``lmihinf.sim._compiled_setup.compile_kernels``)
- ``simulation``: the nonlinear closed loop over the paper's horizon with the LMI
  controller, at the job's tolerances (numba's code from the cache the ``compile_*``
  phases filled; the phase's ``compile_time`` is the load)
- ``job_cold`` / ``job_warm``: the whole ``lmihinf.job.run_manipulator`` (what
  ``lmihinf manipulator --out DIR`` runs) with empty caches (derived models and numba's
  code: both live under ``LMIHINF_CACHE_DIR``, see ``lmihinf.sim._jit_cache``) and,
  immediately after, with the caches it filled; each with its phases from the report's
  ``times`` (``compile_wait`` is how long the background simulation waited for the
  background compilation; ``simulation`` overlaps the paper-weights design). This is the
  job from a source tree (an editable install): no wheel, so no precompiled kernels
  (``lmihinf/sim/_seed.py``), and the cold job waits for the compile.
  ``benchmarks/quickstart.py`` measures the installed case, README command 1, against
  issue 17's target (cold / warm <= 1.25).

Writes ``results/manipulator.json``.

Usage::

    python benchmarks/manipulator.py
    python benchmarks/manipulator.py --t-final 20 --skip job_cold job_warm
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _runner  # noqa: E402  (first: it pins the BLAS threads before numpy loads)
import numpy as np  # noqa: E402

RESULTS = HERE / "results"
K_FILE = "controller_default_lmi.npz"
PHASES = ("imports", "derivation_cold", "derivation_warm", "synthesis", "crosscheck", "compile_cold",
          "compile_warm", "simulation", "job_cold", "job_warm")


def _use_cache(cache_dir):
    # set before lmihinf.models and numba are imported: both read the cache location from
    # the environment; without NUMBA_CACHE_DIR numba's cache goes under LMIHINF_CACHE_DIR
    os.environ["LMIHINF_CACHE_DIR"] = str(cache_dir)
    os.environ.pop("NUMBA_CACHE_DIR", None)


def phase_compile(cache_dir):
    """Compile (empty cache) or load (filled cache) the simulator's kernels (of any robot)."""
    _use_cache(cache_dir)
    t0 = time.perf_counter()
    from lmihinf.sim import _compiled_setup

    seconds = _compiled_setup.compile_kernels()
    out = {"time": time.perf_counter() - t0, "compile_time": seconds}
    out["cache_files"] = sum(1 for p in (Path(cache_dir) / "numba").rglob("*") if p.is_file())
    return out


def phase_imports(cache_dir):
    """Import the library, the model and the simulator."""
    _use_cache(cache_dir)
    t0 = time.perf_counter()
    import lmihinf  # noqa: F401
    import lmihinf.models  # noqa: F401
    import lmihinf.sim  # noqa: F401

    return {"time": time.perf_counter() - t0}


def phase_derivation(cache_dir, sim_modes):
    """Build the design model (2 modes) and the simulation model (``sim_modes`` modes)."""
    _use_cache(cache_dir)
    from lmihinf.models import MacroMicroManipulator

    out = {}
    for n_modes in sorted({2, sim_modes}):
        t0 = time.perf_counter()
        MacroMicroManipulator(n_modes=n_modes)
        out[f"time_{n_modes}_modes"] = time.perf_counter() - t0
    out["time"] = sum(out.values())
    out["cache_files"] = sum(1 for p in Path(cache_dir).rglob("*") if p.is_file())
    return out


def _plants():
    from lmihinf.job import DEFAULT_WEIGHTS, PAPER_WEIGHTS
    from lmihinf.models import MacroMicroManipulator, paper_plant

    robot = MacroMicroManipulator(n_modes=2)
    return robot, {"default": paper_plant(robot, weights=DEFAULT_WEIGHTS),
                   "paper_weights": paper_plant(robot, weights=PAPER_WEIGHTS)}


def phase_synthesis(cache_dir):
    """``hinfsyn`` by both methods on the default and the paper-weights plants."""
    _use_cache(cache_dir)
    import lmihinf

    _, plants = _plants()
    out = {"time": 0.0}
    for label, P in plants.items():
        out[f"{label}_plant"] = f"nx={P.nx} nw={P.nw} nu={P.nu} nz={P.nz} ny={P.ny}"
        for method in ("lmi", "riccati"):
            t0 = time.perf_counter()
            try:
                res = lmihinf.hinfsyn(P, method=method)
            except lmihinf.LmihinfError as exc:
                out[f"{label}_{method}"] = f"{type(exc).__name__}: {str(exc)[:200]}"
                continue
            dt = time.perf_counter() - t0
            out["time"] += dt
            out[f"{label}_{method}_time"] = dt
            out[f"{label}_{method}_gamma_opt"] = float(res.gamma_opt)
            out[f"{label}_{method}_gamma"] = float(res.gamma)
            out[f"{label}_{method}_verified"] = bool(res.verification.passed)
            if label == "default" and method == "lmi":  # the simulation phase reuses it
                np.savez(Path(cache_dir) / K_FILE, A=res.K.A, B=res.K.B, C=res.K.C, D=res.K.D)
            times = (res.stats or {}).get("times") or {}
            for k, v in times.items():
                if isinstance(v, (int, float)) and k != "total":
                    out[f"{label}_{method}_t_{k}"] = float(v)
    return out


def phase_crosscheck(cache_dir):
    """``lmihinf.crosscheck`` on the default plant."""
    _use_cache(cache_dir)
    import lmihinf

    _, plants = _plants()
    t0 = time.perf_counter()
    rep = lmihinf.crosscheck(plants["default"])
    out = {"time": time.perf_counter() - t0, "gap": rep.gap, "agree": bool(rep.agree),
           "consistent": rep.consistent}
    return out


def phase_simulation(cache_dir, sim_modes, t_final, seed):
    """Simulate the nonlinear closed loop with the default LMI controller.

    The controller is the one the ``synthesis`` phase saved (designed here if it did not).
    """
    _use_cache(cache_dir)
    import lmihinf
    from lmihinf.models import MacroMicroManipulator
    from lmihinf.job import SIM_TOLERANCES
    from lmihinf.sim import band_limited_noise, simulate

    saved = Path(cache_dir) / K_FILE
    if saved.exists():
        with np.load(saved) as k:
            import control

            K = control.ss(k["A"], k["B"], k["C"], k["D"])
    else:
        K = lmihinf.hinfsyn(_plants()[1]["default"], method="lmi").K
    robot = MacroMicroManipulator(n_modes=sim_modes)
    noise = band_limited_noise(t_final, seed=seed, n_channels=robot.n_joints)
    t0 = time.perf_counter()
    # at the job's tolerances: this phase is the job's simulation
    sim = simulate(robot, K, t_final=t_final, noise=noise, **SIM_TOLERANCES)
    out = {"time": time.perf_counter() - t0, "t_final": t_final, "sim_modes": sim_modes,
           "diverged": bool(sim.diverged)}
    out.update({k: v for k, v in (sim.stats or {}).items() if isinstance(v, (int, float, bool))})
    out["wall_per_simulated_s"] = out["time"] / t_final
    return out


def phase_job(cache_dir, sim_modes, t_final, seed):
    """The whole main job, as ``lmihinf manipulator --out DIR`` runs it."""
    _use_cache(cache_dir)
    t0 = time.perf_counter()
    from lmihinf.job import run_manipulator

    with tempfile.TemporaryDirectory() as out_dir:
        rep = run_manipulator(out_dir, t_final=t_final, sim_modes=sim_modes, seed=seed, progress=False)
    out = {"time": time.perf_counter() - t0}
    out.update({f"t_{k}": float(v) for k, v in rep.get("times", {}).items()})
    st = rep["simulation"]["stats"]
    out.update(integrator=st.get("method"), sim_compile_time=st.get("compile_time"), loadavg_1min=os.getloadavg()[0])
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-final", type=float, default=100.0, help="simulated time, s (default 100)")
    ap.add_argument("--sim-modes", type=int, default=4, help="modes of the simulated robot (default 4)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per phase (default 1800)")
    ap.add_argument("--skip", nargs="+", choices=PHASES, default=[])
    ap.add_argument("--out", type=Path, default=RESULTS / "manipulator.json")
    args = ap.parse_args(argv)
    if not args.t_final > 0:
        ap.error(f"--t-final: expected > 0, found {args.t_final}")

    rows = []
    load_start = list(os.getloadavg())
    with tempfile.TemporaryDirectory(prefix="lmihinf-cache-") as cache, \
            tempfile.TemporaryDirectory(prefix="lmihinf-cache-job-") as job_cache:
        plan = {
            "imports": (phase_imports, (cache,)),
            "derivation_cold": (phase_derivation, (cache, args.sim_modes)),
            "derivation_warm": (phase_derivation, (cache, args.sim_modes)),
            "synthesis": (phase_synthesis, (cache,)),
            "crosscheck": (phase_crosscheck, (cache,)),
            "compile_cold": (phase_compile, (cache,)),
            "compile_warm": (phase_compile, (cache,)),
            "simulation": (phase_simulation, (cache, args.sim_modes, args.t_final, args.seed)),
            "job_cold": (phase_job, (job_cache, args.sim_modes, args.t_final, args.seed)),
            "job_warm": (phase_job, (job_cache, args.sim_modes, args.t_final, args.seed)),
        }
        for phase in PHASES:
            if phase in args.skip:
                continue
            target, targs = plan[phase]
            out = _runner.run(target, targs, timeout=args.timeout, start_method="spawn")
            row = {"phase": phase, "status": out["status"], "time_s": float("nan"),
                   "peak_rss_MB": out.get("maxrss_kb", float("nan")) / 1024, "process_wall_s": out["wall"]}
            if out["status"] == "ok":
                row["time_s"] = out["value"].pop("time")
                row["details"] = out["value"]
            else:
                row["error"] = f"{out.get('error_class')}: {(out.get('error_message') or '')[:300]}"
            rows.append(row)
            print(f"{phase:16s} {row['status']:8s} {row['time_s']:8.3f} s  peak RSS {row['peak_rss_MB']:7.1f} MB "
                  f"{row.get('error', '')}", flush=True)
    by = {r["phase"]: r for r in rows}
    summary = {}
    for key, phase in (("derivation cold [s]", "derivation_cold"), ("derivation warm [s]", "derivation_warm"),
                       ("synthesis, both methods, both designs [s]", "synthesis"),
                       ("crosscheck [s]", "crosscheck"),
                       ("numba compile, empty cache [s]", "compile_cold"),
                       ("numba load, filled cache [s]", "compile_warm"),
                       (f"simulation of {args.t_final:g} s [s]", "simulation"),
                       ("whole job, cold cache [s]", "job_cold"), ("whole job, warm cache [s]", "job_warm")):
        if phase in by and by[phase]["status"] == "ok":
            summary[key] = by[phase]["time_s"]
    if "whole job, cold cache [s]" in summary and "whole job, warm cache [s]" in summary:
        summary["job cold / warm"] = summary["whole job, cold cache [s]"] / summary["whole job, warm cache [s]"]
    ok = [r["peak_rss_MB"] for r in rows if r["status"] == "ok"]
    if ok:
        summary["largest peak RSS of a phase [MB]"] = max(ok)
    data = {"machine": _runner.machine_info(), "date": _runner.utc_now(), "loadavg_at_start": load_start,
            "config": {"t_final": args.t_final, "sim_modes": args.sim_modes, "seed": args.seed},
            "summary": summary, "rows": rows}
    _runner.write_json(args.out, data)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
