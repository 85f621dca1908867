"""The LMI method against the plain elimination SDP, side by side in one run (issue 14).

Usage: ``python benchmarks/lmi_vs_plain.py [--groups paper named random compleib]
[--compleib NAME ...] [--sizes 6 12 24 36 48] [--timeout 120]
[--out benchmarks/results/lmi_vs_plain.json]``.

Per plant, each in a child process killed after ``--timeout`` s: the plain formulation
(``tests/plain_elimination.py``: Gahinet-Apkarian (4.18)-(4.20), cvxpy + Clarabel at
default tolerances, no scaling; it shares no code with ``lmihinf.lmi``) -- its gamma,
status and wall time -- and ``hinfsyn(P, method="lmi")``: ``gamma_opt``,
``gamma_lower``, ``gamma_upper`` (the verified norm), the wall time and the phase times.
Times are the minimum of three runs in the same child when the first is under 3 s.
Reported: ``ratio`` = LMI time / plain time, ``not_worse`` = ``gamma_opt <= plain (1 +
1e-6)`` (where the plain solve ended ``optimal``), and for the random plants the
scaling exponents of both times against n (least squares on log t vs log n).
Run with ``OPENBLAS_NUM_THREADS=1``; the machine is shared, so only ratios measured in
one run are meaningful.
"""

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
from _runner import machine_info, run, utc_now, write_json  # noqa: E402

import lmihinf  # noqa: E402
from lmihinf import examples  # noqa: E402


def _plant(group, name):
    import lmi_plants

    if group == "paper":
        return lmi_plants.paper(name)
    if group == "compleib":
        return lmi_plants.compleib(name)
    if group == "random":
        return examples.random_plant(int(name), 3, 2, 3, 2, rng=np.random.default_rng(int(name)), n_unstable=2)
    return dict(dc_motor=lmi_plants.dc_motor, sb10fd_square=lmi_plants.sb10fd_square,
                sks_sampled=lambda: lmi_plants.sampled_mixed_sensitivity("S/KS"),
                sks_sampled_similar=lambda: lmi_plants.sampled_mixed_sensitivity("S/KS", realization="similar"),
                sksT_sampled=lambda: lmi_plants.sampled_mixed_sensitivity("S/KS/T"),
                sksT_sampled_similar=lambda: lmi_plants.sampled_mixed_sensitivity("S/KS/T", realization="similar"),
                sp211=examples.mixed_sensitivity_sp211,
                sp211_similar=lambda: lmi_plants.continuous_mixed_sensitivity("similar"),
                sb10fd=examples.sb10fd_example)[name]()


def _timed(fn, repeat_below=3.0, repeats=3):
    """``(first result, wall time)``: the minimum of ``repeats`` runs when the first takes
    less than ``repeat_below`` s (the machine is shared; small plants are noisy)."""
    t0 = time.perf_counter()
    out = fn()
    times = [time.perf_counter() - t0]
    while times[0] < repeat_below and len(times) < repeats:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return out, min(times)


def _plain(group, name):
    from plain_elimination import plain_gamma_plant

    P = _plant(group, name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (g, status), t = _timed(lambda: plain_gamma_plant(P))
    return dict(gamma_plain=g, status_plain=status, t_plain=t, nx=P.nx)


def _lmi(group, name):
    P = _plant(group, name)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r, t = _timed(lambda: lmihinf.hinfsyn(P, method="lmi"))
    s = r.stats
    return dict(gamma_opt=r.gamma_opt, gamma_lower=r.gamma_lower, gamma_upper=r.gamma_upper, t_lmi=t,
                times=s["times"], source=s.get("gamma_opt_source"), polish=s.get("polish"),
                controller_source=s.get("controller_source"),
                solves=len(s["solves"]), controller_solves=sum(x["phase"] == "controller" for x in s["solves"]),
                warnings=[str(w.message)[:200] for w in caught][:3])


def _row(group, name, timeout):
    row = dict(group=group, name=str(name))
    for task, key in ((_plain, "plain"), (_lmi, "lmi")):
        out = run(task, (group, name), timeout=timeout)
        if out["status"] == "ok":
            row.update(out["value"])
        else:
            row[f"{key}_error"] = f"{out['status']}: {out.get('error_class')}: {out.get('error_message')}"[:240]
            row[f"t_{key}"] = out.get("wall")
    if "gamma_opt" in row and "plain_error" not in row and row.get("t_plain"):
        row["ratio"] = row["t_lmi"] / row["t_plain"]  # both finished
    if "gamma_opt" in row and row.get("status_plain") == "optimal":
        row["not_worse"] = bool(row["gamma_opt"] <= row["gamma_plain"] * (1 + 1e-6))
    if "gamma_opt" in row and row.get("gamma_lower") is not None:
        row["bracket_ok"] = bool(row["gamma_lower"] <= row["gamma_opt"] <= row["gamma_upper"] * (1 + 1e-12))
    return row


def _exponent(rows, key):
    pts = [(r["nx"], r[key]) for r in rows if r["group"] == "random" and "ratio" in r]
    if len(pts) < 2:
        return None
    n, t = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(n, t, 1)[0])


def _summary(rows):
    lmi_ok = [r for r in rows if "gamma_opt" in r]
    return dict(
        plants=len(rows), lmi_verified=len(lmi_ok),
        lmi_failed={f"{r['group']}:{r['name']}": r["lmi_error"] for r in rows if "lmi_error" in r},
        worse_than_plain=[f"{r['group']}:{r['name']}" for r in rows if r.get("not_worse") is False],
        bracket_violations=[f"{r['group']}:{r['name']}" for r in rows if r.get("bracket_ok") is False],
        gamma_lower_available=sum(r.get("gamma_lower") is not None for r in lmi_ok),
        median_ratio=float(np.median([r["ratio"] for r in rows if "ratio" in r])) if any("ratio" in r for r in rows) else None,
        ratio={f"{r['group']}:{r['name']}": r["ratio"] for r in rows if "ratio" in r},
        exponent_plain=_exponent(rows, "t_plain"), exponent_lmi=_exponent(rows, "t_lmi"),
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--groups", nargs="+", default=["paper", "named", "random"],
                    choices=("paper", "named", "random", "compleib"))
    ap.add_argument("--compleib", nargs="*", default=None, help="COMPleib names (default: all with nx <= 60)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[6, 12, 24, 36, 48])
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--out", default=str(HERE / "results" / "lmi_vs_plain.json"))
    a = ap.parse_args()
    todo = []
    for g in a.groups:
        if g == "paper":
            todo += [("paper", "paper"), ("paper", "default")]
        elif g == "named":
            todo += [("named", k) for k in ("sb10fd", "sb10fd_square", "dc_motor", "sp211", "sp211_similar",
                                            "sks_sampled", "sks_sampled_similar", "sksT_sampled",
                                            "sksT_sampled_similar")]
        elif g == "random":
            todo += [("random", n) for n in a.sizes]
        else:
            import _compleib

            todo += [("compleib", n) for n in (a.compleib or _compleib.names(max_nx=60))]
    rows = []
    print("| plant | nx | plain gamma (status) | t plain | gamma_opt | gamma_lower | gamma_upper | t lmi | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for g, name in todo:
        r = _row(g, name, a.timeout)
        rows.append(r)
        f = lambda k, spec=".8g": "-" if r.get(k) is None else format(r[k], spec)  # noqa: E731
        print(f"| {g}:{name} | {r.get('nx', '-')} | {f('gamma_plain')} ({r.get('status_plain', r.get('plain_error', '')[:30])}) | "
              f"{f('t_plain', '.2f')} | {f('gamma_opt')} | {f('gamma_lower')} | {f('gamma_upper')} | "
              f"{f('t_lmi', '.2f')} | {f('ratio', '.1f')} | {r.get('lmi_error', '')[:80]}", flush=True)
        write_json(a.out, dict(machine=machine_info(), date=utc_now(), config=vars(a), rows=rows,
                               summary=_summary(rows)))


if __name__ == "__main__":
    main()
