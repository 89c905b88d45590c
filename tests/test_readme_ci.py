"""README's two commands and .ci/run agree (CI runs what the README tells a user to run)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```(?:bash|sh)?\n(.*?)```", text, flags=re.S)
    return [b.strip() for b in blocks[:2]]


def test_readme_opens_with_two_single_line_commands():
    install_run, test = _readme_commands()
    assert "\n" not in install_run and "\n" not in test
    assert "pip install -e '.[dev]'" in install_run
    assert re.search(r"jitterlab run( hst-1990)?\b", install_run)
    assert "pytest" in test


def test_ci_runs_the_readme_test_command_after_the_readme_install():
    install_run, test = _readme_commands()
    ci_lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()
                if ln.strip() and not ln.lstrip().startswith("#")]
    assert test in ci_lines, "the README's test command must be a line of .ci/run"
    # every install step of the README's first command (before running jitterlab) is in CI, in order
    steps = [s.strip() for s in install_run.split("&&") if "jitterlab run" not in s]
    positions = [ci_lines.index(s) for s in steps]
    assert positions == sorted(positions) and max(positions) < ci_lines.index(test)
