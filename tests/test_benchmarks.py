"""Fast tests of the benchmark machinery: shipped data, loader, harness, summary, renderer.

The benchmarks themselves (timings, COMPleib runs) are scripts, never tests.
"""

import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import _compleib  # noqa: E402
import _runner  # noqa: E402
import compleib  # noqa: E402
import render_results  # noqa: E402

import lmihinf  # noqa: E402

BLOCKS = ("A", "B1", "B", "C1", "C", "D11", "D12", "D21")


# -- data and loader -------------------------------------------------------------------------

def test_data_index_matches_archive():
    idx = _compleib.index()
    assert len(idx) == 150
    assert len({e["name"] for e in idx}) == 150
    arc = np.load(_compleib.DATA_DIR / "compleib.npz")
    assert set(arc.files) == {f"{e['name']}__{b}" for e in idx for b in BLOCKS}
    assert len(_compleib.names(60)) == sum(1 for e in idx if e["nx"] <= 60)


def test_data_size_stays_small_in_git():
    size = sum(p.stat().st_size for p in _compleib.DATA_DIR.iterdir())
    assert size < 10 * 2**20


@pytest.mark.parametrize("name", _compleib.names(60))
def test_every_default_plant_loads_with_its_dimensions(name):
    P = _compleib.load(name)
    e = next(e for e in _compleib.index() if e["name"] == name)
    assert (P.nx, P.nw, P.nu, P.nz, P.ny) == tuple(e[k] for k in ("nx", "nw", "nu", "nz", "ny"))
    assert P.dt == 0.0
    assert not np.any(P.D22)


def test_loader_maps_compleib_convention_and_round_trips():
    raw = _compleib.load_blocks("AC4")
    P = _compleib.load("AC4")
    for ours, theirs in (("A", "A"), ("B1", "B1"), ("B2", "B"), ("C1", "C1"), ("C2", "C"),
                         ("D11", "D11"), ("D12", "D12"), ("D21", "D21")):
        np.testing.assert_array_equal(getattr(P, ours), raw[theirs])
    Q = lmihinf.GeneralizedPlant.from_statespace(P.to_statespace(), P.ny, P.nu)
    assert Q == P


def test_loader_unknown_name_says_so():
    with pytest.raises(KeyError, match="no COMPleib plant called 'NOPE'"):
        _compleib.load("NOPE")


# -- harness -------------------------------------------------------------------------------------

def _sleep(seconds):
    time.sleep(seconds)
    return {"slept": seconds}


def _raise_infeasible():
    raise lmihinf.InfeasibleError("(A, B2) is not stabilizable: mode 0.5 uncontrollable")


def _die():
    os._exit(3)


def test_runner_ok_path_returns_value_and_memory():
    out = _runner.run(_sleep, (0.01,), timeout=20)
    assert out["status"] == "ok"
    assert out["value"] == {"slept": 0.01}
    assert out["maxrss_kb"] > 0


def test_runner_timeout_kills_child_quickly():
    t0 = time.perf_counter()
    out = _runner.run(_sleep, (60,), timeout=0.5)
    assert out["status"] == "timeout"
    assert out["error_class"] == "Timeout"
    assert time.perf_counter() - t0 < 10
    assert 0.5 <= out["wall"] < 10


def test_runner_reports_library_error_class():
    out = _runner.run(_raise_infeasible, timeout=20)
    assert out["status"] == "error"
    assert out["error_class"] == "InfeasibleError"
    assert "LmihinfError" in out["error_bases"]
    assert "not stabilizable" in out["error_message"]


def test_runner_reports_crash():
    out = _runner.run(_die, timeout=20)
    assert out["status"] == "crashed"
    assert "code 3" in out["error_message"]


def test_run_many_two_jobs_keeps_every_result():
    seen = []
    tasks = [(k, _sleep, (0.01 * k,), None, 20) for k in range(4)] + [("t", _sleep, (60,), None, 0.5)]
    res = _runner.run_many(tasks, jobs=2, on_done=lambda k, o: seen.append(k))
    assert sorted(seen, key=str) == sorted(res, key=str) == sorted([0, 1, 2, 3, "t"], key=str)
    assert all(res[k]["status"] == "ok" for k in range(4))
    assert res["t"]["status"] == "timeout"


def test_jsonable_non_finite_and_numpy():
    data = _runner.jsonable({"a": np.float64(np.inf), "b": np.int64(3), "c": np.array([1.0, np.nan])})
    assert data == {"a": "inf", "b": 3, "c": [1.0, "nan"]}
    json.dumps(data, allow_nan=False)
    assert _runner.as_float(data["a"]) == np.inf


# -- summary and renderer on a synthetic results file -----------------------------------------------

def _ok(gamma_opt, achieved, time_s, verified=True, stable=True):
    return {"status": "ok", "wall": time_s + 0.1,
            "value": {"gamma_opt": gamma_opt, "gamma": achieved, "achieved": achieved, "time": time_s,
                      "stable": stable, "verified": verified}}


def _err(cls, msg, wall=0.2):
    return {"status": "error" if cls != "Timeout" else "timeout", "error_class": cls,
            "error_message": msg, "wall": wall}


def _assumptions(regular, stabilizable):
    return {"status": "ok", "wall": 0.01,
            "value": {"regular": regular, "stabilizable": stabilizable, "detectable": True,
                      "failed": [] if regular else ["D12 full column rank"]}}


def _synthetic_plants():
    dims = {"nx": 4, "nw": 2, "nu": 1, "nz": 2, "ny": 1}
    return {
        "P1": {"dims": dims, "assumptions": _assumptions(True, True),
               "tools": {"lmi": _ok(2.0, 2.01, 1.0), "riccati": _ok(2.0 * (1 + 4e-7), 2.002, 0.01),
                         "control": _ok(2.0, 2.0, 0.1)}},
        "P2": {"dims": dims, "assumptions": _assumptions(False, True),
               "tools": {"lmi": _ok(3.0, 3.03, 2.0),
                         "riccati": _err("AssumptionError", "D12 does not have full column rank"),
                         "control": _err("Timeout", "no result within 10 s", wall=10.0)}},
        "P3": {"dims": dims, "assumptions": _assumptions(False, False),
               "tools": {"lmi": _err("InfeasibleError", "(A, B2) is not stabilizable"),
                         "riccati": _err("InfeasibleError", "(A, B2) is not stabilizable"),
                         "control": _ok(1.0, float("inf"), 0.3, verified=False, stable=False)}},
    }


def test_summary_counts_on_synthetic_records():
    s = compleib.summarize(_synthetic_plants())
    assert s["plants"] == 3 and s["stabilizable_and_detectable"] == 2 and s["regular"] == 1
    assert s["tools"]["lmi"]["verified"] == 2
    assert s["tools"]["lmi"]["verified_of_stabilizable"] == 2
    assert s["tools"]["riccati"]["errors"] == {"AssumptionError": 1, "InfeasibleError": 1}
    assert s["tools"]["control"]["unstable"] == 1
    assert s["tools"]["control"]["errors"] == {"Timeout": 1}
    assert s["lmi_failures_on_stabilizable"] == {}
    assert list(s["lmi_failures_other"]) == ["P3"]
    g = s["gamma_opt_gaps"]["lmi_vs_riccati"]
    assert g["n"] == 1 and g["within_1e-6"] == 1
    np.testing.assert_allclose(g["worst"], 4e-7, rtol=1e-6)
    np.testing.assert_allclose(s["time_ratios"]["riccati/control"]["median"], 0.1, rtol=1e-12)
    np.testing.assert_allclose(s["time_ratios"]["lmi/riccati"]["median"], 100.0, rtol=1e-12)
    np.testing.assert_allclose(s["total_task_wall_s"], 1.1 + 2.1 + 0.2 + 10.0 + 0.2 + 0.2 + 0.01 * 3
                               + 0.11 + 0.2 + 0.4, rtol=1e-12)


def _write_results(tmp_path):
    plants = _synthetic_plants()
    data = {"machine": {"cpu": "Test CPU", "cores": 2, "versions": {"python": "3.x", "numpy": "9"}},
            "date": "2026-01-01T00:00:00Z", "config": {"timeout": 10.0, "max_nx": 60},
            "plants": plants, "summary": compleib.summarize(plants), "rows": compleib.rows(plants)}
    results = tmp_path / "results"
    _runner.write_json(results / "compleib.json", data)
    _runner.write_json(results / "riccati_speed.json", {
        "machine": "Test CPU", "date": "2026-01-02T00:00:00Z",
        "rows": [{"n": 4, "riccati_s": 0.01, "control_s": 0.2}], "summary": {"median_ratio": 0.05}})
    return results


def test_renderer_replaces_only_the_marked_section_idempotently(tmp_path):
    results = _write_results(tmp_path)
    readme = tmp_path / "README.md"
    before, after = "# Title\n\nIntro.\n\n", "\n\n## License\nBSD\n"
    readme.write_text(before + f"{render_results.START}\nold text\n{render_results.END}" + after)
    assert render_results.main(["--readme", str(readme), "--results", str(results)]) == 0
    text = readme.read_text()
    assert text.startswith(before) and text.endswith(after)
    assert "old text" not in text
    section = text.split(render_results.START)[1].split(render_results.END)[0]
    assert "Test CPU" in section and "2026-01-01" in section
    assert "LMI 2 / 2" in section and "python-control 1 / 2" in section
    assert "median_ratio: 0.05" in section
    assert render_results.main(["--readme", str(readme), "--results", str(results), "--check"]) == 0
    assert render_results.main(["--readme", str(readme), "--results", str(results)]) == 0
    assert readme.read_text() == text


def test_renderer_without_markers_fails_clearly(tmp_path, capsys):
    results = _write_results(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text("# Title\n")
    assert render_results.main(["--readme", str(readme), "--results", str(results)]) == 2
    assert "<!-- results:start -->" in capsys.readouterr().err
    assert readme.read_text() == "# Title\n"
    with pytest.raises(render_results.MarkersMissing, match="results:end"):
        render_results.replace_section("x", "y")


def test_fit_exponent_recovers_a_power_law():
    import scaling

    ns = [4, 8, 16, 32, 64]
    rng = np.random.default_rng(7)
    ts = [2e-4 * n**2.7 * np.exp(0.01 * rng.standard_normal()) for n in ns]
    fit = scaling.fit_exponent(ns, ts, n_min=8)
    assert fit["n_points"] == 4 and fit["n_range"] == [8, 64]
    np.testing.assert_allclose(fit["exponent"], 2.7, atol=0.05)
    assert scaling.fit_exponent([4, 8], [1.0, float("nan")], n_min=1) is None


def test_renderer_scaling_and_manipulator_sections(tmp_path):
    results = tmp_path / "results"
    fit = {"exponent": 3.04, "log_c": -9.0, "n_points": 3, "n_range": [8, 32], "rms_log_residual": 0.1}
    _runner.write_json(results / "scaling.json", {
        "machine": "Test CPU", "date": "2026-01-03T00:00:00Z", "config": {"sizes": [8, 16, 32], "fit_from": 8},
        "figure": "benchmarks/results/scaling.png",
        "summary": {"fits": {"random": {"lmi": fit, "riccati": None, "control": None}, "compleib": {}}},
        "rows": [{"n": 8, "tool": "lmi", "status": "ok", "time": 0.5, "wall": 0.6},
                 {"n": 8, "tool": "control", "status": "timeout", "time": "nan", "wall": 20.0}]})
    _runner.write_json(results / "manipulator.json", {
        "machine": "Test CPU", "date": "2026-01-04T00:00:00Z", "config": {"t_final": 100.0, "sim_modes": 4},
        "rows": [{"phase": "derivation_cold", "status": "ok", "time_s": 2.5, "peak_rss_MB": 210.0}]})
    section = render_results.render(results)
    assert "| lmihinf LMI | 3.04 (3 points, n 8-32) |" in section
    assert "| 8 | 0.5 |  | timeout (20) |" in section
    assert "| derivation_cold | ok | 2.5 | 210 |" in section
    assert "2026-01-03" in section and "2026-01-04" in section


def test_renderer_quickstart_section(tmp_path):
    import quickstart

    results = tmp_path / "results"
    times = {"simulation": 9.0, "compile_wait": 0.0}
    _runner.write_json(results / "quickstart.json", {
        "machine": "Test CPU", "date": "2026-01-05T00:00:00Z", "loadavg_at_start": [0.5, 0.4, 0.3],
        "config": {"rev": "abc1234", "pip_cache": "empty"},
        "summary": {"install (venv + pip) [s]": 40.0, "job cold [s]": 12.0, "job warm [s]": 11.0,
                    "job cold / warm": 12.0 / 11.0, "command 1 [s]": 52.0, "integrator (cold job)": "compiled",
                    "kernels built with the wheel": "lmihinf: simulator kernels precompiled in 8.0 s"},
        "rows": [{"step": "job_cold", "times": times, "warnings": []},
                 {"step": "job_warm", "times": dict(times, simulation=8.5), "warnings": []}]})
    section = render_results.render(results)
    assert "Cold / warm 1.09" in section and "integrator compiled" in section
    assert "| simulation | 9 | 8.5 |" in section and "No warning printed (in 2 jobs)." in section
    # several (cold, warm) pairs: the median ratio, each pair's, the warm jobs' median
    data = json.loads((results / "quickstart.json").read_text())
    data["summary"].update({"job cold / warm": 1.02, "job cold / warm, each pair": [1.09, 1.02, 0.95],
                            "job warm, median [s]": 11.5, "pairs": 3})
    data["rows"] += [{"step": "job_cold_1", "times": times, "warnings": []},
                     {"step": "job_warm_1", "times": times, "warnings": ["lmihinf: warning: x"]}]
    _runner.write_json(results / "quickstart.json", data)
    section = render_results.render(results)
    assert "over 3 pairs of jobs" in section and "median 1.02" in section
    assert "each pair: 1.09, 1.02, 0.95" in section and "warm job median 11.5 s" in section
    assert "Warnings printed: 1 (in 4 jobs)." in section   # a later pair's warning counts too
    assert quickstart._integrator({"simulation": {"stats": {"method": "compiled"}}}) == "compiled"
    assert quickstart._integrator({}) is None


@pytest.mark.parametrize("name", ["NN5", "NN7"])
def test_lmi_recovers_from_either_null_space_basis_failing(name):
    """COMPleib NN7: Clarabel returns no iterate with the sparse null-space bases; NN5 did with
    the orthonormal ones. The elimination SDP falls back from the first to the second."""
    import warnings

    import lmihinf

    P = _compleib.load(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lmihinf.NumericalWarning)
        r = lmihinf.hinfsyn(P, method="lmi")
    assert r.verification.passed
    # some elimination solve gave an iterate (plain, orthonormal bases, or scaled, either)
    assert any(s["phase"] == "gamma_opt" and s.get("gamma") is not None for s in r.stats["solves"])
