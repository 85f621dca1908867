"""The manipulator with certified damping: one run of :func:`lmihinf.study.damping.damped_design`.

Usage: ``python benchmarks/damping.py`` -> ``benchmarks/results/damping.json`` and
``benchmarks/results/damping_polemap.png``. (The ``design_on_4_mode_model`` entry of the
committed json was recorded by hand from a separate run of ``largest_feasible_damping`` on a
4-mode design plant, which ended in ``SolverError`` at every level tried.) Designs with ``Sector(0.1) & Disk(0, 2e3)`` on the modal design
plant (2 modes), reports min damping / fastest pole of the paper-plant loop, the 2-mode
and the 4-mode robot loops next to the unconstrained design, then simulates the
nonlinear 4-mode robot for 20 s with the damped controller (job's tolerances, seed 0).
"""
import json
import time
import warnings
from pathlib import Path

warnings.simplefilter("ignore")
from lmihinf.study.damping import damped_design, plot_pole_map, region_for
from lmihinf.job import _robot, _sim_metrics, SIM_TOLERANCES
from lmihinf.sim import band_limited_noise, simulate
t0 = time.time()
d = damped_design(min_damping=0.1, max_pole_speed=2e3)
out = dict(seconds=time.time() - t0, min_damping_used=d["min_damping_used"], requested_feasible=d["requested_feasible"],
           gamma_unconstrained=float(d["unconstrained"].gamma), gamma_damped=float(d["damped"].objectives["hinf"]["value"]),
           gamma_damped_bound=float(d["damped"].objectives["hinf"]["bound"]), region=d["damped"].objectives["region"]["name"],
           region_value=float(d["damped"].objectives["region"]["value"]))
for k, loops in d["loops"].items():
    out[k] = {m: dict(min_damping=v["min_damping"], fastest=v["fastest"], stable=v["stable"]) for m, v in loops.items()}
print(json.dumps(out, indent=1), flush=True)
reg = region_for(0.1, 2e3)
plot_pole_map({"unconstrained": d["loops"]["unconstrained"]["design_closed_loop"]["poles"],
               "damped": d["loops"]["damped"]["design_closed_loop"]["poles"]}, reg, str(Path(__file__).resolve().parent / "results" / "damping_polemap.png"), extent=2.5e3)
rob = _robot(4)
t1 = time.time()
noise = band_limited_noise(20.0, seed=0, n_channels=rob.n_joints)
sim = simulate(rob, d["damped"].K, t_final=20.0, noise=noise, method="auto", **SIM_TOLERANCES)
m = _sim_metrics(sim, 10.0)
out["sim_20s"] = dict(seconds=time.time() - t1, diverged=m["diverged"], rms_error=m["rms_error"], max_abs_q_second_half=m["max_abs_q_second_half"],
                      peak_torque=m["peak_torque"], rms_torque=m["rms_torque"], stats=m["stats"])
print(json.dumps(out["sim_20s"], indent=1, default=str))
out["date"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
try:
    import subprocess
    out["git"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent).stdout.strip() or None
except OSError:
    out["git"] = None
previous = Path(__file__).resolve().parent / "results" / "damping.json"
if previous.exists():  # keep the hand-recorded 4-mode entry (see the module docstring)
    out.setdefault("design_on_4_mode_model", json.loads(previous.read_text()).get("design_on_4_mode_model"))
previous.write_text(json.dumps(out, indent=1, default=str))
