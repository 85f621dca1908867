"""The kernels compiled with the wheel (lmihinf/sim/_seed.py): built, installed, loaded."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from lmihinf.sim import _seed

ROOT = Path(__file__).resolve().parents[1]


def test_subpath_is_numba_own():
    from numba.core.caching import _CacheLocator

    for f in (ROOT / "lmihinf" / "sim" / "_compiled.py", Path("/some/where/sim/x.py")):
        assert _seed.numba_subpath(f) == _CacheLocator.get_suitable_cache_subpath(str(f))


def _fake_seed(d, tag):
    d.mkdir()
    (d / "k.f-1.py311.1.nbc").write_bytes(b"code " + tag)
    (d / "k.f-1.py311.nbi").write_bytes(b"index " + tag)
    return d


def test_install_once_per_seed(tmp_path):
    src = tmp_path / "pkg" / "sim" / "_compiled.py"
    src.parent.mkdir(parents=True)
    src.write_text("")
    seed = _fake_seed(tmp_path / "seed", b"v1")
    cache = tmp_path / "cache"
    target = cache / _seed.numba_subpath(src)
    assert _seed.install_seed(cache, seed, src)
    assert (target / "k.f-1.py311.nbi").read_bytes() == b"index v1"
    assert (target / "k.f-1.py311.1.nbc").read_bytes() == b"code v1"
    assert not [p for p in target.iterdir() if p.name.startswith(".seed-")]  # no temporaries left
    # numba has since added its own entry: the same seed never overwrites it
    (target / "k.f-1.py311.nbi").write_bytes(b"index v1 + numba's")
    assert not _seed.install_seed(cache, seed, src)
    assert (target / "k.f-1.py311.nbi").read_bytes() == b"index v1 + numba's"
    # a new version of lmihinf: its seed replaces the stale index
    seed2 = _fake_seed(tmp_path / "seed2", b"v2")
    assert _seed.install_seed(cache, seed2, src)
    assert (target / "k.f-1.py311.nbi").read_bytes() == b"index v2"


def test_no_seed_or_unwritable_cache(tmp_path):
    src = tmp_path / "_compiled.py"
    src.write_text("")
    assert not _seed.install_seed(tmp_path / "cache", tmp_path / "absent", src)
    seed = _fake_seed(tmp_path / "seed", b"v1")
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert not _seed.install_seed(blocker, seed, src)


def test_built_seed_loads_without_compiling(tmp_path):
    # build the seed from a copy of the package, as setup.py does in the build tree, then a
    # fresh process with an empty numba cache must load both kernels without a miss
    pkg = tmp_path / "build" / "lmihinf"
    shutil.copytree(ROOT / "lmihinf", pkg, ignore=shutil.ignore_patterns("__pycache__", "_numba_seed"))
    msg = _seed.build_seed(pkg)
    assert "precompiled" in msg, msg
    assert sorted(p.suffix for p in (pkg / "sim" / "_numba_seed").iterdir()) == [".nbc", ".nbc", ".nbi", ".nbi"]
    probe = (
        _seed.bare_packages(pkg / "sim") + "import json\n"
        "from lmihinf.sim import _compiled_setup as cs\n"
        "cs.compile_kernels()\n"
        "k = cs.load()\n"
        "print(json.dumps({f: [len(getattr(k, f).stats.cache_hits), len(getattr(k, f).stats.cache_misses)]"
        " for f in ('_rhs', 'integrate')}))\n")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "user-cache"))
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    stats = json.loads(out.stdout.strip().splitlines()[-1])
    assert stats == {"_rhs": [1, 0], "integrate": [1, 0]}, stats


def test_failed_build_is_reported_not_raised(tmp_path, monkeypatch):
    monkeypatch.setattr(_seed, "child_command", lambda sim: [sys.executable, "-c", "import sys; sys.exit(3)"])
    msg = _seed.build_seed(tmp_path)
    assert "not precompiled" in msg and "first simulation compiles" in msg
