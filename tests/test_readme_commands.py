"""The README's test command is what CI runs: .ci/run has it as one line, exactly."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _readme_command(heading: str) -> str:
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    at = lines.index(heading)
    return next(line.strip() for line in lines[at + 1:] if line.startswith("    "))


def test_ci_runs_the_readme_test_command_exactly():
    command = _readme_command("Set up and run the whole test suite:")
    assert command.startswith("python3 -m venv .venv && ") and "pytest" in command
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()]
    assert command in ci, f".ci/run does not run the README's test command: {command}"


def test_the_test_command_runs_on_every_core_with_the_test_extra():
    # -n needs pytest-xdist, which the `test` extra installs (pyproject.toml)
    command = _readme_command("Set up and run the whole test suite:")
    assert "-n auto" in command and "'.[test" in command
    pyproject = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    test_extra = next(line for line in pyproject.splitlines() if line.startswith("test = "))
    assert '"pytest-xdist"' in test_extra
