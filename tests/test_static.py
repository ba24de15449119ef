"""Lint and types, as configured in pyproject.toml, and the physics core's independence of ROS."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=600, check=False
    )


def test_ruff() -> None:
    result = run("ruff", "check", "pmeds_ros", "tests")
    assert result.returncode == 0, result.stdout + result.stderr
    result = run("ruff", "format", "--check", "pmeds_ros", "tests")
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy() -> None:
    result = run("mypy")
    assert result.returncode == 0, result.stdout + result.stderr


def test_physics_imports_no_ros() -> None:
    pattern = re.compile(r"^\s*(import|from)\s+(rclpy|rosbags|pmeds_msgs|std_msgs|rosgraph_msgs)\b", re.MULTILINE)
    offenders = [p.name for p in (ROOT / "pmeds_ros" / "physics").rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def test_topic_names_live_in_the_interface_table() -> None:
    table = ROOT / "pmeds_ros" / "interface" / "topics.py"
    offenders = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in (ROOT / "pmeds_ros").rglob("*.py")
        if p != table
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if "/pmeds/" in line
    ]
    assert offenders == []


def test_no_issue_numbers_in_code_tests_or_docs() -> None:
    """Code, tests and docs say what a thing does, not which ticket asked for it."""
    pattern = re.compile(r"\b(issue|ticket)s? #?\d+", re.IGNORECASE)
    files = [ROOT / "README.md", *ROOT.glob("docs/*.md"), *ROOT.glob("config/*.yaml")]
    files += [*ROOT.glob("pmeds_ros/**/*.py"), *ROOT.glob("tests/**/*.py")]
    cited = [f"{f.relative_to(ROOT)}: {m.group(0)}" for f in files for m in pattern.finditer(f.read_text())]
    assert not cited, cited
