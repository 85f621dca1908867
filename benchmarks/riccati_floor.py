"""How far fewer exact evaluations could take the Riccati method on the textbook plants.

Issue 18 item 5 asks for a median time ratio <= 0.2 against python-control's ``hinfsyn``
on the textbook plants. The verification's ``hinfnorm`` evaluates ``sigma_max`` with
twice-precision refinement where the plain solve's error bound is above
``lmihinf._freqresp._PLAIN_RTOL``; this script measures, in one process and side by side
(``--calls`` calls each, median), ``hinfsyn(P, method="riccati")`` as it is, python-control's
``hinfsyn``, and ``hinfsyn`` with ``_PLAIN_RTOL`` raised to 1e-9 so that every value is the
plain one -- an experiment, not a valid norm: the lower limit of what removing exact
evaluations could give.

Writes ``results/riccati_floor.json``::

    {"machine": {...}, "date": "...Z", "config": {"calls", "plain_rtol_experiment"},
     "rows": [{"case", "n", "t_riccati", "t_riccati_plain", "t_control", "ratio", "ratio_plain",
               "verify", "verify_plain"}, ...],      # seconds; verify = the verification phase
     "summary": {"median_ratio", "median_ratio_plain", "target_ratio"}}

Usage::

    python benchmarks/riccati_floor.py --calls 40
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _runner  # noqa: E402  (first: it pins the BLAS threads before numpy loads)

RESULTS = HERE / "results"
EXAMPLES = ("sb10fd", "sp211", "sgc97_ex7", "pc_hinfsyn")   # those of riccati_speed.py
PLAIN_RTOL_EXPERIMENT = 1e-9


def _median_time(fn, calls):
    for _ in range(3):
        fn()
    ts = []
    for _ in range(calls):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=40)
    ap.add_argument("--out", type=Path, default=RESULTS / "riccati_floor.json")
    args = ap.parse_args(argv)
    import control

    import lmihinf._freqresp as fr
    from lmihinf import examples, hinfsyn

    exact_rtol = fr._PLAIN_RTOL
    rows = []
    for case in EXAMPLES:
        P = examples.EXAMPLES[case].plant()
        S = P.to_statespace()
        row = dict(case=case, n=P.nx)
        row["t_control"] = _median_time(lambda: control.hinfsyn(S, P.ny, P.nu), args.calls)
        for tag, rtol in (("", exact_rtol), ("_plain", PLAIN_RTOL_EXPERIMENT)):
            fr._PLAIN_RTOL = rtol
            try:
                row[f"t_riccati{tag}"] = _median_time(lambda: hinfsyn(P, method="riccati"), args.calls)
                row[f"verify{tag}"] = statistics.median(hinfsyn(P, method="riccati").stats["times"]["verify"]
                                                        for _ in range(5))
            finally:
                fr._PLAIN_RTOL = exact_rtol
            row[f"ratio{tag}"] = row[f"t_riccati{tag}"] / row["t_control"]
        rows.append(row)
        print(f"  {case}: ratio {row['ratio']:.3f}, without exact evaluations {row['ratio_plain']:.3f}",
              file=sys.stderr, flush=True)
    summary = dict(median_ratio=statistics.median(r["ratio"] for r in rows),
                   median_ratio_plain=statistics.median(r["ratio_plain"] for r in rows), target_ratio=0.2)
    _runner.write_json(args.out, {"machine": _runner.machine_info(), "date": _runner.utc_now(),
                                  "config": {"calls": args.calls, "plain_rtol_experiment": PLAIN_RTOL_EXPERIMENT},
                                  "rows": rows, "summary": summary})
    print(summary)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
