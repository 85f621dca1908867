"""The manipulator job's report: simulation metrics, ``report.json`` and ``report.md``.

The job (:mod:`lmihinf.study.manipulator`) assembles the report from the
:class:`lmihinf.study.design.Design` objects and the simulation results; this module turns
it into JSON (numbers, lists, strings; non-finite numbers as strings) and Markdown.
:func:`render_markdown` also takes a ``report.json`` read back.
"""

from __future__ import annotations

import json

import numpy as np

__all__ = ["sim_metrics", "render_markdown", "write_json", "summary"]


def sim_metrics(sim, t_transient):
    """The report's simulation numbers (lists per joint / per mode)."""
    t_end = float(sim.t[-1])
    half = t_end / 2
    after = min(t_transient, half)
    out = dict(
        simulated_time=t_end, diverged=bool(sim.diverged), t_transient=after, rms_window_start=half,
        rms_error=sim.rms_error(half).tolist(), peak_error=sim.peak_error(0.0).tolist(),
        peak_error_after_transient=sim.peak_error(after).tolist(),
        max_abs_q=sim.max_abs_q(0.0).tolist(), max_abs_q_after_transient=sim.max_abs_q(after).tolist(),
        max_abs_q_second_half=sim.max_abs_q(half).tolist(),
        peak_torque=sim.peak_torque(0.0).tolist(), peak_torque_after_transient=sim.peak_torque(after).tolist(),
        rms_torque=sim.rms_torque(half).tolist(),
        noise_std=sim.noise.std(axis=0).tolist(),
        stats={k: (float(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in sim.stats.items()})
    return out


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else str(float(x))
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def write_json(path, report):
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(_jsonable(report), fh, indent=1)


def _fmt(v, spec=".4g"):
    if v is None:
        return "n/a"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x, spec) for x in v)
    return format(v, spec)


def summary(r):
    """The few lines of the report's summary (also printed by the CLI)."""
    lines = [f"default design ({r['method']}): gamma_lmi = {_fmt(r['gamma_lmi'], '.8g')}, "
             f"gamma_riccati = {_fmt(r['gamma_riccati'], '.8g')}, gap = {_fmt(r['gap'], '.2e')}, "
             f"achieved (verified) = {_fmt(r['gamma_achieved'], '.8g')}",
             f"paper's unit weights: gamma_lmi = {_fmt(r['paper_weights_design']['gamma_lmi'], '.8g')}, "
             f"gamma_riccati = {_fmt(r['paper_weights_design']['gamma_riccati'], '.8g')}"]
    lines += spillover_lines(r)
    if "simulation" in r:
        s = r["simulation"]
        lines.append(f"simulation ({s['simulated_time']:g} s, {s['sim_modes']} modes, {r['simulated_design']} design): "
                     f"RMS tracking error (2nd half) = [{_fmt(s['rms_error'], '.3e')}] rad, "
                     f"max |q| after {s['t_transient']:g} s = [{_fmt(s['max_abs_q_after_transient'], '.3e')}], "
                     f"peak |tau| = [{_fmt(s['peak_torque'], '.3g')}] N m"
                     + (" -- DIVERGED" if s["diverged"] else ""))
    if "damped_design" in r:
        d = r["damped_design"]
        loops = d["loops"]["damped"]
        lines.append(f"damped design ({d['region']}): gamma = {_fmt(d['gamma'], '.6g')} (unconstrained "
                     f"{_fmt(d['gamma_unconstrained'], '.6g')}), min damping "
                     + ", ".join(f"{m.replace('_', ' ')} {v['min_damping']:.3g}"
                                 + ("" if v["stable"] else " UNSTABLE") for m, v in loops.items())
                     + ("" if d["requested_feasible"] else
                        f" -- requested {d['min_damping_requested']:g} infeasible, largest feasible used"))
    if "sampling_degradation" in r:
        g = r["sampling_degradation"]
        lines.append(f"sampled (Ts = {g['sample_time']:g} s): gamma {g['gamma_continuous']:.6g} -> "
                     f"{g['gamma_sampled']:.6g}, RMS error ratio [{_fmt(g['rms_ratio'], '.3g')}]")
    lines.append(f"total time {r['times']['total']:.1f} s")
    return "\n".join(lines)


_DESIGN_LABELS = (("default_design", "default design"), ("paper_weights_design", "paper's unit-weight design"),
                  ("sampled_design", "sampled design"))


def remedy(sampled=False):
    """What a user can change when a loop with the simulated robot is unstable."""
    return ("lower the performance weights (--weights), bound the closed-loop poles (--min-damping, "
            "--max-pole-speed)" + (" or shorten --sample-time" if sampled else ""))


def _spillover_text(label, sp):
    first = sp["tried"][0]
    sampled = "sampled" in label
    kind = "spectral radius" if sampled else "spectral abscissa"
    if sp["backoff"] is not None:
        return (f"{label}: controller built {sp['backoff']:.0%} above gamma_opt -- the one "
                f"{first['backoff']:.2%} above destabilized the {sp['robot_modes']}-mode robot "
                f"({kind} {first['measure']:.4g}; high gain at the modes the design model leaves out)")
    return (f"WARNING: {label}: every controller tried, up to {sp['tried'][-1]['backoff']:.0%} above gamma_opt, "
            f"destabilizes the {sp['robot_modes']}-mode robot (the returned one, {first['backoff']:.2%} above: "
            f"{kind} {first['measure']:.4g}): "
            + remedy(sampled))


def spillover_lines(r):
    """One line per design whose controller was backed off for the unmodeled modes."""
    return [_spillover_text(label, r[key]["spillover"]) for key, label in _DESIGN_LABELS
            if (r.get(key) or {}).get("spillover")]


def _design_md(title, d):
    L = [f"### {title}", "",
         "| quantity | value |", "|---|---|",
         f"| gamma_opt, LMI | {_fmt(d['gamma_lmi'], '.10g')} |",
         f"| gamma_opt, Riccati | {_fmt(d['gamma_riccati'], '.10g')} |",
         f"| relative gap | {_fmt(d['gap'], '.3e')} |",
         f"| achieved gamma of the {d['method']} controller (verified hinfnorm) | {d['gamma_achieved']:.10g} |"]
    for m, dd in d["designs"].items():
        L.append(f"| {m}: controller order, verification | {dd['controller_order']}, {dd['verification']} |")
    for m, e in d.get("errors", {}).items():
        L.append(f"| {m} | failed: {e} |")
    cl = d["closed_loop"]
    if "min_damping" in cl:
        L.append(f"| closed loop (design LFT): stable, min damping | {cl['stable']}, {cl['min_damping']:.4g} |")
    if d.get("spillover"):
        sp = d["spillover"]
        L.append("| backoffs tried for the simulated robot (backoff, gamma_design, loop stable) | "
                 + "; ".join(f"{t['backoff']:.3%}, {t['gamma_design']:.8g}, {t['stable']}" for t in sp["tried"]) + " |")
    L += ["", "Weights: `" + json.dumps(d["weights"]) + "`", ""]
    for key, label in (("robot_loop_design_model", "linearized robot, 2 modes"),
                       ("robot_loop_simulation_model", "linearized robot, simulation modes")):
        if key in d:
            t = d[key]
            slow = t.get("slowest", {})
            L.append(f"- Loop with the {label}: stable = {t['stable']}, min damping = {t['min_damping']:.4g}, "
                     + (f"slowest pole Re = {float(slow.get('real', 'nan')):.4g} (time constant "
                        f"{float(slow.get('time_constant', 'nan')):.4g} s), fastest |pole| = "
                        f"{float(t['fastest']['wn']):.4g} rad/s"
                        if slow else f"spectral radius = {t.get('spectral_radius', float('nan')):.6g}"))
    L.append("")
    return L


def _damped_md(d):
    names = dict(design_closed_loop="design LFT F_l(P, K)", robot_design_model="linearized robot, 2 modes",
                 robot_simulation_model="linearized robot, simulation modes")
    L = [f"### Damped design: poles in {d['region']}", "",
         f"Requested minimum damping {d['min_damping_requested']:g}"
         + (" (feasible)" if d["requested_feasible"] else f" infeasible; the largest feasible value "
            f"{d['min_damping_used']:.4g} was used") + f"; H-infinity channel gamma = {_fmt(d['gamma'], '.6g')} "
         f"(LMI bound {_fmt(d['gamma_bound'], '.6g')}; unconstrained design {_fmt(d['gamma_unconstrained'], '.6g')}); "
         f"all objectives verified: {d['verified']}. The region is imposed on the 2-mode robot loop (the design "
         "model with its modes as states); the simulation-mode loop is not certified.", "",
         "| loop | unconstrained: min damping, fastest [rad/s], stable | damped: min damping, fastest [rad/s], stable |",
         "|---|---|---|"]
    for m, label in names.items():
        u, v = d["loops"]["unconstrained"].get(m), d["loops"]["damped"].get(m)
        if u is None or v is None:
            continue
        cell = lambda x: f"{x['min_damping']:.4g}, {x['fastest']:.4g}, {x['stable']}"  # noqa: E731
        L.append(f"| {label} | {cell(u)} | {cell(v)} |")
    return L + [""]


def render_markdown(r):
    """The report as Markdown (what ``report.md`` contains)."""
    L = ["# H-infinity control of the macro-micro manipulator: report", "",
         f"Linearization point theta* = {tuple(r['theta_star'])}; simulated controller: {r['method']} method, "
         f"{r['simulated_design']} weights.", "", "## Summary", "", "```", r["summary"], "```", "",
         "## Designs", ""]
    L += _design_md("Default weights", r["default_design"])
    L += _design_md("The paper's unit weights", r["paper_weights_design"])
    if "sampled_design" in r:
        L += _design_md(f"Sampled-data design (Ts = {r['sampled_design']['sample_time']:g} s, ZOH)", r["sampled_design"])
    if "damped_design" in r:
        L += _damped_md(r["damped_design"])
    for key, title in (("simulation", "Nonlinear simulation"), ("simulation_sampled", "Nonlinear simulation, sampled controller")):
        if key not in r:
            continue
        s = r[key]
        nj = len(s["rms_error"])
        L += [f"## {title}", "",
              f"{s['simulated_time']:g} s, {s['sim_modes']} assumed modes, friction on, noise seed {s['seed']}, "
              f"controller {s['controller']}" + (" -- **the state diverged; run stopped**" if s["diverged"] else ""), "",
              "| joint | RMS error, 2nd half [rad] | peak error [rad] | peak error after transient [rad] | "
              "peak torque [N m] | peak torque after transient [N m] | RMS torque, 2nd half [N m] |",
              "|---|---|---|---|---|---|---|"]
        for i in range(nj):
            L.append(f"| {i + 1} | {s['rms_error'][i]:.3e} | {s['peak_error'][i]:.3g} | "
                     f"{s['peak_error_after_transient'][i]:.3e} | {s['peak_torque'][i]:.3g} | "
                     f"{s['peak_torque_after_transient'][i]:.3g} | {s['rms_torque'][i]:.3g} |")
        L += ["", f"Max |q| after the transient (t >= {s['t_transient']:g} s): [{_fmt(s['max_abs_q_after_transient'], '.3e')}]; "
              f"in the second half: [{_fmt(s['max_abs_q_second_half'], '.3e')}].", "",
              f"Integrator: {s['stats'].get('method')}, {int(s['stats'].get('segments', 0))} segments, "
              f"{int(s['stats'].get('nfev', 0))} right-hand-side evaluations, {s['stats'].get('wall_time', 0):.2f} s wall.", ""]
    if "sampling_degradation" in r:
        g = r["sampling_degradation"]
        L += ["## Sampling degradation", "",
              f"Ts = {g['sample_time']:g} s: gamma {g['gamma_continuous']:.6g} (continuous) -> {g['gamma_sampled']:.6g} "
              f"(sampled); RMS tracking error ratio sampled/continuous per joint: [{_fmt(g['rms_ratio'], '.3g')}].", ""]
    L += ["## Times per phase [s]", "", "| phase | seconds |", "|---|---|"]
    L += [f"| {k} | {v:.2f} |" for k, v in r["times"].items()]
    L += ["", "## Files", ""] + [f"- `{f}`" for f in r["files"]] + [""]
    return "\n".join(L)


