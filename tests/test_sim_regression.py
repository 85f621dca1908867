"""The simulator reproduces the trajectories recorded before its restructuring.

``tests/data/sim_reference.npz`` was written by ``tests/data/make_sim_reference.py`` on
commit 97e759c (the segment-loop ``simulate`` of that time; its compiled cases re-recorded
once after the independent check of ``tests/data/validate_sim_reference.py``); the cases are the
manipulator (2 and 4 modes, friction, noise, the paper's scenario) under a fixed analytic
controller, by the compiled integrator and by LSODA. The restructured code runs the same
arithmetic, so the tolerances are round-off, not integration error: a changed step
sequence, a moved sample instant or a changed output rule would show as differences of
the order of the integration tolerance (3e-5 relative) or larger.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))

import make_sim_reference as ref  # noqa: E402


@pytest.fixture(scope="module")
def recorded():
    with np.load(DATA / "sim_reference.npz") as f:
        return {k: f[k] for k in f.files}


@pytest.mark.parametrize("case", ref.CASES, ids=[c[0] for c in ref.CASES])
def test_simulation_reproduces_the_recorded_outputs(recorded, case):
    name, n_modes, dt, method, t_final = case
    if method == "compiled":
        pytest.importorskip("numba")
    sim = ref.run_case(n_modes, dt, method, t_final)
    for f in ref.FIELDS:
        want = recorded[f"{name}/{f}"]
        got = getattr(sim, f)
        assert got.shape == want.shape, f
        scale = max(1.0, float(np.abs(want).max(initial=0.0)))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-11 * scale, err_msg=f)
    for c in ref.COUNTS:
        key = f"{name}/stats_{c}"
        if key in recorded:
            assert sim.stats[c] == int(recorded[key]), c
