"""Build hook: the wheel carries the simulator's kernels compiled (lmihinf/sim/_seed.py).

Everything else about the package is in pyproject.toml. The kernels are compiled after
``build_py`` has copied the sources, in the build tree, by the build environment's numba
(``[build-system] requires``); an editable install skips it, and a build whose compile
fails still succeeds (the first simulation compiles then).
"""

import importlib.util
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


def _seed_module():
    path = Path(__file__).resolve().parent / "lmihinf" / "sim" / "_seed.py"
    spec = importlib.util.spec_from_file_location("_lmihinf_build_seed", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class BuildPyWithKernels(build_py):
    def run(self):
        super().run()
        if not getattr(self, "editable_mode", False) and not self.dry_run:
            print(_seed_module().build_seed(Path(self.build_lib) / "lmihinf"), flush=True)


setup(cmdclass={"build_py": BuildPyWithKernels})
