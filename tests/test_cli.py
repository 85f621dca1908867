"""The command line: error paths (exit code 2, messages naming the option / file / array)
and ``lmihinf synth`` on plants stored as .npz, .mat and .json."""

import gc
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import lmihinf
import lmihinf.cli
import lmihinf.examples
from lmihinf._io import PlantFileError, read_plant
from lmihinf.cli import main

_ROOT = Path(__file__).resolve().parents[1]


def small_plant():
    """A regular 3-state plant (D12 full column rank, D21 full row rank, no axis zeros)."""
    A = np.array([[-1.0, 2.0, 0.0], [0.0, -0.5, 1.0], [1.0, 0.0, -2.0]])
    B1 = np.array([[1.0, 0.0], [0.0, 0.0], [0.5, 0.0]])
    B2 = np.array([[0.0], [1.0], [0.3]])
    C1 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    D12 = np.array([[0.0], [1.0]])
    C2 = np.array([[0.0, 1.0, 1.0]])
    D21 = np.array([[0.0, 1.0]])
    return lmihinf.GeneralizedPlant(A, B1, B2, C1, C2, D12=D12, D21=D21)


def _run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    return exc.value.code, capsys.readouterr().err


def cli(*argv, cwd=None):
    """Run the console script (``python -m lmihinf``) in a subprocess."""
    return subprocess.run([sys.executable, "-m", "lmihinf", *map(str, argv)], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


def messages(stderr):
    """stderr's lines without those of ``synth``'s progress line, which a design slower than
    ``lmihinf._synth.PROGRESS_DELAY`` draws (2.0-2.1 s for a 3-state plant on the loaded
    CI machine, its first imports included): the lines the user's messages are on."""
    lines = stderr.replace("\r", "\n").strip().splitlines()
    return [ln for ln in lines if ln.strip() and not ln.startswith(("designing (", "crosscheck ("))]


def assert_user_error(proc, *needles):
    """Exit 2, exactly one line on stderr containing every needle, no traceback, nothing on stdout."""
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "Errno" not in proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert proc.stdout == ""
    return lines[0]


@pytest.mark.parametrize("argv, needle", [
    (["manipulator", "--t-final", "-3"], "argument --t-final: expected a finite number > 0"),
    (["manipulator", "--t-final", "abc"], "argument --t-final: expected a number"),
    (["manipulator", "--modes", "0"], "argument --modes: expected an integer in 1..8"),
    (["manipulator", "--method", "hamilton"], "invalid choice: 'hamilton'"),
    (["manipulator", "--sample-time", "0"], "argument --sample-time: expected a finite number > 0"),
    (["manipulator", "--weights", "{not json"], "argument --weights: invalid JSON"),
    (["manipulator", "--weights", "/nonexistent/w.json"], "neither inline JSON nor an existing JSON file"),
    (["manipulator", "--weights", "[1, 2]"], "neither inline JSON"),
    (["synth", "p.npz", "--nmeas", "0"], "argument --nmeas: expected an integer >= 1"),
    (["synth", "p.npz", "--gamma", "-1"], "argument --gamma: expected a finite number > 0"),
])
def test_bad_option_values_exit_2(argv, needle, capsys):
    code, err = _run(argv, capsys)
    assert code == 2
    assert needle in err


def test_weights_with_unknown_group_exit_2(tmp_path, capsys):
    code, err = _run(["manipulator", "--out", str(tmp_path), "--weights", '{"w_z": 1.0}', "--quiet"], capsys)
    assert code == 2
    assert "argument --weights: unknown group(s) 'w_z'" in err


def test_weights_with_bad_value_exit_2(tmp_path, capsys):
    wfile = tmp_path / "w.json"
    wfile.write_text(json.dumps({"e": -1}))
    code, err = _run(["manipulator", "--out", str(tmp_path), "--weights", str(wfile), "--quiet"], capsys)
    assert code == 2
    assert "argument --weights: group 'e': expected a number > 0 or a list of 3 numbers > 0, found -1" in err


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "manipulator" in capsys.readouterr().err


def _write(path, P, kind):
    blocks = {k: np.asarray(v) for k, v in P.blocks.items()}
    if kind == "npz":
        np.savez(path, **blocks)
    elif kind == "mat":
        scipy.io.savemat(path, blocks)
    elif kind == "json":
        path.write_text(json.dumps({k: v.tolist() for k, v in blocks.items()}))
    elif kind == "abcd":
        ss = P.to_statespace()
        np.savez(path, A=ss.A, B=ss.B, C=ss.C, D=ss.D)


@pytest.mark.parametrize("kind", ["npz", "mat", "json", "abcd"])
def test_read_plant_round_trip(tmp_path, kind):
    P = small_plant()
    path = tmp_path / ("plant." + ("npz" if kind == "abcd" else kind))
    _write(path, P, kind)
    Q = read_plant(path, nmeas=1, ncon=1) if kind == "abcd" else read_plant(path)
    assert Q == P


def test_read_plant_errors_name_file_and_array(tmp_path):
    P = small_plant()
    with pytest.raises(PlantFileError, match="no such file"):
        read_plant(tmp_path / "missing.npz")
    bad = tmp_path / "plant.txt"
    bad.write_text("A = 1")
    with pytest.raises(PlantFileError, match=r"unsupported extension '\.txt'"):
        read_plant(bad)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"this is not a zip file")
    with pytest.raises(PlantFileError, match=r"garbage\.npz: cannot be read as a \.npz file"):
        read_plant(garbage)
    blocks = {k: np.asarray(v) for k, v in P.blocks.items()}
    no_c2 = tmp_path / "noc2.npz"
    np.savez(no_c2, **{k: v for k, v in blocks.items() if k != "C2"})
    with pytest.raises(PlantFileError, match=r"noc2\.npz: missing array 'C2'"):
        read_plant(no_c2)
    wrong = tmp_path / "wrong.npz"
    np.savez(wrong, **dict(blocks, B1=np.ones((2, 2))))
    with pytest.raises(PlantFileError, match=r"wrong\.npz: B1: expected \(3, 2\) rows matching A, found \(2, 2\)"):
        read_plant(wrong)
    js = tmp_path / "ragged.json"
    js.write_text(json.dumps({"A": [[1, 2], [3]], "B1": [[1]], "B2": [[1]], "C1": [[1]], "C2": [[1]]}))
    with pytest.raises(PlantFileError, match=r"ragged\.json: array 'A' is not a \(rectangular\) list"):
        read_plant(js)
    abcd = tmp_path / "abcd.npz"
    _write(abcd, P, "abcd")
    with pytest.raises(PlantFileError, match="needs --nmeas and --ncon"):
        read_plant(abcd)
    with pytest.raises(PlantFileError, match=r"abcd\.npz: --nmeas: expected 1 <= nmeas <= 2"):
        read_plant(abcd, nmeas=3, ncon=1)
    with pytest.raises(PlantFileError, match=r"--ncon 2 does not match the file's blocks \(ncon = 1 from B2\)"):
        read_plant(_saved(tmp_path, P), ncon=2)


def _saved(tmp_path, P):
    path = tmp_path / "ok.npz"
    _write(path, P, "npz")
    return path


def test_synth_cli_error_exit_codes(tmp_path, capsys):
    code = main(["synth", str(tmp_path / "nope.json"), "--out", str(tmp_path / "o")])
    assert code == 2
    assert "nope.json: no such file" in capsys.readouterr().err
    wrong = tmp_path / "wrong.npz"
    blocks = {k: np.asarray(v) for k, v in small_plant().blocks.items()}
    np.savez(wrong, **dict(blocks, C2=np.ones((1, 4))))
    assert main(["synth", str(wrong), "--out", str(tmp_path / "o")]) == 2
    assert "wrong.npz: C2: expected (1, 3) columns matching A, found (1, 4)" in capsys.readouterr().err


@pytest.mark.parametrize("kind, method", [("npz", "riccati"), ("mat", "lmi"), ("json", "riccati"), ("abcd", "lmi")])
def test_synth_writes_verified_controller(tmp_path, kind, method, capsys):
    P = small_plant()
    path = tmp_path / ("plant." + ("npz" if kind == "abcd" else kind))
    _write(path, P, kind)
    out = tmp_path / "out"
    argv = ["synth", str(path), "--method", method, "--out", str(out), "--crosscheck"]
    if kind == "abcd":
        argv += ["--nmeas", "1", "--ncon", "1"]
    assert main(argv) == 0
    rep = json.loads((out / "report.json").read_text())
    data = np.load(out / "controller.npz")
    K = (data["A"], data["B"], data["C"], data["D"])
    norm, _ = lmihinf.hinfnorm(P.lft(K))
    # the file's controller achieves the reported, verified gamma
    np.testing.assert_allclose(norm, rep["gamma_achieved"], rtol=1e-8)
    assert rep["verified"] is True
    assert rep["gamma_achieved"] >= rep["gamma_opt"] * (1 - 1e-9)
    assert rep["crosscheck"]["gap"] < 1e-5
    assert (out / "report.md").read_text().startswith("# lmihinf synth report")


@pytest.mark.parametrize("method", ["lmi", "riccati"])
def test_synth_shows_progress_of_a_long_design(tmp_path, method, monkeypatch, capsys):
    # issue 18 item 4: a design that runs longer than PROGRESS_DELAY shows what it is doing
    # and for how long (the delay set to 0 here: every design is "long"); --quiet none
    import lmihinf._synth

    monkeypatch.setattr(lmihinf._synth, "PROGRESS_DELAY", 0.0)
    monkeypatch.setattr(lmihinf._synth, "_REDRAW", 0.001)
    path = _plant_file(tmp_path)
    assert main(["synth", str(path), "--method", method, "--out", str(tmp_path / "o")]) == 0
    out, err = capsys.readouterr()
    lines = err.replace("\r", "\n").splitlines()
    assert any(ln.startswith(f"designing ({method}, 3 states)") for ln in lines), err
    assert err.rstrip().splitlines()[-1].split("\r")[-1].startswith(f"designing ({method}, 3 states): done in ")
    assert f"{method}: gamma_opt = " in out and "designing" not in out
    assert main(["synth", str(path), "--method", method, "--out", str(tmp_path / "q"), "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
    # a design that fails: its line ends "stopped", then the error's own line
    assert main(["synth", str(path), "--method", "riccati", "--gamma", "1e-6", "--out", str(tmp_path / "f")]) == 1
    err = capsys.readouterr().err.replace("\r", "\n")
    assert "s, stopped" in err and err.rstrip().splitlines()[-1].startswith("lmihinf: error: InfeasibleError")


def test_synth_progress_detail_names_phase_and_sdp():
    from lmihinf._synth import _describe

    assert _describe("gamma_opt", dict(path=("gamma_opt",))) == "gamma opt"
    assert _describe("sdp", dict(path=("gamma_opt",), variables=73, psd_cones=[7, 7, 12])) == \
        "gamma opt: SDP of 73 unknowns (PSD blocks 7, 7, 12)"
    assert _describe("assumptions", dict(path=("gamma_opt", "assumptions"))) == "gamma opt > assumptions"
    assert _describe("verify", dict(path=())) == "verify"


def test_synth_suboptimal_gamma(tmp_path):
    P = small_plant()
    path = _saved(tmp_path, P)
    opt = lmihinf.hinfsyn(P, method="riccati").gamma_opt
    out = tmp_path / "out"
    assert main(["synth", str(path), "--method", "riccati", "--gamma", str(2 * opt), "--out", str(out), "--quiet"]) == 0
    rep = json.loads((out / "report.json").read_text())
    assert rep["gamma_achieved"] < 2 * opt
    assert main(["synth", str(path), "--method", "riccati", "--gamma", str(0.5 * opt), "--out", str(out),
                 "--quiet"]) == 1


def test_python_dash_m_is_the_same_cli(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "lmihinf", "manipulator", "--modes", "99"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "--modes: expected an integer in 1..8" in proc.stderr


# --- issue 18: every user error is one line naming the option or file, exit 2, no traceback ---

def _plant_file(tmp_path, name="plant.npz", **changes):
    blocks = {k: np.asarray(v) for k, v in small_plant().blocks.items()}
    blocks.update(changes)
    path = tmp_path / name
    np.savez(path, **{k: v for k, v in blocks.items() if v is not None})
    return path


@pytest.mark.parametrize("argv, needles", [
    # manipulator: every option
    (["manipulator", "--method", "x"], ["argument --method: invalid choice: 'x'"]),
    (["manipulator", "--t-final", "nan"], ["argument --t-final: expected a finite number > 0"]),
    (["manipulator", "--t-final", "inf"], ["argument --t-final: expected a finite number > 0"]),
    (["manipulator", "--modes", "9"], ["argument --modes: expected an integer in 1..8, found 9"]),
    (["manipulator", "--modes", "two"], ["argument --modes: expected an integer, found 'two'"]),
    (["manipulator", "--seed", "-1"], ["argument --seed: expected an integer in 0..4294967295"]),
    (["manipulator", "--seed", str(2**32)], ["argument --seed: expected an integer in 0..4294967295"]),
    (["manipulator", "--weights", '{"w_q": [0.1, 0.2, 0.3, 0.4, 0.5]}'],
     ["argument --weights: group 'w_q': expected a number > 0 or a list of 4 numbers > 0"]),
    (["manipulator", "--weights", '{"e": [1, 2]}'], ["argument --weights: group 'e'", "list of 3 numbers"]),
    (["manipulator", "--weights", '{"e": "big"}'], ["argument --weights: group 'e'", '"big"']),
    (["manipulator", "--weights", '{"e": true}'], ["argument --weights: group 'e'"]),
    (["manipulator", "--weights", '{"e": {"a": 1}}'], ["argument --weights: group 'e'"]),
    (["manipulator", "--weights", '{"e": 0}'], ["argument --weights: group 'e'", "> 0"]),
    (["manipulator", "--weights", '{"E": 1}'], ["argument --weights: unknown group(s) 'E'"]),
    (["manipulator", "--sample-time", "-0.1"], ["argument --sample-time: expected a finite number > 0"]),
    (["manipulator", "--sample-time", "5", "--t-final", "5"], ["--sample-time: expected a sampling time below "
                                                               "--t-final (5 s), found 5"]),
    (["manipulator", "--min-damping", "1"], ["argument --min-damping: expected a damping ratio in [0, 1)"]),
    (["manipulator", "--min-damping", "-0.1"], ["argument --min-damping: expected a finite number"]),
    (["manipulator", "--max-pole-speed", "0"], ["argument --max-pole-speed: expected a finite number > 0"]),
    (["manipulator", "--bogus"], ["unrecognized arguments: --bogus"]),
    (["bogus"], ["argument COMMAND: invalid choice: 'bogus'"]),
    # synth: every option
    (["synth"], ["the following arguments are required: PLANT"]),
    (["synth", "p.npz", "--nmeas", "x"], ["argument --nmeas: expected an integer, found 'x'"]),
    (["synth", "p.npz", "--ncon", "0"], ["argument --ncon: expected an integer >= 1, found 0"]),
    (["synth", "p.npz", "--gamma", "0"], ["argument --gamma: expected a finite number > 0"]),
    (["synth", "p.npz", "--gamma", "nan"], ["argument --gamma: expected a finite number > 0"]),
    (["synth", "p.npz", "--method", "h2"], ["argument --method: invalid choice: 'h2'"]),
])
def test_every_bad_option_is_one_line_exit_2(argv, needles):
    line = assert_user_error(cli(*argv), *needles)
    # argparse names the option once ("argument --t-final: --t-final: ..." repeated it)
    option = next((a for a in argv if a.startswith("--")), None)
    if option and option != "--bogus":
        assert line.count(option) == 1, line


def test_argparse_message_does_not_repeat_the_option():
    line = assert_user_error(cli("manipulator", "--t-final", "abc"), "argument --t-final: expected a number")
    assert line.count("--t-final") == 1


@pytest.mark.parametrize("changes, needles", [
    (dict(D12=None, d12=np.array([[0.0], [1.0]])), ["plant.npz: unknown array(s) 'd12' (did you mean 'D12'?)"]),
    (dict(B=np.ones((3, 3))), ["plant.npz: conflicting arrays: B", "keep one layout"]),
    (dict(dt=np.array("abc")), ["plant.npz: 'dt' must be a number (sampling time in seconds, 0 = continuous)"]),
    (dict(dt=np.array(-0.1)), ["plant.npz: 'dt' must be 0 (continuous) or a sampling time > 0"]),
    (dict(A=np.eye(3) + 1j), ["plant.npz: array 'A' must be real"]),
    (dict(A=np.full((3, 3), np.nan)), ["plant.npz: A: entries must be finite"]),
    (dict(B1=np.ones((2, 2))), ["plant.npz: B1: expected (3, 2) rows matching A, found (2, 2)"]),
    (dict(C2=None), ["plant.npz: missing array 'C2'"]),
    (dict(A=np.array(["a", "b"])), ["plant.npz: array 'A' is not numeric"]),
])
def test_plant_file_errors_at_the_cli(tmp_path, changes, needles):
    path = _plant_file(tmp_path, **changes)
    out = tmp_path / "out"
    assert_user_error(cli("synth", path, "--out", out), *needles)
    assert not out.exists()


@pytest.mark.parametrize("make, needle", [
    (lambda d: d / "missing.npz", "missing.npz: no such file"),
    (lambda d: d, "not a regular file"),
    (lambda d: (d / "p.txt", (d / "p.txt").write_text("A = 1"))[0], "p.txt: unsupported extension '.txt'"),
    (lambda d: (d / "g.mat", (d / "g.mat").write_bytes(b"garbage"))[0], "g.mat: cannot be read as a .mat file"),
    (lambda d: (d / "g.json", (d / "g.json").write_text("[1, 2]"))[0], "g.json: expected a JSON object"),
    (lambda d: (d / "g.json", (d / "g.json").write_text("{bad"))[0], "g.json: cannot be read as a .json file"),
])
def test_unreadable_plant_files_at_the_cli(tmp_path, make, needle):
    assert_user_error(cli("synth", make(tmp_path), "--out", tmp_path / "out"), needle)


def test_abcd_plant_needs_nmeas_ncon_at_the_cli(tmp_path):
    ss = small_plant().to_statespace()
    path = tmp_path / "abcd.npz"
    np.savez(path, A=ss.A, B=ss.B, C=ss.C, D=ss.D)
    assert_user_error(cli("synth", path), "abcd.npz: an (A, B, C, D) plant needs --nmeas and --ncon")
    assert_user_error(cli("synth", path, "--nmeas", 3, "--ncon", 1), "abcd.npz: --nmeas: expected 1 <= nmeas <= 2")


def test_complex_plant_with_zero_imaginary_part_is_designed(tmp_path):
    P = small_plant()
    path = tmp_path / "c.npz"
    np.savez(path, **{k: np.asarray(v).astype(complex) for k, v in P.blocks.items()})
    proc = cli("synth", path, "--method", "riccati", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    data = np.load(tmp_path / "o" / "controller.npz")
    norm, _ = lmihinf.hinfnorm(P.lft((data["A"], data["B"], data["C"], data["D"])))
    np.testing.assert_allclose(norm, lmihinf.hinfsyn(P, method="riccati").gamma, rtol=1e-8, atol=0)


def test_default_designs_print_no_warning(tmp_path):
    """The main job's designs on built-in defaults (issue 17): no warning on either stream;
    both loops with the 4-mode robot stable, and a unit-weight controller backed off for
    it (test_job.py: the Riccati method's at 0.1 %) is said so by the summary."""
    proc = cli("manipulator", "--no-sim", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    assert "WARNING" not in proc.stdout and "Warning" not in proc.stderr, proc.stdout + proc.stderr
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    for key in ("default_design", "paper_weights_design"):
        assert rep[key]["robot_loop_simulation_model"]["stable"], key
    sp = rep["paper_weights_design"]["spillover"]
    assert (sp is not None) == ("paper's unit-weight design: controller built" in proc.stdout)
    assert sp is None or (sp["backoff"] is not None and not sp["tried"][0]["stable"])


# --- --out: probed before any work; a failed run leaves nothing behind ---

@pytest.mark.parametrize("command", [["manipulator", "--no-sim"], ["synth", "PLANT"]])
def test_out_that_is_a_file_is_refused_first(tmp_path, command):
    blocker = tmp_path / "taken"
    blocker.write_text("")
    argv = [str(_plant_file(tmp_path)) if a == "PLANT" else a for a in command]
    assert_user_error(cli(*argv, "--out", blocker), f"--out: '{blocker}' exists and is not a directory")
    assert_user_error(cli(*argv, "--out", blocker / "sub"), f"--out: cannot create directory '{blocker / 'sub'}' "
                                                            "(Not a directory)")


@pytest.mark.parametrize("command", ["manipulator", "synth"])
def test_out_is_checked_before_any_design(tmp_path, monkeypatch, capsys, command):
    """The design must not even start when --out is unusable."""
    import lmihinf._synth
    import lmihinf.job

    def no_design(*a, **k):
        raise AssertionError("design started before --out was checked")

    monkeypatch.setattr(lmihinf.job, "run_manipulator", no_design)
    monkeypatch.setattr(lmihinf._synth, "run_synth", no_design)
    blocker = tmp_path / "taken"
    blocker.write_text("")
    argv = [command] + ([str(_plant_file(tmp_path))] if command == "synth" else []) + ["--out", str(blocker)]
    assert main(argv) == 2
    assert "--out:" in capsys.readouterr().err


def test_failed_synth_leaves_no_output_directory(tmp_path):
    path = _plant_file(tmp_path)
    out = tmp_path / "new" / "out"
    proc = cli("synth", path, "--method", "riccati", "--gamma", "1e-3", "--out", out)
    assert proc.returncode == 1
    assert messages(proc.stderr)[0].startswith("lmihinf: error: InfeasibleError:")
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "new").exists()
    # an existing directory is kept (and left as it was)
    out.mkdir(parents=True)
    assert cli("synth", path, "--method", "riccati", "--gamma", "1e-3", "--out", out).returncode == 1
    assert out.is_dir() and list(out.iterdir()) == []


# --- output: warnings, discrete plants, crosscheck failures, unstable loops ---

_WARN_SCRIPT = """
import sys, warnings
import lmihinf, lmihinf.synthesis
from lmihinf.cli import main
real = lmihinf.hinfsyn
def noisy(*a, **k):
    warnings.warn("the solver was\\n  inaccurate", lmihinf.NumericalWarning, stacklevel=2)
    warnings.warn("invalid value encountered in something", RuntimeWarning, stacklevel=2)
    return real(*a, **k)
lmihinf.hinfsyn = noisy
sys.exit(main(sys.argv[1:]))
"""


def test_warnings_are_one_clean_line_each(tmp_path):
    proc = subprocess.run([sys.executable, "-c", _WARN_SCRIPT, "synth", str(_plant_file(tmp_path)),
                           "--method", "riccati", "--out", str(tmp_path / "o")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert messages(proc.stderr) == [
        "lmihinf: warning: the solver was inaccurate",
        "lmihinf: warning (RuntimeWarning): invalid value encountered in something"]


def test_discrete_plant_reports_spectral_radius(tmp_path):
    P = lmihinf.examples.sb10dd_example()
    path = tmp_path / "d.npz"
    np.savez(path, **{k: np.asarray(v) for k, v in P.blocks.items()}, dt=np.asarray(P.dt))
    proc = cli("synth", path, "--method", "riccati", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    assert "spectral abscissa" not in proc.stdout
    data = np.load(tmp_path / "o" / "controller.npz")
    K = (data["A"], data["B"], data["C"], data["D"], float(data["dt"]))
    rho = np.max(np.abs(np.linalg.eigvals(P.lft(K).A)))  # independent: the closed loop from the file
    import re
    (printed,) = re.findall(r"spectral radius ([0-9.e+-]+)", proc.stdout)
    np.testing.assert_allclose(float(printed), rho, rtol=1e-5, atol=0)
    assert rho < 1


def test_crosscheck_failure_is_said_on_stdout(tmp_path):
    P = lmihinf.examples.singular_d12_plant()   # the Riccati method's rank assumption fails
    path = tmp_path / "s.npz"
    np.savez(path, **{k: np.asarray(v) for k, v in P.blocks.items()})
    proc = cli("synth", path, "--method", "lmi", "--crosscheck", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    assert "crosscheck FAILED: the riccati method gave no controller (AssumptionError:" in proc.stdout
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    assert rep["crosscheck"]["error"].startswith("AssumptionError")


def test_loop_lines_flag_unstable_loops():
    from lmihinf.cli import _loop_lines
    from lmihinf.job import _discrete_poles_table, _poles_table

    unstable_z = _discrete_poles_table(np.diag([1.2, 0.5]), 0.5)   # |z| = 1.2
    stable_z = _discrete_poles_table(np.diag([0.9, 0.5]), 0.5)
    stable_s = _poles_table(np.diag([-1.0, -2.0]))
    unstable_s = _poles_table(np.diag([0.3, -2.0]))
    rep = dict(default_design=dict(robot_loop_design_model=stable_s, robot_loop_simulation_model=unstable_s),
               sampled_design=dict(sample_time=0.5, robot_loop_simulation_model=unstable_z))
    assert _loop_lines(rep, 4) == [
        "WARNING: the default design's loop with the 4-mode simulated robot is UNSTABLE (spectral abscissa 0.3): "
        "lower the performance weights (--weights), bound the closed-loop poles (--min-damping, --max-pole-speed)",
        "WARNING: the sampled design (Ts = 0.5 s)'s loop with the 4-mode simulated robot is UNSTABLE "
        "(spectral radius 1.2): lower the performance weights (--weights), bound the closed-loop poles "
        "(--min-damping, --max-pole-speed) or shorten --sample-time"]
    # a loop the spillover backoff could not stabilize is reported once, by the summary
    rep["default_design"]["spillover"] = dict(backoff=None, tried=[])
    assert _loop_lines(rep, 4)[0].startswith("WARNING: the sampled design")
    rep = dict(default_design=dict(robot_loop_design_model=stable_s),
               sampled_design=dict(sample_time=0.5, robot_loop_simulation_model=stable_z))
    assert _loop_lines(rep, 3) == ["the sampled design (Ts = 0.5 s)'s loop with the 3-mode simulated robot is "
                                   "stable (spectral radius 0.9)"]


@pytest.mark.slow
def test_sampled_design_unstable_with_the_simulated_robot_is_in_the_summary(tmp_path):
    """Ts = 0.5 s: the discrete controller does not stabilize the 4-mode robot (issue 18)."""
    proc = cli("manipulator", "--no-sim", "--method", "riccati", "--sample-time", "0.5",
               "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((tmp_path / "o" / "report.json").read_text())
    d = rep["sampled_design"]
    loop = d["robot_loop_simulation_model"]
    assert loop["stable"] is False
    # the backoffs for the unmodeled modes were tried and did not help (the sampling is
    # what destabilizes it): one warning, with what to change
    sp = d["spillover"]
    assert sp["backoff"] is None and [t["stable"] for t in sp["tried"]] == [False] * 4
    assert sp["tried"][0]["measure"] == pytest.approx(loop["spectral_radius"], rel=1e-12)
    lines = [x for x in proc.stdout.splitlines() if "WARNING" in x]
    assert lines == [f"WARNING: sampled design: every controller tried, up to 50% above gamma_opt, destabilizes "
                     f"the 4-mode robot (the returned one, {sp['tried'][0]['backoff']:.2%} above: spectral radius "
                     f"{loop['spectral_radius']:.4g}): lower the performance "
                     "weights (--weights), bound the closed-loop poles (--min-damping, --max-pole-speed) or "
                     "shorten --sample-time"]


# --- help and version ---

def test_version():
    proc = cli("--version")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"lmihinf {lmihinf.__version__}"


def test_help_gives_ranges_and_units():
    text = " ".join(cli("manipulator", "--help").stdout.split())
    assert "1..8" in text and "0..4294967295" in text and "seconds" in text
    for group, n in lmihinf.cli.WEIGHT_SIZES.items():
        assert f"{group} {n}" in text
    text = " ".join(cli("synth", "--help").stdout.split())
    assert "sampling time in seconds, 0 or absent for continuous time" in text


def test_weight_sizes_match_the_design_plant():
    """The CLI's length check agrees with paper_plant on the 2-mode design model."""
    from lmihinf.job import DEFAULT_WEIGHTS, THETA_STAR, _robot
    from lmihinf.models import paper_plant

    robot = _robot(2)
    base = paper_plant(robot, theta0=THETA_STAR, weights=DEFAULT_WEIGHTS)
    for group, n in lmihinf.cli.WEIGHT_SIZES.items():
        w = dict(DEFAULT_WEIGHTS, **{group: [2.0] * n})
        assert paper_plant(robot, theta0=THETA_STAR, weights=w).nx == base.nx
        with pytest.raises(ValueError, match=rf"weights\['{group}'\]"):
            paper_plant(robot, theta0=THETA_STAR, weights=dict(DEFAULT_WEIGHTS, **{group: [2.0] * (n + 1)}))


def test_console_main_freezes_the_collector_after_main(monkeypatch):
    from lmihinf import cli

    calls = []
    monkeypatch.setattr(cli, "main", lambda: calls.append("main") or 7)
    monkeypatch.setattr(gc, "freeze", lambda: calls.append("freeze"))
    assert cli.console_main() == 7
    assert calls == ["main", "freeze"]


def test_the_console_script_is_console_main():
    tomllib = pytest.importorskip("tomllib")   # Python >= 3.11
    scripts = tomllib.loads((_ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["lmihinf"] == "lmihinf.cli:console_main"
    assert "console_main()" in (_ROOT / "lmihinf" / "__main__.py").read_text()
