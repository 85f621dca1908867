"""Command line: ``lmihinf manipulator`` (the paper's study) and ``lmihinf synth`` (a user's plant).

Exit codes: 0 success; 2 bad usage, bad option values, an unwritable ``--out`` or an
unreadable/inconsistent input file (one line on stderr naming the option or the file, and
the array or shape); 1 a numerical failure of the synthesis (solver error, infeasibility,
failed verification), with its message. Warnings are one ``lmihinf: warning: ...`` line
each. Every option is checked before any design starts, so a mistake costs no waiting.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import sys
import warnings
from pathlib import Path

from ._cli_study import STUDY_COMMANDS, add_study_commands, run_study_command

__all__ = ["main", "console_main", "build_parser"]

#: Weight groups of the manipulator's generalized plant and their lengths on the 2-mode
#: design model (3 joints; the flexible groups w_q, z_q hold q and dq of 2 modes).
#: tests/test_cli.py checks these against :func:`lmihinf.models.paper_plant`.
WEIGHT_SIZES = dict(w_v=3, w_c=3, w_q=4, n=3, theta_d=3, z_v=3, z_c=3, z_q=4, e=3, u=3)

SEED_MAX = 2**32 - 1
MODES_MAX = 8


class UsageError(Exception):
    """A user error found by the CLI itself; the message names the option (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block): ``lmihinf synth: error: ...``."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _positive_float(allow_zero=False):
    def parse(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, found {text!r}") from None
        if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
            raise argparse.ArgumentTypeError(f"expected a finite number > 0, found {text!r}")
        return v
    return parse


def _damping_ratio(text):
    v = _positive_float(allow_zero=True)(text)
    if not v < 1:
        raise argparse.ArgumentTypeError(f"expected a damping ratio in [0, 1), found {text!r}")
    return v


def _int_in(lo, hi=None):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, found {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            rng = f">= {lo}" if hi is None else f"in {lo}..{hi}"
            raise argparse.ArgumentTypeError(f"expected an integer {rng}, found {v}")
        return v
    return parse


def _check_weight_values(w):
    """Every group known, every value a number > 0 or a list of the group's length."""
    unknown = sorted(set(w) - set(WEIGHT_SIZES))
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown group(s) {', '.join(map(repr, unknown))}; "
                                         f"expected some of {', '.join(WEIGHT_SIZES)}")
    for g, v in w.items():
        n = WEIGHT_SIZES[g]
        ok_number = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and x > 0  # noqa: E731
        if ok_number(v) or (isinstance(v, list) and len(v) == n and all(ok_number(x) for x in v)):
            continue
        raise argparse.ArgumentTypeError(f"group {g!r}: expected a number > 0 or a list of {n} numbers > 0, "
                                         f"found {json.dumps(v)}")
    return w


def _weights(text):
    """--weights: inline JSON or the path of a JSON file, an object of per-group weights."""
    src = text
    p = Path(text)
    if not text.lstrip().startswith("{"):
        if not p.is_file():
            raise argparse.ArgumentTypeError(f"{text!r} is neither inline JSON nor an existing JSON file")
        try:
            src = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise argparse.ArgumentTypeError(f"cannot read {text!r} ({getattr(exc, 'strerror', None) or exc})") from None
    try:
        w = json.loads(src)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"invalid JSON in {'file ' + repr(text) if src is not text else 'the argument'} "
                                         f"({exc})") from None
    if not isinstance(w, dict):
        raise argparse.ArgumentTypeError(f"expected a JSON object of per-group weights, found {type(w).__name__}")
    return _check_weight_values(w)


def build_parser():
    """The argparse parser of ``lmihinf`` (sub-commands ``manipulator`` and ``synth``)."""
    from . import __version__

    parser = _Parser(
        prog="lmihinf",
        description="H-infinity synthesis by LMIs (cvxpy + Clarabel), cross-checked by Riccati, verified independently.")
    parser.add_argument("--version", action="version", version=f"lmihinf {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    m = sub.add_parser("manipulator", help="design, cross-check and simulate the macro-micro manipulator controller",
                       description="The paper's study end to end: model, linearize at theta* = (0, 0, 0.3), "
                                   "design (LMI), cross-check (Riccati), simulate the nonlinear closed loop, "
                                   "write report.md/json, .npz data and figures into --out.")
    m.add_argument("--out", default="manipulator-out", metavar="DIR",
                   help="output directory (created, checked writable before any work; default ./manipulator-out)")
    m.add_argument("--method", choices=("lmi", "riccati"), default="lmi",
                   help="method of the controller that is simulated (the other one cross-checks it); default lmi")
    m.add_argument("--t-final", type=_positive_float(), default=100.0, metavar="SECONDS",
                   help="simulated time in seconds, > 0 (default 100, as in the paper)")
    m.add_argument("--modes", type=_int_in(1, MODES_MAX), default=4, metavar="N",
                   help=f"assumed modes of the simulated robot, 1..{MODES_MAX} (the design model has 2); default 4")
    m.add_argument("--seed", type=_int_in(0, SEED_MAX), default=0, metavar="SEED",
                   help=f"seed of the measurement noise, 0..{SEED_MAX} (default 0)")
    sizes = ", ".join(f"{g} {n}" for g, n in WEIGHT_SIZES.items())
    m.add_argument("--weights", type=_weights, default=None, metavar="JSON",
                   help="per-group channel weights, inline JSON or a JSON file, e.g. "
                        "'{\"w_q\": 0.01, \"e\": [10, 10, 5]}': each a number > 0 or a list of numbers > 0 "
                        f"of the group's length ({sizes}); unspecified groups keep the default design's weights")
    m.add_argument("--paper-weights", action="store_true",
                   help="simulate the paper's unit-weight design instead of the default weighted design")
    m.add_argument("--no-sim", action="store_true", help="design and cross-check only, no simulation/figures")
    m.add_argument("--sample-time", type=_positive_float(), default=None, metavar="TS",
                   help="sampled-data design: discretize the plant (ZOH) at TS seconds (0 < TS < --t-final), "
                        "design a discrete controller and simulate it held between samples")
    m.add_argument("--min-damping", type=_damping_ratio, default=None, metavar="ZETA",
                   help="also design with every closed-loop pole of the 2-mode robot loop at damping >= ZETA "
                        "(0 <= ZETA < 1; the largest feasible value if ZETA is not) and simulate that controller")
    m.add_argument("--max-pole-speed", type=_positive_float(), default=None, metavar="RAD_S",
                   help="with (or without) --min-damping: closed-loop poles also inside |s| < RAD_S rad/s")
    m.add_argument("--quiet", action="store_true",
                   help="no progress display on stderr and no summary on stdout (errors and warnings only)")

    s = sub.add_parser("synth", help="synthesize an H-infinity controller for a plant read from a file",
                       description="Read a generalized plant from .npz / .mat / .json (arrays A, B1, B2, C1, C2"
                                   "[, D11, D12, D21, D22] or A, B, C, D with --nmeas/--ncon; optional dt, the "
                                   "sampling time in seconds, 0 or absent for continuous time; any other array "
                                   "name is an error), synthesize, verify, and write controller.npz and "
                                   "report.md/json into --out.")
    s.add_argument("plant", metavar="PLANT", help="plant file (.npz, .mat or .json)")
    s.add_argument("--nmeas", type=_int_in(1), default=None, metavar="N",
                   help="number of measured outputs (the last N outputs), >= 1; required for A, B, C, D files")
    s.add_argument("--ncon", type=_int_in(1), default=None, metavar="M",
                   help="number of control inputs (the last M inputs), >= 1; required for A, B, C, D files")
    s.add_argument("--method", choices=("lmi", "riccati"), default="lmi", help="synthesis method (default lmi)")
    s.add_argument("--gamma", type=_positive_float(), default=None,
                   help="suboptimal design: a controller with ||Tzw||_inf < GAMMA, > 0 (default: optimal)")
    s.add_argument("--crosscheck", action="store_true",
                   help="also run the other method and report the gamma gap (or why it failed)")
    s.add_argument("--out", default="synth-out", metavar="DIR",
                   help="output directory (created, checked writable before any work; default ./synth-out)")
    s.add_argument("--quiet", action="store_true", help="print nothing but errors and warnings")
    add_study_commands(sub)
    return parser


def _fail(parser, message, code=2):
    print(f"{parser.prog}: error: {message}", file=sys.stderr)
    return code


# the progress display of the running ``synth`` (None otherwise): a warning ends its line
_PROGRESS = None


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """One line per warning, without the library's file:line and source line."""
    from ._errors import LmihinfWarning

    tag = "warning" if issubclass(category, LmihinfWarning) else f"warning ({category.__name__})"
    text = " ".join(str(message).split())
    if _PROGRESS is not None:   # a progress line being drawn: the warning on a line of its own
        _PROGRESS.break_line()
    print(f"lmihinf: {tag}: {text}", file=sys.stderr if file is None else file)


def _prepare_out(out):
    """Create ``--out`` and prove it writable; return the directories created (outermost first)."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise UsageError(f"--out: {out!r} exists and is not a directory")
    missing = []
    q = p
    while not q.exists() and q != q.parent:
        missing.append(q)
        q = q.parent
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out: cannot create directory {out!r} ({exc.strerror or exc})") from None
    created = missing[::-1]
    probe = p / f".lmihinf-write-probe-{os.getpid()}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        _remove_empty(created)
        raise UsageError(f"--out: directory {out!r} is not writable ({exc.strerror or exc})") from None
    return created


def _remove_empty(created):
    """Remove the directories this run created, innermost first, as long as they are empty."""
    for d in reversed(created):
        try:
            d.rmdir()
        except OSError:
            break


def _check_manipulator_args(args):
    if args.sample_time is not None and not args.sample_time < args.t_final:
        raise UsageError(f"--sample-time: expected a sampling time below --t-final ({args.t_final:g} s), "
                         f"found {args.sample_time:g}")


def _loop_lines(report, modes):
    """Summary lines for the robot loops the report found unstable, and the sampled loop's state."""
    from .study.report import remedy

    lines = []
    designs = (("default_design", "default design"), ("paper_weights_design", "paper's unit-weight design"),
               ("sampled_design", f"sampled design (Ts = {(report.get('sampled_design') or {}).get('sample_time')} s)"))
    for key, label in designs:
        d = report.get(key)
        if not d:
            continue
        for loop_key, robot in (("robot_loop_design_model", "the 2-mode design model"),
                                ("robot_loop_simulation_model", f"the {modes}-mode simulated robot")):
            t = d.get(loop_key)
            if not t:
                continue
            measure = (f"spectral radius {t['spectral_radius']:.6g}" if "spectral_radius" in t
                       else f"spectral abscissa {t['spectral_abscissa']:.6g}")
            warned = loop_key == "robot_loop_simulation_model" and d.get("spillover")  # by the summary
            if not t["stable"] and not warned:
                lines.append(f"WARNING: the {label}'s loop with {robot} is UNSTABLE ({measure}): "
                             + remedy(key == "sampled_design"))
            elif key == "sampled_design":
                lines.append(f"the {label}'s loop with {robot} is stable ({measure})")
    return lines


def _run_manipulator(args):
    from .job import run_manipulator

    _check_manipulator_args(args)
    created = _prepare_out(args.out)
    try:
        report = run_manipulator(args.out, method=args.method, t_final=args.t_final, sim_modes=args.modes,
                                 seed=args.seed, weights=args.weights, paper_weights=args.paper_weights,
                                 simulate=not args.no_sim, sample_time=args.sample_time, progress=not args.quiet,
                                 min_damping=args.min_damping, max_pole_speed=args.max_pole_speed)
    except BaseException:
        _remove_empty(created)
        raise
    return "\n".join([report.get("summary", "")] + _loop_lines(report, args.modes))


def _run_synth(args):
    from ._progress import Progress
    from ._synth import run_synth

    created = _prepare_out(args.out)
    global _PROGRESS
    _PROGRESS = Progress(enabled=not args.quiet)
    try:
        report = run_synth(args.plant, args.out, nmeas=args.nmeas, ncon=args.ncon, method=args.method,
                           gamma=args.gamma, crosscheck=args.crosscheck, progress=_PROGRESS)
    except BaseException:
        _remove_empty(created)
        raise
    finally:
        _PROGRESS = None
    return report.get("summary", "")


def _os_message(exc, out):
    """An OSError during a run, naming --out when the file is in it."""
    name = exc.filename if exc.filename is not None else ""
    where = "--out" if name and Path(out).resolve() in Path(name).resolve().parents else "file"
    return f"{where}: cannot write {str(name)!r} ({exc.strerror or exc})"


def main(argv=None):
    """Entry point of the ``lmihinf`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    if args.command in STUDY_COMMANDS:
        return run_study_command(args)
    from ._errors import DimensionError, LmihinfError

    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            # other sub-commands (lmihinf._cli_study) set ``func`` (args -> summary) with set_defaults
            run = {"manipulator": _run_manipulator, "synth": _run_synth}.get(args.command) or args.func
            summary = run(args)
        except UsageError as exc:
            return _fail(parser, str(exc), 2)
        except DimensionError as exc:
            return _fail(parser, str(exc), 2)
        except OSError as exc:
            return _fail(parser, _os_message(exc, getattr(args, "out", None) or "."), 2)
        except LmihinfError as exc:
            return _fail(parser, f"{type(exc).__name__}: {exc}", 1)
    if not getattr(args, "quiet", False):
        print(summary)
        if getattr(args, "out", None):
            print(f"results written to {Path(args.out).resolve()}")
    return 0


def console_main():
    """The ``lmihinf`` console script (and ``python -m lmihinf``): :func:`main`, then
    ``gc.freeze()`` before the interpreter exits.

    Why: at exit the interpreter's last garbage collections traverse every object the run
    created (numba's, cvxpy's and matplotlib's modules, the derived models); frozen, they
    are skipped -- the exit of the main job took half a second before
    (``benchmarks/results/cli_overhead.json``). Nothing else changes: buffers are flushed and
    ``atexit`` handlers run as usual. Not done by :func:`main`, which a host program may
    call and whose objects it must still collect.
    """
    code = main()
    gc.freeze()
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console_main())
