"""The simulator's kernels compiled when the wheel is built, and installed into numba's cache.

A fresh install would otherwise compile the kernels of :mod:`lmihinf.sim._compiled` in its
first simulation (``benchmarks/results/sim_speed.json``, ``compile``: longer than the main
job's designs, so the job waited for it). Building the wheel (``pip install .``, setup.py)
runs :func:`build_seed`: the warm-up program of :mod:`lmihinf.sim._warmup` compiles the
kernels of the build tree into a temporary numba cache, and numba's files -- an index
(``.nbi``) and the compiled code (``.nbc``) per kernel -- are stored in the package as
``lmihinf/sim/_numba_seed/``. At run time :func:`install_seed` (called by
:func:`lmihinf.sim._jit_cache.configure`, before numba sees the kernels) copies them into
the user's numba cache at the subdirectory numba derives from the installed source path.

Why the copied files are valid there, and what happens where they are not:

* numba's index records the source file's content hash (numba >= 0.59), not its path or
  time, and the installed ``_compiled.py`` is the built one;
* each compiled entry is keyed by numba's target (CPU name and features, LLVM triple):
  a wheel built on another machine, or a different numba, gives a cache miss, and numba
  compiles and adds its own entry as it would without a seed;
* a seed is installed once per cache directory (a marker file named by the seed's hash):
  whatever numba writes there afterwards is never overwritten, and a new version of
  lmihinf (a new seed) replaces the stale index of the old one.

An editable install (``pip install -e``) builds no seed: the first simulation compiles, as
without this module. This module imports only the standard library: setup.py loads it by
path, before lmihinf's dependencies are importable.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["SEED_DIR", "bare_packages", "child_command", "numba_subpath", "build_seed", "install_seed"]

SEED_DIR = Path(__file__).resolve().with_name("_numba_seed")

# The warm-up program: ``lmihinf`` and ``lmihinf.sim`` as bare packages (their directories
# only), so that importing the compiled kernels imports numpy and numba but not the rest
# of lmihinf (its ``__init__`` modules import scipy and the whole library).
_BARE = """import sys, types
for name, path in (("lmihinf", {root!r}), ("lmihinf.sim", {sim!r})):
    mod = types.ModuleType(name)
    mod.__path__ = [path]
    sys.modules[name] = mod
"""
_MAIN = """from lmihinf.sim._warmup import main
sys.exit(main())
"""


def bare_packages(sim_dir):
    """The program lines that make ``lmihinf`` and ``lmihinf.sim`` bare packages of the
    package directory ``sim_dir`` (the start of :func:`child_command`'s program)."""
    sim = Path(sim_dir).resolve()
    return _BARE.format(root=str(sim.parent), sim=str(sim))


def child_command(sim_dir):
    """``[python, -c, program]`` compiling the kernels of the package directory ``sim_dir``."""
    return [sys.executable, "-c", bare_packages(sim_dir) + _MAIN]


def numba_subpath(py_file):
    """The subdirectory of numba's cache directory for the kernels of ``py_file``.

    numba's ``_CacheLocator.get_suitable_cache_subpath``: the source directory's name and
    the SHA-1 of its absolute path (tests/test_sim_seed.py checks the two agree; if numba
    changes it, the seed lands beside the cache and the first simulation compiles).
    """
    sub = os.path.dirname(os.path.abspath(py_file))
    return "_".join([os.path.split(sub)[-1], hashlib.sha1(sub.encode()).hexdigest()])


@functools.lru_cache(maxsize=None)
def _digest(seed):
    """Hash of the seed's files (read once per process: :func:`install_seed` runs at every
    :func:`lmihinf.sim._jit_cache.configure`)."""
    h = hashlib.sha256()
    for f in sorted(seed.glob("*.nb[ic]")):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:20]


def install_seed(cache_path, seed=SEED_DIR, source=None):
    """Copy the seed's files into numba's cache for ``source``; True if copied now.

    Parameters
    ----------
    cache_path : str or Path
        numba's cache directory (``NUMBA_CACHE_DIR``).
    seed : Path
        Directory of the seed's ``.nbi`` / ``.nbc`` files (absent: nothing to do).
    source : Path, optional
        The kernels' source file (default: this package's ``_compiled.py``).

    Returns
    -------
    bool
        False when there is no seed, it was installed before, or the cache is not
        writable (numba then compiles, as it would without a seed).
    """
    seed = Path(seed)
    files = sorted(seed.glob("*.nb[ic]")) if seed.is_dir() else []
    if not files:
        return False
    source = Path(source) if source is not None else Path(__file__).resolve().with_name("_compiled.py")
    target = Path(cache_path) / numba_subpath(source)
    marker = target / f".lmihinf-seed-{_digest(seed)}"
    if marker.exists():
        return False
    try:
        target.mkdir(parents=True, exist_ok=True)
        # the compiled code first, the indexes last: a process reading the cache meanwhile
        # sees either the old index or a new one whose files are all in place
        for f in sorted(files, key=lambda f: f.suffix == ".nbi"):
            tmp = target / f".seed-{os.getpid()}-{f.name}"
            shutil.copyfile(f, tmp)
            os.replace(tmp, target / f.name)
        marker.touch()
    except OSError:
        return False
    return True


def build_seed(package_dir, timeout=900):
    """Compile the kernels of the built package ``package_dir`` and store them as its seed.

    Parameters
    ----------
    package_dir : Path
        The ``lmihinf`` directory of a build tree (setup.py's ``build_lib``).
    timeout : float
        Seconds the compilation may take.

    Returns
    -------
    str
        What was done (setup.py prints it). Never raises: a build without a seed is a
        working build whose first simulation compiles.
    """
    sim = Path(package_dir) / "sim"
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp, OPENBLAS_NUM_THREADS="1")
        try:
            proc = subprocess.run(child_command(sim), env=env, capture_output=True, text=True,
                                  timeout=timeout, stdin=subprocess.DEVNULL)
        except (OSError, subprocess.SubprocessError) as exc:
            return f"lmihinf: simulator kernels not precompiled ({exc}); the first simulation compiles them"
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or [f"exit code {proc.returncode}"])[-1]
            return f"lmihinf: simulator kernels not precompiled ({last}); the first simulation compiles them"
        built = Path(tmp) / numba_subpath(sim / "_compiled.py")
        files = sorted(built.glob("*.nb[ic]"))
        if not files:
            return "lmihinf: simulator kernels compiled but numba wrote no cache files; no seed"
        out = sim / SEED_DIR.name
        out.mkdir(exist_ok=True)
        for f in files:
            shutil.copyfile(f, out / f.name)
    return (f"lmihinf: simulator kernels precompiled in {proc.stdout.strip() or '?'} s "
            f"({len(files)} files in {out.relative_to(Path(package_dir).parent)})")
