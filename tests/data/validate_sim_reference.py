"""Check the compiled cases of ``sim_reference.npz`` against an independent reference.

When a change of the compiled kernels legitimately moves their step sequence (round-off of
a different instruction order decides an accept or a step size differently, and the
trajectory then differs at the integration tolerance), the fixture is re-recorded only
after this check: every compiled case is simulated by LSODA (``solve_ivp``, independent
of the compiled kernels) at rtol 1e-10, atol 1e-12, and the recorded trajectories and
those of the code under test are both compared with it. The new outputs must be as
accurate as the recorded ones (within ``ALLOWED_RATIO``) -- then the difference between
them is integration error, not a bug. Usage::

    python tests/data/validate_sim_reference.py [--write]

prints the errors as JSON into ``sim_reference_validation.json`` and, with ``--write``
(and only when every case passes), re-records the compiled cases in ``sim_reference.npz``
(the LSODA cases are kept: they do not depend on the compiled kernels).
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import make_sim_reference as ref  # noqa: E402

from lmihinf.models import MacroMicroManipulator  # noqa: E402
from lmihinf.sim import band_limited_noise, simulate  # noqa: E402

#: the new outputs may be this much less accurate than the recorded ones (both are at the
#: integration tolerance; a bug would show as orders of magnitude)
ALLOWED_RATIO = 2.0
TIGHT = dict(rtol=1e-10, atol=1e-12)


def _tight(n_modes, dt, t_final):
    from test_sim import pd_controller

    noise = band_limited_noise(t_final, seed=11, n_channels=3)
    return simulate(MacroMicroManipulator(n_modes=n_modes), pd_controller(dt), t_final=t_final, noise=noise,
                    method="LSODA", **TIGHT)


def main(write=False):
    sys.path.insert(0, str(HERE.parent))
    with np.load(HERE / "sim_reference.npz") as f:
        recorded = {k: f[k] for k in f.files}
    report = dict(reference=f"LSODA rtol {TIGHT['rtol']:g} atol {TIGHT['atol']:g}", allowed_ratio=ALLOWED_RATIO,
                  git=subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                     cwd=HERE).stdout.strip(), cases={})
    new = {}
    ok = True
    for name, n_modes, dt, method, t_final in ref.CASES:
        if method != "compiled":
            continue
        tight = _tight(n_modes, dt, t_final)
        sim = ref.run_case(n_modes, dt, method, t_final)
        row = {}
        for f in ("theta", "q", "dtheta", "dq", "tau"):
            err_old = float(np.abs(recorded[f"{name}/{f}"] - getattr(tight, f)).max())
            err_new = float(np.abs(getattr(sim, f) - getattr(tight, f)).max())
            row[f] = dict(recorded=err_old, new=err_new,
                          new_vs_recorded=float(np.abs(getattr(sim, f) - recorded[f"{name}/{f}"]).max()))
            ok &= err_new <= ALLOWED_RATIO * err_old
        row["counts_recorded"] = {c: int(recorded[f"{name}/stats_{c}"]) for c in ref.COUNTS}
        row["counts_new"] = {c: int(sim.stats[c]) for c in ref.COUNTS}
        report["cases"][name] = row
        for f in ref.FIELDS:
            new[f"{name}/{f}"] = getattr(sim, f)
        for c in ref.COUNTS:
            new[f"{name}/stats_{c}"] = np.asarray(sim.stats[c])
    report["passed"] = bool(ok)
    (HERE / "sim_reference_validation.json").write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(report, indent=1))
    if write and ok:
        np.savez_compressed(HERE / "sim_reference.npz", **dict(recorded, **new))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(write="--write" in sys.argv[1:]))
