"""README command 1 as a new user runs it: a fresh venv, ``pip install``, the job cold and warm.

Steps, each timed (one run, side by side):

1. ``git clone`` of the repository at ``--rev`` (default ``HEAD``) into a temporary
   directory -- the user's fresh clone (uncommitted changes are not measured);
2. ``python -m venv`` and ``pip install ".[plots]"`` from the clone with an empty pip
   cache (``PIP_CACHE_DIR`` a new directory: a fresh machine; ``--no-pip-cache`` turns
   the cache off, so that the build environment's numba is downloaded twice): the
   install, including the wheel build that compiles the simulator's kernels
   (``lmihinf/sim/_seed.py``);
3. ``lmihinf manipulator --out DIR`` with an empty ``LMIHINF_CACHE_DIR``, no
   ``NUMBA_CACHE_DIR`` and an empty ``MPLCONFIGDIR`` (matplotlib's font cache)
   (``job_cold``), then at once again with the caches it filled (``job_warm``). Each
   job's phases come from its ``report.json`` ``times``; ``integrator`` is what the
   report says ran.
4. ``--pairs`` - 1 more such (cold, warm) pairs in the same venv, each cold job with new
   empty caches (what a first run depends on: the venv itself is not changed by a run).
   On this shared machine the same job's simulation phase took 11.5 s and 14.9 s in two
   runs minutes apart (``results/quickstart.json`` of 25af316 against its warm run), so
   one pair's ratio measures the machine as much as the job: the ratio reported is the
   median over the pairs, each pair measured back to back, beside the first pair's.

``summary["job cold / warm"]`` is issue 17's ratio (target <= 1.25), the median over the
pairs; ``summary["command 1 [s]"]`` is the user's whole wait (install + the first cold
job). ``benchmarks/manipulator.py``
measures the same job from a source tree (no wheel, so no precompiled kernels: its
cold job compiles).

Writes ``results/quickstart.json``.

Usage::

    python benchmarks/quickstart.py
    python benchmarks/quickstart.py --rev HEAD~1 --pairs 1 --out /tmp/quickstart.json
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

ROOT = HERE.parent


def _timed(cmd, cwd, env, log):
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    seconds = time.perf_counter() - t0
    log(f"{seconds:7.1f} s  {' '.join(map(str, cmd))[:100]}  (exit {proc.returncode})")
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd[0]} failed ({proc.returncode}): {proc.stderr.strip()[-2000:]}")
    return seconds, proc


def _job(venv, workdir, out, cache, log):
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    # matplotlib's font cache too starts empty (a new user's), and persists to the warm run
    env.update(LMIHINF_CACHE_DIR=str(cache), MPLCONFIGDIR=str(Path(f"{cache}-matplotlib")),
               MPLBACKEND="Agg")
    seconds, proc = _timed([venv / "bin" / "lmihinf", "manipulator", "--out", out], workdir, env, log)
    report = json.loads((Path(workdir) / out / "report.json").read_text())
    warnings = [ln for ln in (proc.stdout + proc.stderr).splitlines() if "Warning" in ln]
    return dict(seconds=seconds, times=report.get("times", {}), integrator=_integrator(report),
                warnings=warnings)


def _integrator(report):
    return ((report.get("simulation") or {}).get("stats") or {}).get("method")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", default="HEAD", help="git revision of this repository to clone")
    ap.add_argument("--python", default=sys.executable, help="interpreter that creates the venv")
    ap.add_argument("--no-pip-cache", action="store_true", help="PIP_NO_CACHE_DIR=1 instead of an empty cache")
    ap.add_argument("--pairs", type=int, default=3, help="(cold, warm) job pairs (default 3)")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "quickstart.json")
    args = ap.parse_args(argv)
    if args.pairs < 1:
        ap.error("--pairs: expected an integer >= 1")
    lines = []

    def log(msg):
        print(msg, flush=True)
        lines.append(msg)

    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="lmihinf-quickstart-") as tmp:
        tmp = Path(tmp)
        clone = tmp / "lmihinf"
        env = dict(os.environ, **({"PIP_NO_CACHE_DIR": "1"} if args.no_pip_cache
                                  else {"PIP_CACHE_DIR": str(tmp / "pip-cache")}))
        env.pop("PYTHONPATH", None)
        t_clone, _ = _timed(["git", "clone", "-q", str(ROOT), clone], tmp, env, log)
        _timed(["git", "checkout", "-q", args.rev], clone, env, log)
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=clone, capture_output=True,
                             text=True).stdout.strip()
        t_venv, _ = _timed([args.python, "-m", "venv", ".venv"], clone, env, log)
        venv = clone / ".venv"
        t_pip, pip = _timed([venv / "bin" / "pip", "install", "-v", ".[plots]"], clone, env, log)
        seed_line = next((ln.strip() for ln in (pip.stdout + pip.stderr).splitlines()
                          if "lmihinf: simulator kernels" in ln), None)
        pairs = []
        for k in range(args.pairs):
            cache = tmp / f"cache-{k}"   # new, empty: a first run's caches
            cold = _job(venv, clone, f"out-{k}-cold", cache, log)
            warm = _job(venv, clone, f"out-{k}-warm", cache, log)
            pairs.append(dict(cold=cold, warm=warm, ratio=cold["seconds"] / warm["seconds"]))
    cold, warm = pairs[0]["cold"], pairs[0]["warm"]
    ratios = [p["ratio"] for p in pairs]
    summary = {"install (venv + pip) [s]": t_venv + t_pip, "job cold [s]": cold["seconds"],
               "job warm [s]": warm["seconds"], "job cold / warm": statistics.median(ratios),
               "job cold / warm, first pair": ratios[0], "job cold / warm, each pair": ratios,
               "job warm, median [s]": statistics.median(p["warm"]["seconds"] for p in pairs),
               "pairs": len(pairs), "command 1 [s]": t_venv + t_pip + cold["seconds"],
               "integrator (cold job)": cold["integrator"], "kernels built with the wheel": seed_line}
    data = dict(machine=_runner.machine_info(), date=_runner.utc_now(), loadavg_at_start=list(load0),
                config=dict(rev=rev, python=args.python, pip_cache="off" if args.no_pip_cache else "empty"),
                summary=summary,
                rows=[dict(step="clone", seconds=t_clone), dict(step="venv", seconds=t_venv),
                      dict(step="pip install", seconds=t_pip, seed=seed_line),
                      dict(step="job_cold", **cold), dict(step="job_warm", **warm)]
                + [dict(step=f"job_{kind}_{k + 1}", **p[kind]) for k, p in enumerate(pairs[1:], 1)
                   for kind in ("cold", "warm")])
    _runner.write_json(args.out, _runner.jsonable(data))
    log(json.dumps(summary, indent=1))
    log(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
