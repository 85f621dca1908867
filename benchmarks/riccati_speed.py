"""Speed of ``hinfsyn(method="riccati")`` against python-control's ``hinfsyn`` (SB10AD).

Both tools run in the same invocation, on the same plants, each call in a forked child
process with a time limit (SB10AD can loop forever): the continuous regular examples of
``lmihinf.examples`` and seeded random regular plants (``lmihinf.examples.random_plant``)
of n = 4 ... 64 states with ``nu = ny = max(2, n // 4)`` controls and measurements and
``nw = nz = nu + 2``. The channels grow with n because the generator makes about half of
the modes unstable: with 2 controls for 34 unstable modes (n = 64) the H2 Riccati solution
already has norm 1e15 and no double-precision Riccati code solves it (scipy's CARE
residual is 0.12), which would measure nothing about either tool.

A call that exceeds the time limit is recorded with ``status_* = "timeout"`` and its time
as the limit, so a ratio against a timed-out python-control call is an upper bound.

Timed: the whole call. For lmihinf that includes the assumption check and the built-in
verification of the controller (``hinfnorm`` of the closed loop); python-control verifies
nothing. ``t_riccati_synthesis`` is the lmihinf time without the verification phase.
Calls under 0.5 s are repeated (3 runs, median).

Accuracy: both tools' gamma are compared with SB10AD run separately (untimed) with its
bisection and ``gtol = 1e-13`` (``gamma_ref``); each controller is verified the same way
(``_tools.verify``: closed-loop stability and ``lmihinf.hinfnorm``).

Output: a table on stdout and ``results/riccati_speed.json``::

    {"machine": {...}, "date": "...Z",
     "rows": [{"case", "source", "n", "nw", "nu", "nz", "ny",
               "t_riccati", "t_riccati_synthesis", "t_control",      # seconds
               "ratio", "ratio_synthesis",                          # t_riccati / t_control
               "gamma_riccati", "gamma_control", "gamma_ref",         # optimal gamma
               "relerr_riccati", "relerr_control",                    # |gamma - ref| / ref
               "achieved_riccati", "achieved_control",                # verified closed-loop norm
               "verified_riccati", "verified_control",
               "status_riccati", "status_control",                    # ok | error | timeout
               "gamma_iterations"}, ...],
     "summary": {"cases", "compared", "median_ratio", "max_ratio", "median_ratio_synthesis",
                 "target_ratio", "meets_target", "median_relerr_riccati",
                 "median_relerr_control", "verified_riccati", "verified_control"}}

Usage::

    python benchmarks/riccati_speed.py                  # n = 4 8 12 16 24 32 48 64
    python benchmarks/riccati_speed.py --sizes 4 8 --timeout 60
"""

from __future__ import annotations

import os

# One BLAS thread: the plants are small (matrices <= 128 x 128, where threads do not pay),
# and on a shared 2-core machine OpenBLAS's spinning threads made a 96 x 96 Schur form 40x
# slower (0.5 s instead of 0.014 s) -- for both tools alike. Set before numpy loads.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _runner  # noqa: E402
import _tools  # noqa: E402

RESULTS = HERE / "results"
SIZES = (4, 8, 12, 16, 24, 32, 48, 64)
EXAMPLES = ("sb10fd", "sp211", "sgc97_ex7", "pc_hinfsyn")
SEED = 20240607
TARGET_RATIO = 0.2
REPEAT_BELOW = 0.5  # seconds; shorter calls are repeated for a stable median


def plant(case):
    """The plant of a case name: an example key or ``random-n<N>``."""
    from lmihinf import examples as ex

    if case.startswith("random-n"):
        n = int(case[len("random-n"):])
        nu = max(2, n // 4)
        return ex.random_plant(n, nu + 2, nu, nu + 2, nu, rng=SEED, regular=True)
    return ex.EXAMPLES[case].plant()


def _timed(fn, P):
    """``fn(P)``, repeated when short: ``time`` (and ``t_synthesis``) the medians over the
    runs, each taken per run (the first run's phases alone against the median total had
    given sp211 a negative time without the verification)."""
    out = fn(P)
    if out["time"] < REPEAT_BELOW:
        runs = [out] + [fn(P) for _ in range(2)]
        for key in ("time", "t_synthesis"):
            if key in out:
                out[key] = statistics.median(r[key] for r in runs)
    return out


def task_riccati(case):
    """lmihinf Riccati synthesis (timed, with its verification phase separated)."""
    P = plant(case)

    def run(P):
        out = _tools.synth_lmihinf(P, "riccati")
        out["t_synthesis"] = out["time"] - out["stats"]["times"].get("verify", 0.0)
        return out

    out = _timed(run, P)
    out["gamma_iterations"] = out["stats"]["gamma_iterations"]
    out.pop("stats")
    return out


def task_control(case):
    """python-control hinfsyn (SB10AD, its default gamma scan), timed."""
    out = _timed(_tools.synth_control, plant(case))
    out.pop("stats")
    return out


def task_reference(case):
    """SB10AD with bisection and gtol = 1e-13: the accuracy reference (untimed)."""
    import slycot

    P = plant(case)
    ss = P.to_statespace()
    A, B, C, D = (np.asarray(M, float) for M in (ss.A, ss.B, ss.C, ss.D))
    g = slycot.sb10ad(P.nx, P.nw + P.nu, P.nz + P.ny, P.nu, P.ny, 1e8, A, B, C, D, job=1, gtol=1e-13)[0]
    return {"gamma_ref": float(g), "n": P.nx, "nw": P.nw, "nu": P.nu, "nz": P.nz, "ny": P.ny}


def _relerr(g, ref):
    if g is None or ref is None or not np.isfinite(g):
        return None
    return abs(g - ref) / ref if ref > 0 else abs(g - ref)


def run_case(case, timeout):
    ref = _runner.run(task_reference, (case,), timeout=timeout)
    ric = _runner.run(task_riccati, (case,), timeout=timeout)
    ctl = _runner.run(task_control, (case,), timeout=timeout)
    P = plant(case)
    row = {"case": case, "source": "random" if case.startswith("random") else "example",
           "n": P.nx, "nw": P.nw, "nu": P.nu, "nz": P.nz, "ny": P.ny,
           "status_riccati": ric["status"], "status_control": ctl["status"]}
    g_ref = ref["value"]["gamma_ref"] if ref["status"] == "ok" else None
    row["gamma_ref"] = g_ref
    for tag, out in (("riccati", ric), ("control", ctl)):
        v = out.get("value") if out["status"] == "ok" else None
        row[f"t_{tag}"] = v["time"] if v else (out["timeout"] if out["status"] == "timeout" else None)
        row[f"gamma_{tag}"] = v["gamma_opt"] if v else None
        row[f"achieved_{tag}"] = v["achieved"] if v else None
        row[f"verified_{tag}"] = bool(v["verified"]) if v else False
        row[f"relerr_{tag}"] = _relerr(row[f"gamma_{tag}"], g_ref)
        if out["status"] != "ok":
            row[f"error_{tag}"] = f"{out.get('error_class', out['status'])}: {str(out.get('error_message', ''))[:200]}"
    v = ric.get("value") or {}
    row["t_riccati_synthesis"] = v["t_synthesis"] if v else None
    row["gamma_iterations"] = v.get("gamma_iterations")
    ok = row["t_riccati"] is not None and row["t_control"]
    row["ratio"] = row["t_riccati"] / row["t_control"] if ok else None
    row["ratio_synthesis"] = row["t_riccati_synthesis"] / row["t_control"] if ok and v else None
    return row


def summarize(rows):
    comp = [r for r in rows if r["ratio"] is not None]
    ratios = [r["ratio"] for r in comp]
    med = statistics.median(ratios) if ratios else None

    def med_of(key):
        xs = [r[key] for r in rows if r.get(key) is not None]
        return statistics.median(xs) if xs else None

    def med_ratio(sel, key="ratio"):
        xs = [r[key] for r in comp if sel(r) and r.get(key) is not None]
        return statistics.median(xs) if xs else None

    # issue 18 item 5: the per-call overhead shows on the textbook plants (n <= 6), the
    # algorithms' cost on the large random ones (n >= 32)
    small = med_ratio(lambda r: r["source"] == "example" and r["n"] <= 6)
    return {"cases": len(rows), "compared": len(comp), "median_ratio": med,
            "median_ratio_small": small,
            "median_ratio_small_synthesis": med_ratio(lambda r: r["source"] == "example" and r["n"] <= 6,
                                                      "ratio_synthesis"),
            "median_ratio_large": med_ratio(lambda r: r["n"] >= 32),
            "meets_target_small": bool(small is not None and small <= TARGET_RATIO),
            "max_ratio": max(ratios) if ratios else None,
            "median_ratio_synthesis": med_of("ratio_synthesis"),
            "target_ratio": TARGET_RATIO, "meets_target": bool(med is not None and med <= TARGET_RATIO),
            "median_relerr_riccati": med_of("relerr_riccati"), "median_relerr_control": med_of("relerr_control"),
            "verified_riccati": sum(r["verified_riccati"] for r in rows),
            "verified_control": sum(r["verified_control"] for r in rows)}


def _f(x, fmt):
    return "-" if x is None else format(x, fmt)


def print_table(rows, summary):
    head = (f"{'case':14s} {'n':>3s} {'t_ric[s]':>9s} {'t_pc[s]':>9s} {'ratio':>7s} {'gamma_ric':>14s} "
            f"{'relerr_ric':>10s} {'relerr_pc':>10s} {'ver ric/pc':>10s}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['case']:14s} {r['n']:3d} {_f(r['t_riccati'], '9.4f')} {_f(r['t_control'], '9.4f')} "
              f"{_f(r['ratio'], '7.4f')} {_f(r['gamma_riccati'], '14.10g')} {_f(r['relerr_riccati'], '10.1e')} "
              f"{_f(r['relerr_control'], '10.1e')} {('yes' if r['verified_riccati'] else 'NO'):>5s}/"
              f"{('yes' if r['verified_control'] else 'NO'):<4s}")
    s = summary
    print(f"\nmedian ratio t_riccati / t_python-control = {_f(s['median_ratio'], '.4f')} "
          f"(target <= {TARGET_RATIO}; max {_f(s['max_ratio'], '.4f')}; without verification "
          f"{_f(s['median_ratio_synthesis'], '.4f')}), {s['compared']} of {s['cases']} cases compared")
    print(f"textbook plants (n <= 6): median ratio {_f(s['median_ratio_small'], '.4f')} (without "
          f"verification {_f(s['median_ratio_small_synthesis'], '.4f')}); large plants (n >= 32): "
          f"{_f(s['median_ratio_large'], '.4f')}")
    print(f"median |gamma - gamma_ref| / gamma_ref: riccati {_f(s['median_relerr_riccati'], '.1e')}, "
          f"python-control {_f(s['median_relerr_control'], '.1e')}; verified controllers: riccati "
          f"{s['verified_riccati']}, python-control {s['verified_control']} of {s['cases']}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--no-examples", action="store_true")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds per call (SB10AD can hang)")
    ap.add_argument("--out", type=Path, default=RESULTS / "riccati_speed.json")
    args = ap.parse_args(argv)
    _tools.preload()
    cases = ([] if args.no_examples else list(EXAMPLES)) + [f"random-n{n}" for n in args.sizes]
    rows = []
    for case in cases:
        rows.append(run_case(case, args.timeout))
        r = rows[-1]
        print(f"  {case}: riccati {_f(r['t_riccati'], '.4f')} s, python-control {_f(r['t_control'], '.4f')} s",
              file=sys.stderr, flush=True)
    summary = summarize(rows)
    print_table(rows, summary)
    _runner.write_json(args.out, {"machine": _runner.machine_info(), "date": _runner.utc_now(),
                                  "rows": rows, "summary": summary})
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
