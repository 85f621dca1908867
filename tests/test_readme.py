"""The README's quick start is the contract with users and CI: keep them in step."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _quick_start_commands():
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", section, flags=re.S)]


def test_quick_start_is_exactly_two_one_line_commands():
    cmds = _quick_start_commands()
    assert len(cmds) == 2
    assert all("\n" not in c for c in cmds)
    assert "lmihinf manipulator" in cmds[0]
    assert "pytest" in cmds[1]


def test_ci_runs_exactly_the_readme_test_command():
    ci_lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert _quick_start_commands()[1] in ci_lines


def test_api_at_a_glance_snippet_runs():
    text = (ROOT / "README.md").read_text()
    (snippet,) = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    namespace = {}
    exec(compile(snippet, "README.md", "exec"), namespace)
    res = namespace["res"]
    assert res.verification.passed
    assert res.gamma < 20.0
    assert namespace["Pm"].nx == 6 and namespace["Pm"].nw == 16


def test_every_result_file_the_readme_cites_exists():
    """A result file renamed or re-run under another name leaves its README numbers
    without a source: every ``name.json`` the README cites is in ``benchmarks/results``."""
    text = (ROOT / "README.md").read_text()
    results = ROOT / "benchmarks" / "results"
    cited = set(re.findall(r"`(?:benchmarks/results/|results/)?([\w/]+\.json)`", text))
    cited -= {"report.json"}   # the job's own output, not a measurement
    assert {"quickstart.json", "sim_speed.json"} <= cited
    missing = sorted(c for c in cited if not (results / c).is_file() and not list(results.rglob(c)))
    assert not missing, f"README cites result files that do not exist: {missing}"
