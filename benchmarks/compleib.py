"""COMPleib benchmark: lmihinf (LMI, Riccati) against python-control's hinfsyn.

For every COMPleib plant (``nx <= 60`` by default), three tools run, each in a child
process with a wall-clock limit (SLICOT SB10AD, behind ``control.hinfsyn``, can loop
forever on singular plants):

- ``lmi``: ``lmihinf.hinfsyn(P, method="lmi")``
- ``riccati``: ``lmihinf.hinfsyn(P, method="riccati")``
- ``control``: ``control.hinfsyn(P, nmeas, ncon)``

Every returned controller is verified the same way (closed-loop stability and
``lmihinf.hinfnorm`` of ``P.lft(K)``, see ``_tools.py``), whatever the tool claims. The
assumption report (``lmihinf.check_assumptions``) is recorded per plant.

Results go to ``benchmarks/results/compleib.json`` (per plant and tool) and
``compleib.md`` (a table and the summary). The JSON file doubles as the cache: a re-run
skips (plant, tool) pairs already recorded, so an interrupted run loses at most the task
in flight; ``--fresh`` starts over, ``--retry`` re-runs what did not succeed.

Usage::

    python benchmarks/compleib.py                 # nx <= 60, resumes from the cache
    python benchmarks/compleib.py --fresh         # full re-run
    python benchmarks/compleib.py --quick         # 6 small plants -> compleib_quick.json
    python benchmarks/compleib.py --only AC1 HE1 --tools lmi riccati
    python benchmarks/compleib.py --redo lmi       # re-run one tool, keep the others
    python benchmarks/compleib.py --redo lmi riccati control --keep-timeouts
    python benchmarks/compleib.py --all --timeout 300
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _runner  # noqa: E402  (first: it pins the BLAS threads before numpy loads)
import _compleib  # noqa: E402
import _tools  # noqa: E402

RESULTS = HERE / "results"
TOOLS = ("lmi", "riccati", "control")
TOOL_LABEL = {"lmi": "lmihinf LMI", "riccati": "lmihinf Riccati", "control": "python-control"}
QUICK = ("AC1", "AC4", "HE5", "DIS1", "EB1", "NN14")
MAX_NX = 60
# SB10AD either finishes within seconds or loops forever (HE1: still running after 300 s);
# its slowest successful run here took 13.4 s (EB5, one BLAS thread, the machine shared
# with other jobs), the next ones 8.4 s and 6.5 s. 20 s is 1.5x that, and keeps the ~57
# hanging plants from dominating the run (30 s made them 29 of its 59 minutes).
CONTROL_TIMEOUT = 20.0
AGREE_RTOL = 1e-6  # the accuracy target of issue 7 for LMI vs Riccati gamma_opt
TRACEBACK_CHARS = 500  # enough for the raising frame and the message
WARM_UP = "AC4"  # 4 states, solved by all three tools in < 1 s


# -- tasks (run in child processes) ----------------------------------------------------

def task_tool(name, tool):
    """Synthesis by ``tool`` on COMPleib plant ``name``, verified (see ``_tools``)."""
    P = _compleib.load(name)
    if tool == "control":
        return _tools.synth_control(P)
    return _tools.synth_lmihinf(P, tool)


def task_assumptions(name):
    """The assumption report of plant ``name``."""
    return _tools.assumption_summary(_compleib.load(name))


# -- bookkeeping -------------------------------------------------------------------------

def _dims(name):
    e = next(e for e in _compleib.index() if e["name"] == name)
    return {k: e[k] for k in ("nx", "nw", "nu", "nz", "ny")}


def _compact(rec):
    """Keep a cached record small: scalar stats only, the traceback's last lines."""
    if rec.get("status") == "ok" and "stats" in rec.get("value", {}):
        rec["value"]["stats"] = _tools.compact_stats(rec["value"]["stats"])
    if rec.get("traceback"):
        rec["traceback"] = rec["traceback"][-TRACEBACK_CHARS:]
    return rec


def _needs_run(entry, timeout, retry):
    if entry is None:
        return True
    if entry.get("status") == "timeout" and entry.get("timeout", 0) < timeout:
        return True
    return retry and entry.get("status") != "ok"


def rel_gap(a, b):
    """``|a - b| / max(|a|, |b|)`` (0 when both are 0); nan when either is missing."""
    a, b = _runner.as_float(a), _runner.as_float(b)
    if not (a == a and b == b) or a in (float("inf"),) or b in (float("inf"),):
        return float("nan")
    den = max(abs(a), abs(b))
    return 0.0 if den == 0 else abs(a - b) / den


def _ok(rec):
    return rec is not None and rec.get("status") == "ok"


def _val(rec, key):
    return _runner.as_float(rec["value"].get(key)) if _ok(rec) else float("nan")


def _verified(rec):
    return _ok(rec) and bool(rec["value"].get("verified"))


def _stabilizable(plant):
    """True/False from the assumption report, None when the report is missing."""
    a = plant.get("assumptions")
    if not _ok(a):
        return None
    v = a["value"]
    if "stabilizable" in v and "detectable" in v:
        return bool(v["stabilizable"] and v["detectable"])
    failed = " ".join(v.get("failed", [])).lower()
    return not ("stabiliz" in failed or "detect" in failed)


def category(rec):
    """Outcome of a returned controller: verified, unstable, marginal or norm>claim.

    ``marginal``: every closed-loop pole has a negative real part, but not by lmihinf's
    scale-aware margin (:func:`lmihinf._result.is_stable`: each eigenvalue's damping ratio
    above ``stability_rtol`` plus the round-off level of the balanced closed loop):
    stability is within round-off.
    """
    v = rec["value"]
    if v.get("verified"):
        return "verified"
    if not v.get("stable"):
        return "marginal" if _runner.as_float(v.get("spectral_abscissa")) < 0 else "unstable"
    return "norm>claim"


def _why(rec):
    """A short reason for a failed record."""
    if rec is None:
        return "not run"
    if rec["status"] == "ok":
        v = rec["value"]
        cat = category(rec)
        if cat == "unstable":
            return f"returned an unstable closed loop (spectral abscissa {_g(v.get('spectral_abscissa'), '{:.3g}')})"
        if cat == "marginal":
            return (f"closed loop stable only within round-off (spectral abscissa "
                    f"{_g(v.get('spectral_abscissa'), '{:.3g}')}, ||A_cl|| = {_g(v.get('A_cl_norm'), '{:.2e}')})")
        if cat == "norm>claim":
            return f"closed-loop norm {_g(v.get('achieved'))} > claimed {_g(v.get('gamma'))}"
        return "ok"
    msg = (rec.get("error_message") or "").splitlines()
    return f"{rec.get('error_class')}: {msg[0][:160] if msg else ''}".rstrip(": ")


def _median(xs):
    xs = [x for x in xs if x == x]
    return statistics.median(xs) if xs else float("nan")


def _worst(pairs):
    pairs = [(x, n) for x, n in pairs if x == x]
    return max(pairs) if pairs else (float("nan"), None)


def summarize(plants):
    """Summary numbers over all plants in ``plants`` (dict name -> plant record)."""
    names = list(plants)
    s = {"plants": len(names)}
    stab = {n: _stabilizable(plants[n]) for n in names}
    s["stabilizable_and_detectable"] = sum(1 for v in stab.values() if v)
    s["assumption_report_missing"] = sum(1 for v in stab.values() if v is None)
    s["regular"] = sum(1 for n in names if _ok(plants[n].get("assumptions"))
                       and plants[n]["assumptions"]["value"].get("regular"))
    per_tool = {}
    for tool in TOOLS:
        recs = {n: plants[n]["tools"].get(tool) for n in names}
        errors = {}
        for r in recs.values():
            if r is not None and r["status"] != "ok":
                errors[r.get("error_class")] = errors.get(r.get("error_class"), 0) + 1
        per_tool[tool] = {
            "run": sum(1 for r in recs.values() if r is not None),
            "returned": sum(1 for r in recs.values() if _ok(r)),
            "verified": sum(1 for r in recs.values() if _verified(r)),
            "unstable": sum(1 for r in recs.values() if _ok(r) and category(r) == "unstable"),
            "marginal": sum(1 for r in recs.values() if _ok(r) and category(r) == "marginal"),
            "norm_above_claim": sum(1 for r in recs.values() if _ok(r) and category(r) == "norm>claim"),
            "errors": errors,
            "verified_of_stabilizable": sum(1 for n, r in recs.items() if stab[n] and _verified(r)),
        }
    s["tools"] = per_tool
    # coverage target: every stabilizable/detectable plant gets a verified LMI controller
    lmi_failed = [n for n in names if plants[n]["tools"].get("lmi") is not None
                  and not _verified(plants[n]["tools"]["lmi"])]
    s["lmi_failures_on_stabilizable"] = {n: _why(plants[n]["tools"]["lmi"]) for n in lmi_failed
                                         if stab[n] is not False}
    s["lmi_failures_other"] = {n: _why(plants[n]["tools"]["lmi"]) for n in lmi_failed if stab[n] is False}
    s["not_run"] = {tool: sum(1 for n in names if plants[n]["tools"].get(tool) is None) for tool in TOOLS}
    gaps = {}
    for a, b in (("lmi", "riccati"), ("lmi", "control"), ("riccati", "control")):
        pairs = [(rel_gap(_val(plants[n]["tools"].get(a), "gamma_opt"),
                          _val(plants[n]["tools"].get(b), "gamma_opt")), n)
                 for n in names if _ok(plants[n]["tools"].get(a)) and _ok(plants[n]["tools"].get(b))]
        worst, wname = _worst(pairs)
        g = {"n": len(pairs), "median": _median([x for x, _ in pairs]), "worst": worst, "worst_plant": wname,
             "within_1e-6": sum(1 for x, _ in pairs if x <= AGREE_RTOL)}
        if a == "lmi" and b == "riccati":
            g["above_1e-6"] = {n: x for x, n in pairs if not x <= AGREE_RTOL}
        gaps[f"{a}_vs_{b}"] = g
    s["gamma_opt_gaps"] = gaps
    # achieved norm of each verified controller relative to the best gamma_opt available
    excess = {}
    for tool in TOOLS:
        xs = []
        for n in names:
            r = plants[n]["tools"].get(tool)
            best = min([_val(plants[n]["tools"].get(t), "gamma_opt") for t in TOOLS
                        if _verified(plants[n]["tools"].get(t))] or [float("nan")])
            if _verified(r) and best == best and best > 0:
                xs.append(_val(r, "achieved") / best - 1.0)
        excess[tool] = {"n": len(xs), "median": _median(xs), "worst": max(xs) if xs else float("nan")}
    s["achieved_over_best_gamma_opt"] = excess
    ratios = {}
    for a, b in (("riccati", "control"), ("lmi", "control"), ("lmi", "riccati")):
        xs = [_val(plants[n]["tools"].get(a), "time") / _val(plants[n]["tools"].get(b), "time")
              for n in names if _ok(plants[n]["tools"].get(a)) and _ok(plants[n]["tools"].get(b))]
        ratios[f"{a}/{b}"] = {"n": len(xs), "median": _median(xs)}
    s["time_ratios"] = ratios
    walls = [r["wall"] for n in names for r in [plants[n].get("assumptions"), *plants[n]["tools"].values()]
             if r is not None and "wall" in r]
    s["total_task_wall_s"] = sum(walls)
    return s


def rows(plants):
    """One flat row per plant, the form the README renderer reads."""
    out = []
    for n, p in plants.items():
        row = {"plant": n, **p["dims"]}
        a = p.get("assumptions")
        row["regular"] = a["value"].get("regular") if _ok(a) else None
        row["assumptions_failed"] = a["value"].get("failed") if _ok(a) else None
        row["stabilizable"] = _stabilizable(p)
        for tool in TOOLS:
            r = p["tools"].get(tool)
            row[f"{tool}_status"] = None if r is None else (category(r) if _ok(r) else r.get("error_class"))
            row[f"{tool}_gamma_opt"] = _val(r, "gamma_opt")
            row[f"{tool}_achieved"] = _val(r, "achieved")
            row[f"{tool}_time"] = _val(r, "time")
            row[f"{tool}_wall"] = r.get("wall") if r is not None else None
        row["gap_lmi_riccati"] = rel_gap(row["lmi_gamma_opt"], row["riccati_gamma_opt"])
        row["gap_lmi_control"] = rel_gap(row["lmi_gamma_opt"], row["control_gamma_opt"])
        row["gap_riccati_control"] = rel_gap(row["riccati_gamma_opt"], row["control_gamma_opt"])
        out.append(row)
    return out


# -- Markdown ------------------------------------------------------------------------------

def _g(x, fmt="{:.7g}"):
    x = _runner.as_float(x)
    return "" if x != x else ("inf" if x == float("inf") else fmt.format(x))


def _cell(row, tool):
    st = row[f"{tool}_status"]
    if st is None:
        return "", "", ""
    if st in ("verified", "unstable", "marginal", "norm>claim"):
        ach = _g(row[f"{tool}_achieved"])
        mark = {"verified": "", "unstable": " **unstable**", "marginal": " **marginal**",
                "norm>claim": " **>claim**"}[st]
        return _g(row[f"{tool}_gamma_opt"]), ach + mark, _g(row[f"{tool}_time"], "{:.3g}")
    return f"*{st}*", "", _g(row[f"{tool}_wall"], "{:.3g}")


def summary_lines(s):
    """The headline lines of the summary, as Markdown bullet points."""
    t = s["tools"]
    lines = [f"- Plants: {s['plants']}; stabilizable and detectable (a stabilizing controller exists): "
             f"{s['stabilizable_and_detectable']}; regular (standard Riccati assumptions hold): {s['regular']}."]
    for tool in TOOLS:
        x = t[tool]
        err = ", ".join(f"{k} {v}" for k, v in sorted(x["errors"].items())) or "none"
        lines.append(f"- {TOOL_LABEL[tool]}: verified controller on {x['verified']} of {x['run']} plants "
                     f"({x['verified_of_stabilizable']} of {s['stabilizable_and_detectable']} stabilizable); "
                     f"returned {x['returned']} (unstable closed loop {x['unstable']}, stable only within round-off "
                     f"{x['marginal']}, norm above its claim {x['norm_above_claim']}); failures: {err}.")
    g = s["gamma_opt_gaps"]
    for key, label in (("lmi_vs_riccati", "LMI vs Riccati"), ("lmi_vs_control", "LMI vs python-control"),
                       ("riccati_vs_control", "Riccati vs python-control")):
        x = g[key]
        lines.append(f"- gamma_opt relative gap {label}: median {_g(x['median'], '{:.2e}')}, worst "
                     f"{_g(x['worst'], '{:.2e}')} ({x['worst_plant']}) over {x['n']} plants; "
                     f"<= 1e-6 on {x['within_1e-6']}.")
    r = s["time_ratios"]
    lines.append("- Median time ratios (synthesis call, plants where both returned): "
                 + "; ".join(f"{k} {_g(v['median'], '{:.3g}')} (n={v['n']})" for k, v in r.items()) + ".")
    lines.append(f"- Sum of task wall times (a fresh run's cost): {s['total_task_wall_s'] / 60:.1f} min.")
    return lines


def markdown(data):
    """The compleib.md report."""
    s = data["summary"]
    out = ["# COMPleib benchmark", "",
           f"Generated by `benchmarks/compleib.py` on {data['date']}; machine: {data['machine']['cpu']}, "
           f"{data['machine']['cores']} cores; time limit {data['config']['timeout']:g} s per lmihinf run, "
           f"{data['config'].get('control_timeout', data['config']['timeout']):g} s per python-control run; "
           f"{data['config'].get('jobs', 1)} run(s) at a time; one BLAS thread per run.", "",
           "## Summary", "", *summary_lines(s), ""]
    if s["lmi_failures_on_stabilizable"]:
        out += ["LMI failures on plants that have a stabilizing controller (or whose report is missing):", ""]
        out += [f"- {n}: {why}" for n, why in s["lmi_failures_on_stabilizable"].items()] + [""]
    if s["lmi_failures_other"]:
        out += ["LMI on plants without a stabilizing controller (an `InfeasibleError` is the right answer):", ""]
        out += [f"- {n}: {why}" for n, why in s["lmi_failures_other"].items()] + [""]
    out += ["## Per plant", "",
            "gamma_opt is each tool's optimum; 'achieved' is the closed-loop H-infinity norm of its controller "
            "computed here by `lmihinf.hinfnorm` (inf: unstable; **marginal**: poles in the left half plane "
            "but not by lmihinf's scale-aware margin (each pole's damping ratio above `stability_rtol` plus the "
            "round-off level of the balanced loop). Times in "
            "seconds (synthesis call; for a failure, the wall time until the error or the kill). "
            "Italics: the error class.", "",
            "| plant | nx | nw | nu | nz | ny | regular | LMI gamma_opt | LMI achieved | LMI t | "
            "Riccati gamma_opt | Riccati achieved | Riccati t | control gamma | control achieved | control t | "
            "gap LMI-Riccati |",
            "|" + "---|" * 17]
    for row in data["rows"]:
        reg = {True: "yes", False: "no", None: "?"}[row["regular"]]
        if row["regular"] is False and row["assumptions_failed"]:
            reg = "no: " + ", ".join(row["assumptions_failed"])
        cells = [row["plant"], *(str(row[k]) for k in ("nx", "nw", "nu", "nz", "ny")), reg]
        for tool in TOOLS:
            cells += list(_cell(row, tool))
        cells.append(_g(row["gap_lmi_riccati"], "{:.1e}"))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


# -- main ------------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sel = ap.add_mutually_exclusive_group()
    sel.add_argument("--all", action="store_true", help="all plants, not only nx <= 60")
    sel.add_argument("--only", nargs="+", metavar="NAME", help="only these plants")
    sel.add_argument("--quick", action="store_true", help=f"smoke test on {', '.join(QUICK)}")
    ap.add_argument("--max-nx", type=int, default=MAX_NX, help="largest nx without --all (default 60)")
    ap.add_argument("--tools", nargs="+", choices=TOOLS, default=list(TOOLS))
    ap.add_argument("--timeout", type=float, default=120.0,
                    help="seconds per lmihinf run and per assumption report (default 120)")
    ap.add_argument("--control-timeout", type=float, default=CONTROL_TIMEOUT,
                    help=f"seconds per python-control run (default {CONTROL_TIMEOUT:g}; see the module docstring)")
    ap.add_argument("--jobs", type=int, choices=(1, 2), default=1,
                    help="concurrent runs (1 gives the cleanest timings)")
    ap.add_argument("--fresh", action="store_true", help="ignore the cached results")
    ap.add_argument("--retry", action="store_true", help="re-run cached failures and timeouts")
    ap.add_argument("--redo", nargs="+", choices=TOOLS + ("assumptions",), default=[],
                    help="ignore the cache for these tools (e.g. after a change in lmihinf's LMI code)")
    ap.add_argument("--keep-timeouts", action="store_true",
                    help="with --redo: keep cached timeouts (a hang costs the full limit again for nothing)")
    ap.add_argument("--out", type=Path, help="JSON output (default results/compleib.json)")
    args = ap.parse_args(argv)

    if args.only:
        unknown = [n for n in args.only if n not in _compleib.names()]
        if unknown:
            ap.error(f"--only: unknown plant(s) {unknown}")
        selected = list(args.only)
    elif args.quick:
        selected = list(QUICK)
    else:
        selected = _compleib.names(None if args.all else args.max_nx)
    out = args.out or RESULTS / ("compleib_quick.json" if args.quick else "compleib.json")

    data = {}
    if out.exists() and not args.fresh:
        with open(out, encoding="utf-8") as fh:
            data = json.load(fh)
    plants = data.get("plants", {})
    tasks = []
    for name in selected:
        p = plants.setdefault(name, {"dims": _dims(name), "tools": {}})
        if "assumptions" in args.redo:
            p.pop("assumptions", None)
        for tool in args.redo:
            rec = p["tools"].get(tool)
            if not (args.keep_timeouts and rec is not None and rec.get("status") == "timeout"):
                p["tools"].pop(tool, None)
        if _needs_run(p.get("assumptions"), args.timeout, args.retry):
            tasks.append(((name, "assumptions"), task_assumptions, (name,), None, args.timeout))
        for tool in args.tools:
            limit = args.control_timeout if tool == "control" else args.timeout
            if _needs_run(p["tools"].get(tool), limit, args.retry):
                tasks.append(((name, tool), task_tool, (name, tool), None, limit))
    # keep COMPleib's order in the file whatever the cache held
    order = {n: i for i, n in enumerate(_compleib.names())}
    plants = dict(sorted(plants.items(), key=lambda kv: order.get(kv[0], 10**6)))
    for p in plants.values():  # files written before compact_stats existed
        for rec in p["tools"].values():
            _compact(rec)
    data["plants"] = plants
    if tasks or "config" not in data:  # a report-only invocation keeps the record of the runs
        session = {"date": _runner.utc_now(), "tasks": len(tasks),
                   "config": {"timeout": args.timeout, "control_timeout": args.control_timeout, "jobs": args.jobs,
                              "max_nx": None if args.all else args.max_nx, "tools": list(args.tools),
                              "agree_rtol": AGREE_RTOL}}
        data.update(machine=_runner.machine_info(), date=session["date"], config=session["config"])
        data.setdefault("sessions", []).append(session)
    _tools.preload(warm_plant=_compleib.load(WARM_UP))
    t_start = time.perf_counter()
    done = [0]

    def on_done(key, outcome):
        name, what = key
        outcome = _compact(_runner.jsonable(outcome))
        if what == "assumptions":
            plants[name]["assumptions"] = outcome
        else:
            plants[name]["tools"][what] = outcome
        done[0] += 1
        extra = ""
        if outcome["status"] == "ok" and what != "assumptions":
            v = outcome["value"]
            extra = f"gamma_opt={_g(v.get('gamma_opt'))} achieved={_g(v.get('achieved'))} verified={v.get('verified')}"
        elif outcome["status"] != "ok":
            extra = _why(outcome)[:100]
        print(f"[{done[0]}/{len(tasks)}] {name:10s} {what:11s} {outcome['status']:8s} "
              f"{outcome['wall']:7.2f}s {extra}", flush=True)
        data["sessions"][-1]["wall_s"] = time.perf_counter() - t_start
        data["summary"] = summarize(plants)
        data["rows"] = rows(plants)
        _runner.write_json(out, data)

    _runner.run_many(tasks, jobs=args.jobs, on_done=on_done)
    wall = time.perf_counter() - t_start
    if tasks:
        data["sessions"][-1]["wall_s"] = wall
    data.pop("session_wall_s", None)  # superseded by "sessions"
    data["summary"] = summarize(plants)
    data["rows"] = rows(plants)
    _runner.write_json(out, data)
    data = json.loads(out.read_text(encoding="utf-8"))  # render from exactly what was written
    out.with_suffix(".md").write_text(markdown(data), encoding="utf-8")
    print("\n".join(summary_lines(data["summary"])))
    print(f"session wall time {wall / 60:.1f} min ({len(tasks)} tasks); wrote {out} and {out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
