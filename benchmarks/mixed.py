"""Cost of the multi-objective LMI against the plain H-infinity LMI on the paper plant.

Usage: ``python benchmarks/mixed.py [--out benchmarks/results/mixed.json]``.

One run, side by side, on the paper's plant (2-mode design model, DEFAULT_WEIGHTS):
``lmihinf.hinfsyn(P, method="lmi")`` (the plain H-infinity LMI), ``mixed_syn`` with the
H-infinity objective only, and ``mixed_syn`` with the H-infinity objective and the
region ``Sector(0.1) & Disk(0, R)`` (R = 2e3 rad/s). Target (issue 15): the mixed
design costs at most 3x the plain one. Wall-clock seconds, after one untimed warm-up call; run with
``OPENBLAS_NUM_THREADS=1`` on a shared machine (the numbers are noisy, the ratio less so).
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _runner import machine_info, utc_now, write_json  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "mixed.json"))
    ap.add_argument("--radius", type=float, default=2e3)
    args = ap.parse_args(argv)
    import lmihinf
    from lmihinf import regions as R
    from lmihinf.job import DEFAULT_WEIGHTS, _robot
    from lmihinf.lmi._mixed import mixed_syn
    from lmihinf.models import paper_plant

    warnings.simplefilter("ignore", lmihinf.NumericalWarning)
    P = paper_plant(_robot(2), weights=DEFAULT_WEIGHTS)
    # one untimed call first: the first call of a process also pays the lazy imports and
    # cvxpy's first compilation, which would inflate the baseline
    lmihinf.hinfsyn(P, method="lmi")
    rows = {}
    for name, fn in [
        ("hinfsyn_lmi", lambda: lmihinf.hinfsyn(P, method="lmi")),
        ("mixed_hinf_only", lambda: mixed_syn(P).as_hinf_result()),
        ("mixed_hinf_region", lambda: mixed_syn(P, hinf=(None, None),
                                                  region=R.Sector(0.1) & R.Disk(0.0, args.radius)).as_hinf_result()),
    ]:
        t0 = time.perf_counter()
        res = fn()
        dt = time.perf_counter() - t0
        rows[name] = dict(seconds=dt, gamma=float(res.gamma), gamma_opt=float(res.gamma_opt),
                          verified=bool(res.verification.passed),
                          solves=[dict(phase=s.get("phase"), status=s.get("status"), iterations=s.get("iterations"),
                                       build=s.get("build"), solve=s.get("solve")) for s in res.stats.get("solves", [])])
        print(f"{name}: {dt:.1f} s, gamma {res.gamma:.6g}", flush=True)
    base = rows["hinfsyn_lmi"]["seconds"]
    out = dict(created=utc_now(), machine=machine_info(), plant=dict(nx=P.nx, nw=P.nw, nz=P.nz, nu=P.nu, ny=P.ny),
               region=f"Sector(0.1) & Disk(0, {args.radius:g})", results=rows,
               ratio_hinf_only=rows["mixed_hinf_only"]["seconds"] / base,
               ratio_hinf_region=rows["mixed_hinf_region"]["seconds"] / base, target_ratio=3.0)
    write_json(args.out, out)
    print(f"ratios: hinf only {out['ratio_hinf_only']:.2f}, with region {out['ratio_hinf_region']:.2f}")


if __name__ == "__main__":
    main()
