"""Render the README's "Results" section from ``benchmarks/results/*.json``.

Only the text between the markers ``<!-- results:start -->`` and
``<!-- results:end -->`` is replaced; the rest of README.md is the lead's. Running it
twice on the same results gives the same README (idempotent); without the markers it
fails with a message saying where to put them.

Files read when present (each ``{"machine": ..., "date": ..., "rows": [...],
"summary": {...}}``): ``compleib.json`` (``compleib.py``), ``riccati_speed.json``
(``riccati_speed.py``), ``lmi_speed.json`` (``lmi_speed.py``), ``scaling.json``
(``scaling.py``), ``manipulator.json`` (``manipulator.py``).

Usage::

    python benchmarks/render_results.py            # rewrite README.md's section
    python benchmarks/render_results.py --check    # exit 1 if README.md is out of date
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
START = "<!-- results:start -->"
END = "<!-- results:end -->"

__all__ = ["MarkersMissing", "render", "replace_section", "main"]


class MarkersMissing(ValueError):
    """README.md lacks the results markers (or has them in the wrong order)."""


# -- formatting helpers ------------------------------------------------------------------

def _num(x, sig=4):
    if isinstance(x, bool) or x is None:
        return {True: "yes", False: "no", None: ""}[x]
    if isinstance(x, str):
        return x
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if x != x:
            return ""
        if x == 0 or 1e-3 <= abs(x) < 1e5:
            return f"{x:.{sig}g}"
        return f"{x:.{max(sig - 2, 1)}e}"
    if isinstance(x, (list, tuple)):
        return ", ".join(_num(v, sig) for v in x)
    return str(x)


def _fnum(x):
    """float from a JSON number or the strings "inf"/"nan"; None -> nan."""
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def _machine_line(m):
    if not m:
        return "machine not recorded"
    if isinstance(m, str):
        return m
    v = m.get("versions", {})
    vs = ", ".join(f"{k} {v[k]}" for k in ("python", "numpy", "scipy", "cvxpy", "clarabel", "control", "slycot")
                   if v.get(k))
    load = m.get("loadavg_1_5_15min")
    shared = f"; load average {load[1]:.1f} (5 min) when written: a shared machine" if load else ""
    return f"{m.get('cpu', '?')}, {m.get('cores', '?')} cores; {vs}{shared}"


def _flatten(d, prefix=""):
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and v and all(not isinstance(x, dict) for x in v.values()) and len(v) <= 6:
            yield key, "; ".join(f"{a} {_num(b)}" for a, b in v.items())
        elif isinstance(v, dict):
            yield from _flatten(v, key + ".")
        else:
            yield key, _num(v)


def _table(rows, columns=None, max_cols=12):
    if not rows:
        return []
    if columns is None:
        columns = []
        for r in rows:
            columns += [k for k in r if k not in columns and not isinstance(r[k], (dict, list))]
        columns = columns[:max_cols]
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    out += ["| " + " | ".join(_num(r.get(c)) for c in columns) + " |" for r in rows]
    return out


def _load(results, name):
    path = Path(results) / name
    if not path.exists():
        return None
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


# -- sections ------------------------------------------------------------------------------

def _sessions(d):
    ses = [x for x in d.get("sessions") or [] if x.get("wall_s")]
    if not ses:
        return ""
    parts = [f"{_fnum(x['wall_s']) / 60:.1f} min for {x.get('tasks_done', x.get('tasks', '?'))} tasks "
             f"({x.get('config', {}).get('jobs', 1)} at a time)" for x in ses]
    return "; elapsed in the sessions that produced these results: " + " + ".join(parts)


def _compleib(d):
    s = d["summary"]
    t = s["tools"]
    g = s["gamma_opt_gaps"]
    r = s["time_ratios"]
    stab = s["stabilizable_and_detectable"]
    lab = {"lmi": "lmihinf `method=\"lmi\"`", "riccati": "lmihinf `method=\"riccati\"`",
           "control": "python-control `hinfsyn` (SB10AD)"}
    cfg = d.get("config", {})
    nx = f"nx <= {cfg['max_nx']}" if cfg.get("max_nx") else "all sizes"
    out = [f"### COMPleib ({s['plants']} plants, {nx})", "",
           f"`python benchmarks/compleib.py` on {d.get('date', '?')}, time limit {_num(cfg.get('timeout'))} s per "
           f"lmihinf run and {_num(cfg.get('control_timeout', cfg.get('timeout')))} s per python-control run, "
           "one BLAS thread per run; "
           f"{stab} plants are stabilizable and detectable, {s['regular']} satisfy the standard Riccati "
           "assumptions. Each controller's closed-loop norm is recomputed by `lmihinf.hinfnorm`; *verified* "
           "means a stable closed loop with norm no larger than the tool's own claim.", "",
           "| tool | verified | of them stabilizable | unstable closed loop | stable only within round-off "
           "| norm above claim | errors / timeouts |",
           "|---|---|---|---|---|---|---|"]
    for tool in ("lmi", "riccati", "control"):
        x = t[tool]
        err = ", ".join(f"{k} {v}" for k, v in sorted(x["errors"].items())) or "none"
        out.append(f"| {lab[tool]} | {x['verified']} / {x['run']} | {x['verified_of_stabilizable']} / {stab} | "
                   f"{x['unstable']} | {x.get('marginal', 0)} | {x['norm_above_claim']} | {err} |")
    out += ["", "| gamma_opt relative gap | plants | median | worst | <= 1e-6 |", "|---|---|---|---|---|"]
    for key, label in (("lmi_vs_riccati", "LMI vs Riccati"), ("lmi_vs_control", "LMI vs python-control"),
                       ("riccati_vs_control", "Riccati vs python-control")):
        x = g[key]
        worst = f"{_num(_fnum(x['worst']), 2)} ({x['worst_plant']})" if x["worst_plant"] else ""
        out.append(f"| {label} | {x['n']} | {_num(_fnum(x['median']), 2)} | {worst} | {x['within_1e-6']} |")
    out += ["", "Median time ratios over plants where both tools returned: "
            + "; ".join(f"{k} = {_num(_fnum(v['median']), 3)} (n = {v['n']})" for k, v in r.items())
            + f". Whole run: {_fnum(s['total_task_wall_s']) / 60:.1f} min of task wall time (the cost of a fresh "
            "run with one run at a time)" + _sessions(d) + ".", ""]
    fails = s.get("lmi_failures_on_stabilizable") or {}
    if fails:
        groups = {}
        for n, why in fails.items():
            groups.setdefault(why.split(":")[0], []).append(n)
        out += [f"LMI method without a verified controller on a plant that has a stabilizing one "
                f"({len(fails)}): " + "; ".join(f"{k}: {', '.join(v)}" for k, v in groups.items())
                + " (messages in the per-plant report).", ""]
    missing = {k: v for k, v in (s.get("not_run") or {}).items() if v}
    if missing:
        out += ["Not run yet (partial results): " + ", ".join(f"{k} {v}" for k, v in missing.items()) + ".", ""]
    out += ["Per-plant table: [`benchmarks/results/compleib.md`](benchmarks/results/compleib.md).", ""]
    return out


RICCATI_COLUMNS = ("case", "n", "t_riccati", "t_control", "ratio", "relerr_riccati", "relerr_control",
                   "verified_riccati", "verified_control", "status_control")


def _generic(title, d, script, extra=(), columns=None):
    out = [f"### {title}", "", f"`python benchmarks/{script}` on {d.get('date', '?')}"
           + ("" if not d.get("machine") else f" ({_machine_line(d['machine'])})") + ".", ""]
    out += list(extra)
    summ = d.get("summary") or {}
    if summ:
        out += [f"- {k}: {v}" for k, v in _flatten(summ)] + [""]
    rows = d.get("rows") or []
    if rows:
        if columns is not None:
            columns = [c for c in columns if any(c in r for r in rows)] or None
        out += _table(rows, columns) + [""]
    return out


def _scaling(d):
    fits = (d.get("summary") or {}).get("fits", {})
    cfg = d.get("config", {})
    out = ["### Scaling with the number of states", "",
           f"`python benchmarks/scaling.py` on {d.get('date', '?')}: seeded random regular plants "
           f"({cfg.get('channels', 'see the script')}), "
           f"n = {_num(cfg.get('sizes', []))}, one run each, {_num(cfg.get('timeout'))} s limit. Growth exponent k "
           f"of time ~ n^k by least squares in log-log coordinates over n >= {cfg.get('fit_from', '?')}.", "",
           "| tool | k (random plants) | k (COMPleib, verified runs) |", "|---|---|---|"]
    labels = {"lmi": "lmihinf LMI", "riccati": "lmihinf Riccati", "control": "python-control"}
    for tool, label in labels.items():
        cells = []
        for group in ("random", "compleib"):
            f = (fits.get(group) or {}).get(tool)
            cells.append(f"{f['exponent']:.2f} ({f['n_points']} points, n {f['n_range'][0]}-{f['n_range'][1]})"
                         if f else "")
        out.append(f"| {label} | {cells[0]} | {cells[1]} |")
    for group, label in (("random_phases", "random plants"), ("compleib_phases", "COMPleib")):
        phases = {k: v for k, v in (fits.get(group) or {}).items() if v}
        if phases:
            out += ["", f"Per phase ({label}): " + "; ".join(f"{k} k = {v['exponent']:.2f}"
                                                            for k, v in phases.items()) + "."]
    rows = d.get("rows") or []
    sizes = sorted({r["n"] for r in rows})
    if sizes:
        out += ["", "| n | " + " | ".join(f"{labels[t]} [s]" for t in labels) + " |", "|---|---|---|---|"]
        for n in sizes:
            cells = []
            for t in labels:
                r = next((r for r in rows if r["n"] == n and r["tool"] == t), None)
                cells.append("" if r is None else (_num(_fnum(r["time"]), 3) if r["status"] == "ok"
                                                   else f"{r['status']} ({_num(_fnum(r['wall']), 3)})"))
            out.append(f"| {n} | " + " | ".join(cells) + " |")
    if d.get("figure"):
        out += ["", f"![time against number of states, log-log]({d['figure']})"]
    return out + [""]


def _loadavg(v):
    """A load-average triple as "1.2 / 3.4 / 5.6" (1, 5, 15 min)."""
    return " / ".join(f"{float(x):.1f}" for x in v) if v else "?"


def _manipulator(d):
    cfg = d.get("config", {})
    out = ["### The manipulator job, phase by phase", "",
           f"`python benchmarks/manipulator.py` on {d.get('date', '?')}: each phase in a fresh interpreter; "
           f"simulation of {_num(cfg.get('t_final'))} s with {cfg.get('sim_modes', '?')} modes. Peak RSS includes "
           "the interpreter and the imports (the `imports` row).", "",
           "| phase | status | time [s] | peak RSS [MB] |", "|---|---|---|---|"]
    for r in d.get("rows") or []:
        st = r["status"] if r["status"] == "ok" else f"{r['status']}: {r.get('error', '')[:80]}"
        out.append(f"| {r['phase']} | {st} | {_num(_fnum(r['time_s']), 3)} | {_num(_fnum(r['peak_rss_MB']), 3)} |")
    by = {r["phase"]: r for r in d.get("rows") or [] if r.get("status") == "ok"}
    if "job_cold" in by and "job_warm" in by:
        cold, warm = by["job_cold"]["details"], by["job_warm"]["details"]
        keys = [k for k in cold if k.startswith("t_")]
        out += ["", "The job's own phases (from its report; a source tree, so the cold job compiles the "
                "kernels: the installed case is README command 1 above), empty caches against the "
                "immediately repeated run "
                f"(cold / warm = {_num(d.get('summary', {}).get('job cold / warm'), 3)}; load average at the start "
                f"{_loadavg(d.get('loadavg_at_start'))}, at the end {_loadavg(d.get('machine', {}).get('loadavg_1_5_15min'))}):",
                "", "| job phase | cold [s] | warm [s] |", "|---|---|---|"]
        out += [f"| {k[2:]} | {_num(_fnum(cold[k]), 3)} | {_num(_fnum(warm.get(k)), 3)} |" for k in keys]
    return out + [""]


def _quickstart(d):
    """README command 1 in a fresh clone and venv (``benchmarks/quickstart.py``)."""
    s, cfg = d.get("summary", {}), d.get("config", {})
    rows = {r["step"]: r for r in d.get("rows") or []}
    out = ["### README command 1 on a fresh clone", "",
           f"`python benchmarks/quickstart.py` on {d.get('date', '?')} (clone of {cfg.get('rev', '?')}, a new venv, "
           f"pip cache {cfg.get('pip_cache', '?')}, empty lmihinf cache; load average at the start "
           f"{_loadavg(d.get('loadavg_at_start'))}): install {_num(_fnum(s.get('install (venv + pip) [s]')), 3)} s "
           f"({s.get('kernels built with the wheel') or 'no kernels built with the wheel'}), the job "
           f"{_num(_fnum(s.get('job cold [s]')), 3)} s, repeated at once {_num(_fnum(s.get('job warm [s]')), 3)} s; "
           f"the whole command {_num(_fnum(s.get('command 1 [s]')), 3)} s; integrator "
           f"{s.get('integrator (cold job)')}.", ""]
    each = s.get("job cold / warm, each pair")
    if each:
        out += [f"Cold / warm over {s.get('pairs')} pairs of jobs, each cold job with new empty caches and its warm "
                f"job right after it: median {_num(_fnum(s.get('job cold / warm')), 3)} (issue 17's target 1.25; "
                f"each pair: {', '.join(_num(_fnum(r), 3) for r in each)}), warm job median "
                f"{_num(_fnum(s.get('job warm, median [s]')), 3)} s.", ""]
    else:
        out += [f"Cold / warm {_num(_fnum(s.get('job cold / warm')), 3)} (issue 17's target 1.25).", ""]
    cold, warm = rows.get("job_cold", {}), rows.get("job_warm", {})
    keys = list(cold.get("times", {}))
    if keys:
        out += ["| job phase | cold [s] | warm [s] |", "|---|---|---|"]
        out += [f"| {k} | {_num(_fnum(cold['times'][k]), 3)} | {_num(_fnum(warm.get('times', {}).get(k)), 3)} |"
                for k in keys]
        out.append("")
    jobs = [r for step, r in rows.items() if step.startswith("job_")]   # every pair's jobs
    warned = [w for r in jobs for w in (r.get("warnings") or [])]
    return out + ([f"Warnings printed: {len(warned)} (in {len(jobs)} jobs).", ""] if warned
                  else [f"No warning printed (in {len(jobs)} jobs).", ""])


TRUST_OUTCOMES = ("correct", "specific error", "wrong gamma", "unstable loop", "norm above claim", "hang",
                  "other error", "unjudged")


def _trust(d):
    """Counts of outcomes per group and tool (``benchmarks/trust.py``)."""
    cfg = d.get("config", {})
    label = {"riccati": "lmihinf Riccati", "lmi": "lmihinf LMI", "control": "python-control hinfsyn",
             "lmihinf": "lmihinf hinfnorm"}
    glabel = {"synthesis": "synthesis stress family", "compleib": "COMPleib",
              "norm": "norm stress family"}
    out = ["### Wrong answers, counted", "",
           f"`python benchmarks/trust.py` on {d.get('date', '?')}"
           + ("" if cfg.get("complete", True) else " (run cut short: the plants finished are counted)")
           + f": per-call limit {_num(cfg.get('timeout'))} s; every answer judged by 30-digit norms of its "
           "closed loop (textbook LFT) and the lowest verified level of any tool or SLICOT probe; "
           f"\"wrong gamma\" = optimum above that level by > {_num(cfg.get('gamma_rtol'))} (norm family: "
           f"value off the 30-digit norm by > 1e-8); \"norm above claim\" = 30-digit norm above the claimed gamma "
           f"by > {_num(cfg.get('claim_rtol'))}."
           + (f" COMPleib plants: {', '.join(cfg['compleib'])}." if cfg.get("compleib") else "")
           + "".join(f" {n[0].upper()}{n[1:]}." for n in d.get("notes") or ()), "",
           "| group | tool | " + " | ".join(TRUST_OUTCOMES) + " |",
           "|---|---|" + "---|" * len(TRUST_OUTCOMES)]
    for group, tools in (d.get("summary") or {}).items():
        for tool, counts in tools.items():
            name = "python-control control.norm" if group == "norm" and tool == "control" else label.get(tool, tool)
            out.append(f"| {glabel.get(group, group)} | {name} | "
                       + " | ".join(str(counts.get(k, 0)) for k in TRUST_OUTCOMES) + " |")
    return out + [""]


def _batch(d):
    cfg = d.get("config", {})
    lb, la = d.get("loadavg_before"), d.get("loadavg_after")
    out = ["### Batch layer: 1 and 2 local workers, dask LocalCluster", "",
           f"`python benchmarks/batch.py` on {d.get('date', '?')}: {cfg.get('nonlinear')} nonlinear samples of "
           f"{_num(cfg.get('t_final'))} s and {cfg.get('linear')} linear analyses (chunks of {cfg.get('chunksize')}); "
           f"load average (1 min) {_num(lb[0], 2) if lb else '?'} before, {_num(la[0], 2) if la else '?'} after "
           "(a shared 2-core machine). Overhead: (workers x wall - sum of task times) / n, relative to a task.", "",
           "| config | task | n | wall [s] | samples/s | speed-up vs 1 worker | overhead [% of a task] | "
           "peak RSS per worker [MB] | identical results |", "|---|---|---|---|---|---|---|---|---|"]
    for r in d.get("rows") or []:
        out.append(f"| {r['config']} | {r['task']} | {r['n']} | {_num(r['wall_s'], 3)} | {_num(r['throughput_per_s'], 3)} "
                   f"| {_num(r['speedup_vs_1_worker'], 3)} | {_num(100 * r['overhead_fraction'], 2)} | "
                   f"{', '.join(_num(x, 3) for x in r['peak_rss_MB_per_worker'])} | {r['identical_to_pool_1']} |")
    return out + [""]


def _robustness(d):
    li, nl = d["linear"], d.get("nonlinear")
    ci = li["fraction_stable_95ci"]
    out = ["### Robustness of the default design (Monte-Carlo)", "",
           f"`lmihinf robustness --samples {li['n']} --nonlinear {nl['n'] if nl else 0}` (seed {d['seed']}; "
           "ranges in `benchmarks/results/robustness/robustness.md`): the linearized loop is stable for "
           f"{li['n_stable']} of {li['n'] - li['n_failed']} sampled robots ({100 * li['fraction_stable']:.1f} %, "
           f"95 % interval {100 * ci[0]:.1f}-{100 * ci[1]:.1f} %); by simulated modes: "
           + ", ".join(f"{m}: {v['stable']}/{v['n']}" for m, v in li["stable_by_sim_modes"].items()) + "."]
    if nl:
        w = nl["rms_error_worst_joint"]
        out += ["", f"Nonlinear, {_num(d['t_final'])} s of the paper's scenario: {nl['n_diverged']} of {nl['n']} "
                f"diverged; worst-joint RMS tracking error (2nd half) of the others: median {_num(w.get('q50'), 3)}, "
                f"5-95 % {_num(w.get('q5'), 3)}-{_num(w.get('q95'), 3)}, max {_num(w.get('q100'), 3)} rad."]
    out += [""] + [f"![{f}](benchmarks/results/robustness/{f})" for f in d.get("figures", [])]
    return out + [""]



def _hinfnorm_speed(d):
    s = d["summary"]
    err, within = s["max_rel_err"], s["members_within_1e-8"]
    ratio = lambda k: _num(s[k]["median"], 3)  # noqa: E731
    return ["### H-infinity norm against a 30-digit reference", "",
            f"`python benchmarks/hinfnorm_speed.py` on {d.get('date', '?')}: the {s['members']} systems of the "
            "norm stress family (`tests/stress_norm.py`: lightly damped modes, slow clusters beside fast poles, "
            "MIMO with D, discrete poles near z = 1, badly conditioned similar realizations) against an mpmath "
            "evaluation of the float system as given (`tests/hp_reference.py`).", "",
            "| code | worst relative error | members within 1e-8 |", "|---|---|---|",
            f"| lmihinf `hinfnorm` | {_num(err['new'], 2)} | {within['new']} / {s['members']} |",
            f"| previous lmihinf (commit {d.get('baseline_rev', '?')}) | {_num(err['baseline'], 2)} | "
            f"{within['baseline']} / {s['members']} |",
            f"| SLICOT AB13DD (`control.linfnorm`) | {_num(err['ab13dd'], 2)} | {within['ab13dd']} / {s['members']} |",
            "", f"Median time ratios, lmihinf / AB13DD: {ratio('time_ratio_new_over_ab13dd_stress')} (stress family), "
            f"{ratio('time_ratio_new_over_ab13dd_small')} (random, n <= 16), {ratio('time_ratio_new_over_ab13dd_large')} "
            f"(n = 50-200); lmihinf / previous code: {ratio('time_ratio_new_over_baseline_stress')}, "
            f"{ratio('time_ratio_new_over_baseline_small')}, {ratio('time_ratio_new_over_baseline_large')}.", ""]


def _lmi_vs_plain(d):
    s = d["summary"]
    out = ["### LMI method against the plain elimination SDP", "",
           f"`python benchmarks/lmi_vs_plain.py` on {d.get('date', '?')}: the plain Gahinet-Apkarian elimination "
           "SDP (no scaling, Clarabel defaults) and `hinfsyn(method=\"lmi\")` side by side, "
           f"{_num(d.get('config', {}).get('timeout'))} s per run. {s['lmi_verified']} of {s['plants']} plants got a "
           f"verified LMI controller; gamma_opt worse than plain: {len(s['worse_than_plain'])}; bracket violations: "
           f"{len(s['bracket_violations'])}; certified gamma_lower: {s['gamma_lower_available']}; median time ratio "
           f"LMI / plain {_num(s['median_ratio'], 3)}.", "",
           "| plant | nx | plain gamma | plain status | gamma_opt | gamma_upper | t plain [s] | t LMI [s] | ratio |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in d.get("rows") or []:
        out.append(f"| {r['group']}:{r['name']} | {r.get('nx', '')} | {_num(r.get('gamma_plain'), 10)} | "
                   f"{r.get('status_plain', '')} | {_num(r.get('gamma_opt'), 10)} | {_num(r.get('gamma_upper'), 8)} | "
                   f"{_num(r.get('t_plain'), 3)} | {_num(r.get('t_lmi'), 3)} | {_num(r.get('ratio'), 3)} |")
    fails = s.get("lmi_failed") or {}
    if fails:
        out += ["", "No LMI controller: " + "; ".join(f"{k} ({v[:90]})" for k, v in fails.items()) + "."]
    return out + [""]


def _mixed(d, damping):
    r = d["results"]
    out = ["### Multi-objective design of the manipulator", "",
           f"`python benchmarks/mixed.py` on {d.get('created', '?')}, on the job's default plant (one run side by "
           f"side): `hinfsyn` LMI {_num(r['hinfsyn_lmi']['seconds'], 3)} s (gamma {_num(r['hinfsyn_lmi']['gamma'], 7)}); "
           f"`mixed_syn` H-infinity only {_num(d['ratio_hinf_only'], 3)}x that; with the region {d['region']} "
           f"{_num(d['ratio_hinf_region'], 3)}x (target {_num(d['target_ratio'])}x)."]
    if damping:
        u, m = damping["unconstrained"], damping["damped"]
        out += ["", f"`python benchmarks/damping.py`: minimum damping {_num(damping['min_damping_used'])} with "
                f"{damping['region']}: gamma {_num(damping['gamma_unconstrained'], 5)} unconstrained, "
                f"{_num(damping['gamma_damped'], 5)} damped (verified). Loops: "
                + "; ".join(f"{k}: unconstrained {json.dumps(u.get(k))}, damped {json.dumps(m.get(k))}"
                            for k in u) + "."]
    return out + [""]

#: The LMI engine's controller stage was last redesigned at this time (issue 14: the
#: explicit formulas from the scaled gamma-optimal certificates, discrete plants on their
#: bilinear image): an LMI result measured before it describes code that no longer
#: exists, and says so.
LMI_REDESIGN = "2026-12-18T01:05"
_LMI_RESULTS = ("compleib.json", "lmi_speed.json", "scaling.json", "mixed.json", "damping.json", "manipulator.json")


def _stale_note(name, d):
    when = str(d.get("date") or d.get("created") or "")
    if name in _LMI_RESULTS and when < LMI_REDESIGN:
        return [f"*Measured on {when[:16] or 'an unrecorded date'}, before the LMI redesign of {LMI_REDESIGN}: "
                "its LMI figures describe the previous engine (not re-run since); the Riccati and "
                "python-control figures are of the code of that date.*", ""]
    return []


def render(results=HERE / "results"):
    """The Markdown of the Results section (without the markers)."""
    files = {name: _load(results, name) for name in
             ("compleib.json", "riccati_speed.json", "lmi_speed.json", "scaling.json", "manipulator.json",
              "trust.json", "batch.json", "robustness/robustness.json", "hinfnorm_speed.json",
              "lmi_vs_plain.json", "assumptions_speed.json", "mixed.json", "damping.json", "quickstart.json",
              "cli_overhead.json", "sim_noise.json", "riccati_floor.json")}
    present = {k: v for k, v in files.items() if v is not None}
    out = ["## Results", "",
           "Generated by `python benchmarks/render_results.py` from `benchmarks/results/*.json`; "
           "do not edit by hand."]
    if not present:
        return "\n".join(out + ["", "No benchmark results yet."])
    machines = {json.dumps(v.get("machine", {}).get("cpu") if isinstance(v.get("machine"), dict)
                           else v.get("machine")) for v in present.values()}
    first = next(iter(present.values()))
    dates = sorted(str(v.get("date")) for v in present.values() if v.get("date"))
    out += ["", f"Machine: {_machine_line(first.get('machine'))}. "
                f"Runs dated {dates[0]}" + (f" to {dates[-1]}" if dates and dates[-1] != dates[0] else "")
            + ("" if len(machines) <= 1 else " (not all on the same CPU: see each part)") + ".", ""]
    head = _headlines(present)
    if head:
        out += ["**Headline numbers**", "", *head, ""]
    if "hinfnorm_speed.json" in present:
        out += _hinfnorm_speed(present["hinfnorm_speed.json"])
    if "trust.json" in present:
        out += _trust(present["trust.json"])
    if "lmi_vs_plain.json" in present:
        out += _lmi_vs_plain(present["lmi_vs_plain.json"])
    if "mixed.json" in present:
        out += _stale_note("mixed.json", present["mixed.json"]) + _mixed(present["mixed.json"], present.get("damping.json"))
        stale = _stale_note("damping.json", present["damping.json"]) if "damping.json" in present else []
        out += ["(damping: " + stale[0] + ")", ""] if stale else []
    if "compleib.json" in present:
        out += _stale_note("compleib.json", present["compleib.json"]) + _compleib(present["compleib.json"])
    if "riccati_floor.json" in present:
        out += _generic("Riccati overhead without exact evaluations (an experiment)", present["riccati_floor.json"],
                        "riccati_floor.py")
    if "riccati_speed.json" in present:
        out += _generic("Riccati speed against python-control", present["riccati_speed.json"], "riccati_speed.py",
                        columns=RICCATI_COLUMNS)
    if "lmi_speed.json" in present:
        out += _stale_note("lmi_speed.json", present["lmi_speed.json"]) + _generic("LMI speed by phase", present["lmi_speed.json"], "lmi_speed.py")
    if "scaling.json" in present:
        out += _stale_note("scaling.json", present["scaling.json"]) + _scaling(present["scaling.json"])
    if "quickstart.json" in present:
        out += _quickstart(present["quickstart.json"])
    if "cli_overhead.json" in present:
        out += _generic("The main job's imports and exit (warm)", present["cli_overhead.json"], "cli_overhead.py")
    if "sim_noise.json" in present:
        out += _generic("The simulation with and without the measurement noise", present["sim_noise.json"],
                        "sim_noise.py")
    if "manipulator.json" in present:
        out += _stale_note("manipulator.json", present["manipulator.json"]) + _manipulator(present["manipulator.json"])
    if "assumptions_speed.json" in present:
        out += _generic("Assumption report on large plants", present["assumptions_speed.json"],
                        "assumptions_speed.py")
    if "batch.json" in present:
        out += _batch(present["batch.json"])
    if "robustness/robustness.json" in present:
        out += _robustness(present["robustness/robustness.json"])
    while out and out[-1] == "":
        out.pop()
    return "\n".join(out)


def _headlines(present):
    out = []
    c = present.get("compleib.json")
    if c:
        s = c["summary"]
        t = s["tools"]
        stab = s["stabilizable_and_detectable"]
        g = s["gamma_opt_gaps"]["lmi_vs_riccati"]
        if _stale_note("compleib.json", c):
            out.append(f"- COMPleib (measured {str(c.get('date', '?'))[:10]}, before the LMI redesign; LMI "
                       "figures of the previous engine):")
        out.append(f"- COMPleib coverage (verified controller, plants with a stabilizing controller): "
                   f"LMI {t['lmi']['verified_of_stabilizable']} / {stab}, Riccati "
                   f"{t['riccati']['verified_of_stabilizable']} / {stab}, python-control "
                   f"{t['control']['verified_of_stabilizable']} / {stab}.")
        out.append(f"- LMI vs Riccati gamma_opt: median relative gap {_num(_fnum(g['median']), 2)}, worst "
                   f"{_num(_fnum(g['worst']), 2)} over {g['n']} plants ({g['within_1e-6']} within 1e-6).")
        r = s["time_ratios"]
        out.append(f"- Median time ratio on COMPleib: Riccati / python-control = "
                   f"{_num(_fnum(r['riccati/control']['median']), 3)}, LMI / python-control = "
                   f"{_num(_fnum(r['lmi/control']['median']), 3)}.")
    t = present.get("trust.json")
    if t:
        wrong = {f"{g}/{tool}": c.get("wrong gamma", 0) + c.get("norm above claim", 0) + c.get("unstable loop", 0)
                 for g, tools in (t.get("summary") or {}).items() for tool, c in tools.items()
                 if tool in ("lmi", "riccati", "lmihinf")}
        out.append("- Wrong answers of lmihinf in `trust.py` (wrong gamma, norm above claim, unstable loop): "
                   + ", ".join(f"{k} {v}" for k, v in wrong.items()) + ".")
    lp = present.get("lmi_vs_plain.json")
    if lp:
        s = lp["summary"]
        out.append(f"- LMI method against the plain elimination SDP: median time ratio {_num(s['median_ratio'], 3)} "
                   f"(target 2), gamma_opt worse than an optimal plain value on {len(s['worse_than_plain'])} of "
                   f"{s['plants']} plants, verified controller on {s['lmi_verified']}.")
    rs = present.get("riccati_speed.json")
    if rs:
        s = rs.get("summary") or {}
        if "median_ratio" in s:
            out.append(f"- `riccati_speed.py`: median time ratio Riccati / python-control = "
                       f"{_num(_fnum(s['median_ratio']), 3)} over {s.get('compared', '?')} cases"
                       + (f" (target <= {_num(s['target_ratio'])})" if "target_ratio" in s else "")
                       + (f"; on the textbook plants (n <= 6) {_num(_fnum(s['median_ratio_small']), 3)}, "
                          f"on the large ones {_num(_fnum(s['median_ratio_large']), 3)}"
                          if "median_ratio_small" in s else "") + ".")
        else:
            out += [f"- riccati_speed {k}: {v}." for k, v in _flatten(s) if "ratio" in k]
    return out


def replace_section(text, section):
    """``text`` with everything between the markers replaced by ``section``.

    Raises
    ------
    MarkersMissing
        When either marker is absent, repeated, or the end comes before the start.
    """
    i, j = text.find(START), text.find(END)
    if i < 0 or j < 0 or j < i or text.count(START) != 1 or text.count(END) != 1:
        raise MarkersMissing(
            f"README.md: expected exactly one '{START}' followed by one '{END}' line around the "
            f"Results section (found start {text.count(START)}x, end {text.count(END)}x); add them where "
            "the section should go, then re-run benchmarks/render_results.py")
    return text[: i + len(START)] + "\n" + section.rstrip("\n") + "\n" + text[j:]


def main(argv=None):
    ap = argparse.ArgumentParser(description="Render the README's Results section from benchmarks/results.")
    ap.add_argument("--readme", type=Path, default=ROOT / "README.md")
    ap.add_argument("--results", type=Path, default=HERE / "results")
    ap.add_argument("--check", action="store_true", help="exit 1 if the README is not up to date; write nothing")
    args = ap.parse_args(argv)
    if not args.readme.exists():
        print(f"error: {args.readme} does not exist", file=sys.stderr)
        return 2
    text = args.readme.read_text(encoding="utf-8")
    try:
        new = replace_section(text, render(args.results))
    except MarkersMissing as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.check:
        if new != text:
            print(f"{args.readme}: Results section is out of date", file=sys.stderr)
            return 1
        return 0
    if new != text:
        args.readme.write_text(new, encoding="utf-8")
    print(f"{args.readme}: Results section {'updated' if new != text else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
