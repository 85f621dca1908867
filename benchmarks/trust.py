"""Wrong answers, counted: lmihinf (both methods) and python-control on hard plants.

Three groups (issue 13 item 6), every answer judged by the same independent references:

- ``synthesis``: the synthesis stress family of ``tests/stress_synthesis.py``
  (``control.augw`` mixed sensitivity, near-integrator weights, ZOH-sampled, two
  realizations) -- a seeded subset unless ``--full``;
- ``compleib``: COMPleib plants (``benchmarks/data/compleib``), ``nx <= --max-nx``;
- ``norm``: the H-infinity-norm stress family of ``tests/stress_norm.py`` (lmihinf's
  ``hinfnorm`` and python-control's ``control.norm(sys, inf)``).

Synthesis tools: ``lmihinf.hinfsyn(P, method="riccati")``, ``method="lmi"`` and
``control.hinfsyn`` (SLICOT SB10AD). Every call runs in a child process with a time limit
(``_runner``: a Fortran loop cannot be interrupted). Outcomes:

``correct``
    a controller whose closed loop, formed by the textbook LFT of
    ``tests/stress_synthesis.closed_loop``, is stable and has a 30-digit norm
    (``tests/hp_reference.hp_hinfnorm``, Arb backend: a 100-state COMPleib loop in minutes
    where the mpmath backend takes hours) at most the claimed gamma (1e-8 relative), and a
    claimed optimum not above the reference level by more than ``--gamma-rtol``;
``specific error``
    an exception of the tool's own error hierarchy (``lmihinf.LmihinfError``; for
    python-control: any exception with a message -- it has no hierarchy of its own);
``wrong gamma``
    the claimed optimum is above the reference level by more than ``--gamma-rtol``
    (relative): the tool refuses a level at which a verified controller exists;
``unstable loop`` / ``norm above claim``
    the 30-digit evaluation finds the loop unstable, or its norm above the claim;
``hang``
    the time limit (``--timeout``) was reached.

The reference level of a plant is the lowest 30-digit norm of any verified controller:
each tool's, and for the synthesis family SLICOT SB10FD/SB10DD controllers probed just
above the lowest claimed optimum (``stress_synthesis.reference_gamma``). The claimed
gamma is ``result.gamma`` for lmihinf and python-control's returned closed-loop norm; the
claimed optimum is ``result.gamma_opt`` and python-control's ``gam``.

Output: ``results/trust.json``::

    {"machine", "date", "config", "rows": [{"group", "case", "tool", "outcome", "claim",
     "gamma_opt", "hp_norm", "reference", "gap", "seconds", "error"}], "summary": {group:
     {tool: {outcome: count}}}}

Usage::

    nice -n 10 python benchmarks/trust.py                # subsets (the documented run)
    python benchmarks/trust.py --groups synthesis --n-synthesis 8 --timeout 60
    python benchmarks/trust.py --groups compleib --max-nx 10 --tools riccati lmi
"""

from __future__ import annotations

import _runner  # noqa: F401  (sets the BLAS thread count before numpy loads)

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
sys.path.insert(0, str(HERE))

OUTCOMES = ("correct", "specific error", "wrong gamma", "unstable loop", "norm above claim", "hang",
            "other error", "unjudged")
TOOLS = ("riccati", "lmi", "control")
CLAIM_RTOL = 1e-8


# -- tool calls (children) ---------------------------------------------------------------
def _call_tool(tool, data, dt):
    """Run one synthesis tool; return K, claimed gamma and optimum (JSON-able)."""
    warnings.simplefilter("ignore")
    A, B, C, D = data
    if tool == "control":
        import control

        sys_ = control.ss(A, B, C, D, dt) if dt > 0 else control.ss(A, B, C, D)
        t0 = time.perf_counter()
        K, CL, gam, rcond = control.hinfsyn(sys_, _NY[0], _NU[0])
        sec = time.perf_counter() - t0
        return dict(K=[np.asarray(M).tolist() for M in (K.A, K.B, K.C, K.D)], claim=float(gam),
                    gamma_opt=float(gam), seconds=sec)
    from lmihinf import GeneralizedPlant, hinfsyn

    P = GeneralizedPlant.from_statespace((A, B, C, D, dt) if dt > 0 else (A, B, C, D), _NY[0], _NU[0])
    t0 = time.perf_counter()
    r = hinfsyn(P, method=tool)
    sec = time.perf_counter() - t0
    return dict(K=[np.asarray(M).tolist() for M in (r.K.A, r.K.B, r.K.C, r.K.D)], claim=float(r.gamma),
                gamma_opt=float(r.gamma_opt), seconds=sec)


# nmeas / ncon of the plant being run (set in the parent before forking)
_NY, _NU = [1], [1]


def _hp_loop(plant, K, ny, nu):
    import stress_synthesis as ss
    from hp_reference import hp_hinfnorm

    Acl, Bcl, Ccl, Dcl = ss.closed_loop(plant, tuple(np.asarray(M, float) for M in K), nmeas=ny, ncon=nu)
    return {"hp": float(hp_hinfnorm(Acl, Bcl, Ccl, Dcl, plant[4], dps=30, backend="arb")[0])}


def _reference(plant, start):
    import stress_synthesis as ss

    try:
        r = ss.reference_gamma(plant, start=start, max_iter=30)
    except ss.NoReference:
        return {"ref": None}
    return {"ref": float(r.gamma)}


def _norm_tool(tool, sysdata):
    warnings.simplefilter("ignore")
    A, B, C, D, dt = (np.asarray(x, float) if i < 4 else x for i, x in enumerate(sysdata))
    t0 = time.perf_counter()
    if tool == "lmihinf":
        from lmihinf import hinfnorm

        v = float(hinfnorm((A, B, C, D, dt) if dt > 0 else (A, B, C, D))[0])
    else:
        import control

        s = control.ss(A, B, C, D, dt) if dt > 0 else control.ss(A, B, C, D)
        v = float(control.norm(s, p="inf"))
    return {"value": v, "seconds": time.perf_counter() - t0}


def _norm_ref(sysdata):
    from hp_reference import hp_hinfnorm

    A, B, C, D, dt = sysdata
    return {"hp": float(hp_hinfnorm(A, B, C, D, dt, dps=30)[0])}


# -- judging -----------------------------------------------------------------------------
def _error_outcome(tool, out):
    if out["status"] == "timeout":
        return "hang"
    if out["status"] != "error":
        return "other error"
    if tool == "control":
        return "specific error" if out.get("error_message") else "other error"
    return "specific error" if "LmihinfError" in out.get("error_bases", []) else "other error"


def _judge(tool_out, hp, ref, gamma_rtol):
    v = tool_out["value"]
    if hp is None:
        return "unjudged"
    if not math.isfinite(hp):
        return "unstable loop"
    if hp > v["claim"] * (1.0 + CLAIM_RTOL):
        return "norm above claim"
    if ref is not None and v["gamma_opt"] > ref * (1.0 + gamma_rtol):
        return "wrong gamma"
    return "correct"


def _plants(groups, args):
    out = []
    if "synthesis" in groups:
        import stress_synthesis as ss

        ms = ss.members()
        if not args.full:
            rng = np.random.default_rng(20261217)
            base = [m for m in ms if m.realization == "augw"]
            pick = rng.choice(len(base), size=min(args.n_synthesis, len(base)), replace=False)
            chosen = [base[i] for i in sorted(pick)]
            ms = [x for m in chosen for x in (m, ss.Member(m.g, m.A, m.squared, m.w2, m.kind, m.dt, "similar"))]
        for m in ms:
            A, B, C, D, dt = ss.build_plant(m)
            out.append(("synthesis", m.key, (A, B, C, D), dt, 1, 1))
    if "compleib" in groups:
        import _compleib

        names = args.compleib or _compleib.names(max_nx=args.max_nx)
        for name in names:
            P = _compleib.load(name)
            B = np.hstack([P.B1, P.B2])
            C = np.vstack([P.C1, P.C2])
            D = np.block([[P.D11, P.D12], [P.D21, P.D22]])
            out.append(("compleib", name, (P.A, B, C, D), 0.0, P.ny, P.nu))
    return out


def run_synthesis(plants, args, log, rows, save):
    for group, case, data, dt, ny, nu in plants:
        _NY[0], _NU[0] = ny, nu
        tasks = [(tool, _call_tool, (tool, data, dt), {}, args.timeout) for tool in args.tools]
        outs = _runner.run_many(tasks, jobs=args.jobs)
        plant = (*data, dt)
        hps, hp_errors = {}, {}
        jt = [(tool, _hp_loop, (plant, o["value"]["K"], ny, nu), {}, args.hp_timeout)
              for tool, o in outs.items() if o["status"] == "ok"]
        for tool, o in _runner.run_many(jt, jobs=args.jobs).items():
            hps[tool] = o["value"]["hp"] if o["status"] == "ok" else None
            if o["status"] != "ok":  # the row is "unjudged": say why
                hp_errors[tool] = f"{o.get('error_class', o['status'])}: {o.get('error_message', '')[:200]}"
        verified = [hps[t] for t, o in outs.items() if o["status"] == "ok" and hps.get(t) is not None
                    and math.isfinite(hps[t]) and hps[t] <= o["value"]["claim"] * (1 + CLAIM_RTOL)]
        ref = min(verified) if verified else None
        if group == "synthesis":
            starts = [o["value"]["gamma_opt"] for o in outs.values() if o["status"] == "ok"]
            ro = _runner.run(_reference, (plant, min(starts) if starts else None), timeout=args.ref_timeout)
            if ro["status"] == "ok" and ro["value"]["ref"] is not None:
                ref = ro["value"]["ref"] if ref is None else min(ref, ro["value"]["ref"])
        for tool in args.tools:
            o = outs[tool]
            row = dict(group=group, case=case, tool=tool, reference=ref, seconds=o.get("wall"))
            if o["status"] == "ok":
                v = o["value"]
                row.update(claim=v["claim"], gamma_opt=v["gamma_opt"], hp_norm=hps.get(tool),
                           seconds=v["seconds"],
                           # relative to the reference; absolute where it is 0 (NN10: a closed
                           # loop that is zero at 30 digits)
                           gap=None if ref is None else (v["gamma_opt"] - ref) / ref if ref > 0
                           else v["gamma_opt"] - ref,
                           outcome=_judge(o, hps.get(tool), ref, args.gamma_rtol))
                if tool in hp_errors:
                    row["hp_error"] = hp_errors[tool]
            else:
                row.update(outcome=_error_outcome(tool, o),
                           error=f"{o.get('error_class', o['status'])}: {o.get('error_message', '')[:200]}")
            rows.append(row)
            log(f"{group:9s} {case:48s} {tool:8s} {row['outcome']:16s} "
                f"gap={row.get('gap') if row.get('gap') is None else format(row['gap'], '.1e')}")
        save()      # a run cut short keeps every finished plant


def run_norm(args, log, rows, save):
    import stress_norm

    for c in stress_norm.norm_family(fast=not args.full):
        sysdata = (c.A, c.B, c.C, c.D, c.dt)
        ro = _runner.run(_norm_ref, (sysdata,), timeout=args.hp_timeout)
        hp = ro["value"]["hp"] if ro["status"] == "ok" else None
        for tool in ("lmihinf", "control"):
            o = _runner.run(_norm_tool, (tool, sysdata), timeout=args.timeout)
            row = dict(group="norm", case=c.name, tool=tool, reference=hp, seconds=o.get("wall"))
            if o["status"] == "ok":
                v = o["value"]["value"]
                row.update(claim=v, seconds=o["value"]["seconds"],
                           gap=None if hp is None else (v - hp) / hp)
                row["outcome"] = ("unjudged" if hp is None else "correct"
                                  if abs(v - hp) <= 1e-8 * hp else "wrong gamma")
            else:
                row.update(outcome=_error_outcome("control" if tool == "control" else "riccati", o),
                           error=f"{o.get('error_class', o['status'])}: {o.get('error_message', '')[:200]}")
            rows.append(row)
            log(f"norm      {c.name:48s} {tool:8s} {row['outcome']}")
        save()


def summarize(rows):
    out = {}
    for r in rows:
        g = out.setdefault(r["group"], {})
        t = g.setdefault(r["tool"], {k: 0 for k in OUTCOMES})
        t[r["outcome"]] += 1
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--groups", nargs="+", default=["synthesis", "compleib", "norm"],
                    choices=["synthesis", "compleib", "norm"])
    ap.add_argument("--full", action="store_true", help="every member of the stress families")
    ap.add_argument("--n-synthesis", type=int, default=12,
                    help="augw members drawn (seeded) from the synthesis family; each also in its "
                         "second realization")
    ap.add_argument("--max-nx", type=int, default=8, help="COMPleib plants with nx <= this")
    ap.add_argument("--compleib", nargs="+", default=None,
                    help="these COMPleib plants instead of nx <= --max-nx")
    ap.add_argument("--timeout", type=float, default=120.0, help="per tool call, seconds")
    ap.add_argument("--hp-timeout", type=float, default=300.0, help="per 30-digit norm, seconds")
    ap.add_argument("--ref-timeout", type=float, default=300.0, help="per reference bisection")
    ap.add_argument("--gamma-rtol", type=float, default=1e-6,
                    help="claimed optimum above the reference by more than this: wrong gamma")
    ap.add_argument("--tools", nargs="+", default=list(TOOLS), choices=TOOLS,
                    help="synthesis tools to run (python-control's hangs cost --timeout each)")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "trust.json")
    args = ap.parse_args(argv)

    def log(msg):
        print(msg, flush=True)

    t0 = time.perf_counter()
    rows = []

    def save(done=False):
        data = dict(machine=_runner.machine_info(), date=_runner.utc_now(),
                    config=dict(groups=args.groups, full=args.full, n_synthesis=args.n_synthesis,
                                max_nx=args.max_nx, compleib=args.compleib, tools=args.tools, timeout=args.timeout,
                                gamma_rtol=args.gamma_rtol, claim_rtol=CLAIM_RTOL,
                                wall=time.perf_counter() - t0, complete=done),
                    rows=rows, summary=summarize(rows))
        _runner.write_json(args.out, _runner.jsonable(data))

    plants = _plants(args.groups, args)
    log(f"{len(plants)} synthesis plants, tools {', '.join(args.tools)}")
    if "norm" in args.groups:       # the cheap group first
        run_norm(args, log, rows, save)
    run_synthesis(plants, args, log, rows, save)
    save(done=True)
    log(f"wrote {args.out} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
