"""The main job's fixed costs outside its phases: the imports on its path and the exit.

1. Imports: each of the job's heavy dependencies imported in a fresh interpreter, in the
   order the job meets them (``numpy`` + ``scipy.linalg``; ``lmihinf.cli``; ``control``,
   which the first design needs for its controller's ``control.StateSpace``, and what
   python-control imports itself, ``scipy.signal`` and ``matplotlib.pyplot``, timed
   before it so that ``control`` alone is the rest; ``cvxpy``), ``--import-runs``
   interpreters, median per module.
2. The exit, what the console script's ``gc.freeze()`` saves:

``lmihinf.cli.console_main`` (the ``lmihinf`` console script, ``python -m lmihinf``) runs
``lmihinf.cli.main`` and then freezes the garbage collector's objects, so that the
interpreter's exit does not traverse them. This script runs the warm main job (the
derived models and numba's code already cached) alternately both ways, in one run:

- ``frozen``: ``python -m lmihinf manipulator --out DIR`` (``console_main``);
- ``plain``: ``python -c "...; sys.exit(lmihinf.cli.main([...]))"`` (the same job, no freeze).

For each run the process wall time and the job's own ``report["times"]["total"]`` are
recorded; ``overhead = wall - total`` is the interpreter's start, the imports before the
job and its exit. A first, unrecorded run fills the caches.

Writes ``results/cli_overhead.json``::

    {"machine": {...}, "date": "...Z", "config": {"pairs": N, "import_runs": M, "cache": ...},
     "imports": {"runs": [{module: seconds, ...}, ...], "median": {module: seconds}},
     "rows": [{"pair", "variant", "wall", "total", "overhead"}, ...],
     "summary": {"overhead_frozen_median", "overhead_plain_median",
                 "saved_median" (plain - frozen, per pair, median), "wall_ratio_median",
                 "import_<module>_median", ...}}

Usage::

    python benchmarks/cli_overhead.py --pairs 3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _runner  # noqa: E402

RESULTS = HERE / "results"
# the job's order: what is imported first is timed without what follows
IMPORTS = ("numpy, scipy.linalg", "lmihinf.cli", "scipy.signal", "matplotlib.pyplot", "control", "cvxpy")
_TIMER = ("import json, time; out = {{}}\n"
          "for m in {mods!r}:\n"
          "    t = time.perf_counter(); exec('import ' + m); out[m] = time.perf_counter() - t\n"
          "print(json.dumps(out))")
PLAIN = ("import sys; from lmihinf.cli import main; "
         "sys.exit(main(['manipulator', '--out', sys.argv[1], '--quiet']))")


def _command(variant, out):
    if variant == "frozen":
        return [sys.executable, "-m", "lmihinf", "manipulator", "--out", str(out), "--quiet"]
    return [sys.executable, "-c", PLAIN, str(out)]


def _run(variant, out, env):
    t0 = time.perf_counter()
    subprocess.run(_command(variant, out), env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    total = json.loads((out / "report.json").read_text())["times"]["total"]
    return dict(variant=variant, wall=wall, total=total, overhead=wall - total)


def import_times(runs, env):
    """``runs`` fresh interpreters importing :data:`IMPORTS` in order: ``(runs, medians)``."""
    out = []
    for _ in range(runs):
        proc = subprocess.run([sys.executable, "-c", _TIMER.format(mods=IMPORTS)], env=env, check=True,
                              capture_output=True, text=True)
        out.append(json.loads(proc.stdout.strip().splitlines()[-1]))
    return out, {m: statistics.median(r[m] for r in out) for m in IMPORTS}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--import-runs", type=int, default=5)
    ap.add_argument("--cache", type=Path, default=None,
                    help="LMIHINF_CACHE_DIR of the runs (default: a new temporary directory)")
    ap.add_argument("--out", type=Path, default=RESULTS / "cli_overhead.json")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cache = args.cache or tmp / "cache"
        env = dict(os.environ, LMIHINF_CACHE_DIR=str(cache), MPLBACKEND="Agg")
        runs, medians = import_times(args.import_runs, env)
        print("  imports (median of %d): %s" % (args.import_runs, ", ".join(f"{m} {v:.2f} s" for m, v in medians.items())),
              file=sys.stderr, flush=True)
        _run("frozen", tmp / "fill", env)   # fills the caches: every recorded run is warm
        rows = []
        for pair in range(args.pairs):
            # alternate the order so that a drift of the machine's speed favours neither
            order = ("frozen", "plain") if pair % 2 == 0 else ("plain", "frozen")
            for variant in order:
                row = dict(pair=pair, **_run(variant, tmp / f"{variant}{pair}", env))
                rows.append(row)
                print(f"  pair {pair} {variant:6s}: wall {row['wall']:.2f} s, job {row['total']:.2f} s, "
                      f"outside the job {row['overhead']:.2f} s", file=sys.stderr, flush=True)
    by = {(r["pair"], r["variant"]): r for r in rows}
    pairs = range(args.pairs)
    summary = dict(
        overhead_frozen_median=statistics.median(by[p, "frozen"]["overhead"] for p in pairs),
        overhead_plain_median=statistics.median(by[p, "plain"]["overhead"] for p in pairs),
        saved_median=statistics.median(by[p, "plain"]["overhead"] - by[p, "frozen"]["overhead"] for p in pairs),
        wall_ratio_median=statistics.median(by[p, "frozen"]["wall"] / by[p, "plain"]["wall"] for p in pairs),
        **{f"import_{m.split(',')[0]}_median": v for m, v in medians.items()})
    _runner.write_json(args.out, {"machine": _runner.machine_info(), "date": _runner.utc_now(),
                                  "config": {"pairs": args.pairs, "import_runs": args.import_runs,
                                             "cache": "given" if args.cache else "fresh"},
                                  "imports": {"runs": runs, "median": medians}, "rows": rows, "summary": summary})
    print(json.dumps(summary, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
